"""The closed-loop cases of the robots in robots/robots.txt (issues 12, 22): each robot's
generated controller and plant FMUs (target/fmu/<name>{Controller,Plant}.fmu) in closed
loop through fmpy, a table like the paper's Table 1 and a figure, written by
scripts/robot-loops into docs/robot-loops.md and docs/results/robot_loops.png.

- Planar2R: the paper's case 1 and 2 (the paper's gains, initial estimates, circle and KT
  schedule, h = 1e-4 s) through the general controller and plant, against today's Table 1
  of the paper FMUs (docs/results/table1.json), with the generated FMUs' safe defaults
  (current limit, projection, smooth start, circle centred at the start, the plant's hard
  stops and rate bound) switched off: the paper's case sets every parameter.
- Every robot with every parameter at its default (issue 22): the controller from the
  nominal description, the plant from the true arm (robots/true/ for the PUMA and the
  SCARA: offsets 20 % off, masses and inertias 50 % off; for the paper's arm a copy
  perturbed the same way, written and packed by `default_pair`), the plant's actuator gain
  changing from 1 to 1.6 N.m/A at 5 s and to 2.5 N.m/A at 13 s (the only start values set),
  run over the default experiment of the FMUs' model descriptions.
"""

import json
import math
from pathlib import Path

import numpy as np

from . import cases
from .robots import (REPO, ROBOTS, Robot, RobotControllerFMU, RobotPlantFMU, simulate,
                     vector_names)

T_END = 20.0
# Table 1's runs through the general code: (law, case).
PAPER_RUNS = [("proposed", 1), ("proposed", 2), ("41", 2), ("42", 2)]
# The actuator gain change of the default runs: KT0 before 5 s, KT1 to 13 s, KT2 after
# (the plant's default switching times t_KT1 = 5 s, t_KT2 = 13 s).
KT_CHANGE = (1.0, 1.6, 2.5)


def _vec(name, values):
    return {f"{name}[{i + 1}]": float(v) for i, v in enumerate(values)}



def paper_start_values(law, case):
    """The paper's case for the general Planar2R FMUs: the paper controller's start values
    (ajfmu.cases) with ϕ̂d(0) = 0 and a diagonal Γd on the general controller's five
    inertial entries (m2; (m cx)2, (m cy)2; Izz1, Izz2). The paper adapts [a1..a4] = T ϕd
    (docs/chain.md: a1 = Izz1 + l1² m2 + Izz2, a2 = Izz2, a3 = l1 (m cx)2,
    a4 = -l1 (m cy)2) with Γ = γ I4, γ = 0.001; the general law's estimates move T ϕ̂d with
    the gain T Γd Tᵀ, which no diagonal Γd makes γ I4 (Izz2 enters a1 and a2). The Γd here
    is the least-squares one, min ||T Γd Tᵀ - γ I4||_F: Γ(m cx2) = Γ(m cy2) = γ / l1² (a3, a4
    exact), Γ(Izz2) = γ / 3, l1⁴ Γ(m2) + Γ(Izz1) = 2 γ / 3 (split evenly), which leaves
    T Γd Tᵀ = γ [[1, 1/3], [1/3, 1/3]] in the (a1, a2) block instead of γ I2."""
    csv, psv = cases.start_values(law, case)
    csv = {k: v for k, v in csv.items()
           if not k.startswith(("Gamma_d[", "phi_d_hat0["))}
    l1, gamma = 0.31, 0.001
    csv["Gamma_d_mass"] = gamma / 3 / l1**4
    csv.update(_vec("Gamma_d_first_moment", [gamma / l1**2] * 2))
    csv.update(_vec("Gamma_d_inertia", [gamma / 3, gamma / 3]))
    csv["phi_d_hat0_mass"] = 0.0
    csv.update(_vec("phi_d_hat0_first_moment", [0.0, 0.0]))
    csv.update(_vec("phi_d_hat0_inertia", [0.0, 0.0]))
    csv.update(_vec("gravity", [0.0, 0.0, 0.0]))
    csv.update(_vec("circle_axis_a", [1.0, 0.0]))
    csv.update(_vec("circle_axis_b", [0.0, 1.0]))
    csv.update(PAPER_CONTROLLER_OFF)
    psv = {k: v for k, v in psv.items() if not k.startswith(("phi_d[", "l1", "l2", "lo", "theta_o"))}
    psv.update(PAPER_PLANT_OFF)
    return csv, psv


# The generated FMUs' safe defaults (issue 22) switched off, for the paper's cases: no
# current limit, no projection, no smooth start, the circle's centre from circle_center,
# no hard stops, the plant's rate bound only catching divergence.
PAPER_CONTROLLER_OFF = {**_vec("u_max", [math.inf] * 2), **_vec("phi_k_min", [-math.inf] * 3),
                        **_vec("phi_k_max", [math.inf] * 3), "blend_time": 0.0,
                        "circle_center_source": 2}
PAPER_PLANT_OFF = {**_vec("theta_min", [-math.inf] * 2), **_vec("theta_max", [math.inf] * 2),
                   **_vec("max_joint_rate", [1e4] * 2)}


def kt_change(n):
    """The plant start values of the default runs: the KT change, nothing else."""
    _, kt1, kt2 = KT_CHANGE
    return {**_vec("KT1", [kt1] * n), **_vec("KT2", [kt2] * n)}


def rmse(result, t0=0.0, t1=T_END):
    t, e = result["t"], result["e"]
    sel = (t >= t0 - 1e-9) & (t <= t1 + 1e-9)
    return np.sqrt(np.mean(e[sel] ** 2, axis=0))


def run(name, controller_sv, plant_sv, h, t_end=T_END, fmus=None, robot=None):
    """One closed loop of robot `name`'s FMUs (or of `fmus` = (controller, plant) paths;
    `robot`: a Robot not in robots/robots.txt, `real_arms`); the result of robots.simulate
    with the controller's e (the reference is the controller's built-in circle, xd = x -
    e)."""
    robot = robot or ROBOTS[name]
    n = robot.n
    controller_fmu, plant_fmu = fmus or (robot.controller_fmu, robot.plant_fmu)
    ctrl = RobotControllerFMU(controller_fmu, n, controller_sv)
    try:
        plant = RobotPlantFMU(plant_fmu, n, plant_sv)
        try:
            result = simulate(ctrl, plant, None, h=h, t_end=t_end)
            result["circle_radius"] = ctrl.real_getter(["circle_radius"])()[0]
            result["step_bound"] = ctrl.real_getter(["step_bound"])()[0]
            result["u_max"] = np.array(ctrl.real_getter(vector_names("u_max", n))())
            # The friction estimates of the joints with a declared damping (issue 22), if any.
            damped = [v.name for v in ctrl.model_description.modelVariables
                      if v.name.startswith("phi_d_hat_damping[")]
            if damped:
                result["friction_start"] = ctrl.real_getter(
                    [name.replace("phi_d_hat_", "phi_d_hat0_") for name in damped])()
                result["friction_end"] = ctrl.real_getter(damped)()
        finally:
            plant.close()
    finally:
        ctrl.close()
    result.update(name=name, h=h)
    result["xd"] = result["x"] - result["e"]
    return result


def paper_run(law, case):
    csv, psv = paper_start_values(law, case)
    r = run("Planar2R", csv, psv, h=cases.H_CANONICAL)
    r.update(run=cases.run_name(law, case), label=f"Planar2R, {cases.run_name(law, case)}")
    return r


def default_experiment(path):
    """(start, stop, step) of an FMU's DefaultExperiment."""
    from .cosim import load_fmu

    d = load_fmu(path)[1].defaultExperiment
    return float(d.startTime), float(d.stopTime), float(d.stepSize)


def perturbed_copy(text, stem):
    """The paper's URDF perturbed as scripts/true-arms perturbs the PUMA and the SCARA
    (every joint offset but the first / 1.2, every mass and inertia / 1.5)."""
    import importlib.util
    from importlib.machinery import SourceFileLoader

    path = str(REPO / "scripts" / "true-arms")
    loader = SourceFileLoader("true_arms", path)
    spec = importlib.util.spec_from_loader("true_arms", loader)
    true_arms = importlib.util.module_from_spec(spec)
    loader.exec_module(true_arms)
    return true_arms.true_arm(text, stem)


def packer_binaries():
    """The packer options that pack the binaries target/fmu's FMUs were built with: those
    of `scripts/build-fmus --dev` (host build, release profile) where target/fmu holds its
    stamp, else the shipped ones (fmu-release), linux64 only."""
    if (REPO / "target" / "fmu" / ".dev-build").is_file():
        return ["--platforms", "linux64", "--host", "--profile", "release"]
    return ["--platforms", "linux64"]


def default_pair(name, out_dir, robot=None):
    """(controller, plant) FMU paths of the default run of robot `name` (`robot`: one not
    in robots/robots.txt): the FMUs of scripts/build-fmus, except for an arm that is its
    own true arm (Planar2R, UR5, Panda3, the real arms), whose pair is packed into
    `out_dir` with the plant from a perturbed copy (perturbed_copy)."""
    import subprocess

    robot = robot or ROBOTS[name]
    if robot.plant_urdf != robot.urdf:
        return robot.controller_fmu, robot.plant_fmu
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    true_urdf = out_dir / f"{name}_true.urdf"
    true_urdf.write_text(perturbed_copy(robot.urdf.read_text(), robot.urdf.stem))
    subprocess.run([str(REPO / "target" / "release" / "package-fmus"), "--robot", str(robot.urdf),
                    "--tip", robot.tip, "--task", robot.task, "--name", f"{name}Default",
                    "--plant-robot", str(true_urdf), "--out", str(out_dir),
                    *packer_binaries(), *robot.options], check=True, capture_output=True, cwd=REPO)
    return out_dir / f"{name}DefaultController.fmu", out_dir / f"{name}DefaultPlant.fmu"


def real_arms():
    """The real arms that tests/python/test_real_robots.py packs beyond the sub-chains of
    robots/ (UR5, Panda3), as Robot records: their URDFs as PyPI's example-robot-data 6.0.0
    and rtb-data 2.0.0 ship them (installed by scripts/setup), the packer options of that
    test. Pendulum: the double pendulum's two joints, task yz (the plane its x axes move
    the tip in, as the packer suggests it), the tip 0.2 m along link2; KR16: the KUKA KR 16's first three joints, the
    tip at link_4's origin."""
    import sysconfig

    import rtbdata

    erd = (Path(sysconfig.get_paths()["purelib"]) / "cmeel.prefix" / "share"
           / "example-robot-data" / "robots")
    rtb = Path(rtbdata.__file__).parent / "xacro"
    pendulum = erd / "double_pendulum_description/urdf/double_pendulum.urdf"
    kr16 = rtb / "kuka_description/kuka_kr16/urdf/kr16_2.urdf"
    return {
        "Pendulum": Robot("Pendulum", pendulum, "link2", "yz", pendulum,
                          ("--tip-offset", "0,0,0.2")),
        "KR16": Robot("KR16", kr16, "link_4", "xyz", kr16,
                      ("--joints", "joint_a1,joint_a2,joint_a3")),
    }


def default_run(name, out_dir, robot=None, plant_sv=None):
    """Robot `name` (or `robot`) with every parameter at its default but the plant's KT
    change (and `plant_sv`), over the controller's default experiment."""
    robot = robot or ROBOTS[name]
    fmus = default_pair(name, out_dir, robot)
    t0, t1, h = default_experiment(fmus[0])
    assert t0 == 0.0
    r = run(name, {}, {**kt_change(robot.n), **(plant_sv or {})}, h=h, t_end=t1, fmus=fmus,
            robot=robot)
    r.update(label=f"{name}: every default, true arm 20 % / 50 % off, KT 1 -> 1.6 -> 2.5",
             experiment=(t0, t1, h), plant_experiment=default_experiment(fmus[1]))
    return r


def default_runs(out_dir):
    """Every robot with every parameter at its default but the plant's KT change, over the
    controller's default experiment."""
    out = []
    for name, robot in ROBOTS.items():
        fmus = default_pair(name, out_dir)
        t0, t1, h = default_experiment(fmus[0])
        assert t0 == 0.0
        r = run(name, {}, kt_change(robot.n), h=h, t_end=t1, fmus=fmus)
        r.update(label=f"{name}: every default, true arm 20 % / 50 % off, KT 1 -> 1.6 -> 2.5",
                 experiment=(t0, t1, h),
                 plant_experiment=default_experiment(fmus[1]))
        out.append(r)
    return out


def table(paper_results, spatial_results, today):
    """The Markdown of docs/robot-loops.md's tables."""
    lines = ["| run | RMSE x1 (m) | RMSE x2 (m) | today x1 | today x2 | difference |",
             "|---|---|---|---|---|---|"]
    for r in paper_results:
        ref = today[r["run"]]
        d = np.abs(rmse(r) / np.asarray(ref) - 1).max()
        lines.append(f"| {r['run']} | {rmse(r)[0]:.4f} | {rmse(r)[1]:.4f} | {ref[0]:.4f} | "
                     f"{ref[1]:.4f} | {100 * d:.2f} % |")
    lines += ["", "| robot, case | experiment (s) | radius (mm) | RMSE 0-20 s (mm) | "
                  "RMSE last 10 s (mm) | max \\|e\\| last 10 s (mm) | \\|e\\| at the end (mm) | "
                  "max \\|u\\| / u_max |",
              "|---|---|---|---|---|---|---|---|"]
    for r in spatial_results:
        def mm(v):
            return ", ".join(f"{1000 * x:.2f}" for x in v)
        t0, t1, h = r["experiment"]
        usage = (np.abs(r["u"]) / r["u_max"]).max()
        last = r["t"] >= t1 - 10 - 1e-9
        lines.append(f"| {r['label']} | {t0:g} to {t1:g}, h = {h:g} | "
                     f"{1000 * r['circle_radius']:.2f} | {mm(rmse(r, 0, 20))} | "
                     f"{mm(rmse(r, t1 - 10, t1))} | "
                     f"{1000 * np.linalg.norm(r['e'][last], axis=1).max():.3f} | "
                     f"{1000 * np.linalg.norm(r['e'][-1]):.3f} | {usage:.2f} |")
    return "\n".join(lines) + "\n"


def today_table1(path):
    return {r["name"]: r["rmse"] for r in json.loads(path.read_text()) if r.get("rmse")}


def figure(results, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(results), 1, figsize=(8, 2.4 * len(results)), sharex=True)
    for ax, r in zip(np.atleast_1d(axes), results):
        for i in range(r["e"].shape[1]):
            ax.plot(r["t"], 1000 * r["e"][:, i], lw=0.8, label=f"e{i + 1}")
        ax.set_ylabel("e (mm)")
        ax.set_title(r["label"], fontsize=9)
        ax.set_ylim(-50, 50)
        ax.legend(fontsize=7, loc="upper right")
        ax.grid(alpha=0.3)
    np.atleast_1d(axes)[-1].set_xlabel("t (s)")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def main(argv=None):
    """`ajfmu robot-loops` (scripts/robot-loops): the closed loops, docs/robot-loops.md's
    table and docs/results/robot_loops.png."""
    import argparse
    from pathlib import Path

    argparse.ArgumentParser(description=__doc__.splitlines()[0]).parse_args(argv)
    root = Path(__file__).resolve().parents[2]
    today = today_table1(root / "docs/results/table1.json")
    from tqdm import tqdm

    with tqdm(total=len(PAPER_RUNS) + 1, desc="robot loops", unit="step") as bar:
        paper = []
        for law, case in PAPER_RUNS:
            paper.append(paper_run(law, case))
            bar.update()
        spatial = default_runs(root / "target" / "robot-defaults")
        bar.update()
    figure([paper[0]] + spatial, root / "docs/results/robot_loops.png")
    doc = root / "docs/robot-loops.md"
    text = doc.read_text()
    start, end = "<!-- robot-loops-table -->\n", "<!-- /robot-loops-table -->"
    i, j = text.index(start) + len(start), text.index(end)
    doc.write_text(text[:i] + table(paper, spatial, today) + text[j:])
    print(f"wrote {doc} and docs/results/robot_loops.png")
