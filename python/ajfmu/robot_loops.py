"""The closed-loop cases of the robots in robots/robots.txt (issue 12): each robot's
generated controller and plant FMUs (target/fmu/<name>{Controller,Plant}.fmu) in closed
loop through fmpy, a table like the paper's Table 1 and a figure, written by
scripts/robot-loops into docs/robot-loops.md and docs/results/robot_loops.png.

- Planar2R: the paper's case 1 and 2 (the paper's gains, initial estimates, circle and KT
  schedule, h = 1e-4 s) through the general controller and plant, against today's Table 1
  of the paper FMUs (docs/results/table1.json).
- Puma3: the PUMA 560's first three joints (true arm robots/true/puma560_3dof.urdf, so the
  nominal description the controller starts from is 20 % off in phi_k and 50 % off in
  phi_d), gravity on, the default gains, a circle of radius 0.1 m in a plane tilted 30 deg
  about the x axis, and KT changing from 1 to 1.6 at 5 s and to 2.5 at 13 s (above
  the controller's K = 1, the lower bound the law assumes, as in the paper's case 2).
- Scara3: the SCARA (true arm robots/true/scara_3dof.urdf), gravity on the quill, friction,
  the default gains, the default circle (radius 0.05 x reach, 2 rad/s, horizontal) around
  the start position with the elbow near 90 deg, the same KT change.

The circles are centred on the true arm's start position: the nominal description's home
tip can lie outside the true arm's reach (its links are 1/1.2 of the nominal ones).
"""

import json
import math

import numpy as np

from . import cases
from .robots import ROBOTS, RobotControllerFMU, RobotPlantFMU

T_END = 20.0
# Table 1's runs through the general code: (law, case).
PAPER_RUNS = [("proposed", 1), ("proposed", 2), ("41", 2), ("42", 2)]
# The actuator gain change of the PUMA and SCARA cases: KT0 before 5 s, KT1 to 13 s, KT2.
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
    psv = {k: v for k, v in psv.items() if not k.startswith(("phi_d[", "l1", "l2", "lo", "theta_o"))}
    return csv, psv


def tilted_circle_axes(tilt_deg=30.0):
    """The plane of the PUMA's circle: x and the y axis turned by `tilt` about x."""
    t = math.radians(tilt_deg)
    return (1.0, 0.0, 0.0), (0.0, math.cos(t), math.sin(t))


def _kt_schedule(n):
    kt0, kt1, kt2 = KT_CHANGE
    return {**_vec("KT0", [kt0] * n), **_vec("KT1", [kt1] * n), **_vec("KT2", [kt2] * n),
            "t_KT1": 5.0, "t_KT2": 13.0, "kt_source": 1}


def rmse(result, t0=0.0, t1=T_END):
    t, e = result["t"], result["e"]
    sel = (t >= t0 - 1e-9) & (t <= t1 + 1e-9)
    return np.sqrt(np.mean(e[sel] ** 2, axis=0))


def start_position(name, plant_sv):
    """The true arm's tip x(0) (the plant FMU's output after initialization)."""
    robot = ROBOTS[name]
    plant = RobotPlantFMU(robot.plant_fmu, robot.n, plant_sv)
    try:
        plant.initialize(0.0)
        return plant.outputs()[2 * robot.n:3 * robot.n]
    finally:
        plant.close()


def run(name, controller_sv, plant_sv, h, t_end=T_END, center_at_start=False):
    """One closed loop of robot `name`'s FMUs; the result of robots.simulate with the
    controller's circle as xd. `center_at_start`: the circle's centre is the true arm's
    start position (the nominal description's home tip can lie outside the true arm's
    reach when the nominal lengths are too long)."""
    from . import robots

    robot = ROBOTS[name]
    n = robot.n
    if center_at_start:
        controller_sv = {**controller_sv,
                         **_vec("circle_center", start_position(name, plant_sv))}
    ctrl = RobotControllerFMU(robot.controller_fmu, n, controller_sv)
    try:
        plant = RobotPlantFMU(robot.plant_fmu, n, plant_sv)
        try:
            get = ctrl.real_getter
            names = ["circle_radius", "circle_rate", "circle_phase"]
            radius, rate, phase = get(names)()
            center = get(robots.vector_names("circle_center", n))()
            a = get(robots.vector_names("circle_axis_a", n))()
            b = get(robots.vector_names("circle_axis_b", n))()
            reference = robots.circle(center, radius, rate, phase, a, b)
            result = robots.simulate(ctrl, plant, reference, h=h, t_end=t_end)
        finally:
            plant.close()
    finally:
        ctrl.close()
    result.update(name=name, h=h)
    return result


def paper_run(law, case):
    csv, psv = paper_start_values(law, case)
    r = run("Planar2R", csv, psv, h=cases.H_CANONICAL)
    r.update(run=cases.run_name(law, case), label=f"Planar2R, {cases.run_name(law, case)}")
    return r


def puma_start_values():
    a, b = tilted_circle_axes()
    csv = {**_vec("circle_axis_a", a), **_vec("circle_axis_b", b), "circle_radius": 0.05}
    return csv, _kt_schedule(3)


def scara_start_values():
    """The SCARA starts at θ = (-0.5 rad, -1.5 rad, -0.1 m), the elbow near 90 deg. (From
    the plant's default start, the nominal arm's home pose, this loop with the shorter true
    arm diverges within 1.5 s (the plant discards a step: joint rate bound); measured, not
    analysed further.)"""
    return {}, {**_kt_schedule(3), **_vec("theta0", [-0.5, -1.5, -0.1])}


def default_step(name):
    """The controller's default communication step (its DefaultExperiment)."""
    from .cosim import load_fmu

    return load_fmu(ROBOTS[name].controller_fmu)[1].defaultExperiment.stepSize


def spatial_runs():
    out = []
    for name, (csv, psv), what in [
            ("Puma3", puma_start_values(),
             "circle r = 0.05 m in a plane tilted 30 deg, gravity, KT 1 -> 1.6 -> 2.5"),
            ("Scara3", scara_start_values(),
             "default circle, start (-0.5, -1.5, -0.1), gravity, friction, KT 1 -> 1.6 -> 2.5")]:
        r = run(name, csv, psv, h=float(default_step(name)), center_at_start=True)
        r.update(label=f"{name}: {what}")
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
    lines += ["", "| robot, case | h (s) | RMSE 0-20 s (mm) | RMSE 5-10 s (mm) | "
                  "RMSE 15-20 s (mm) | error at 20 s (mm) |", "|---|---|---|---|---|---|"]
    for r in spatial_results:
        def mm(v):
            return ", ".join(f"{1000 * x:.2f}" for x in v)
        lines.append(f"| {r['label']} | {r['h']:g} | {mm(rmse(r))} | {mm(rmse(r, 5, 10))} | "
                     f"{mm(rmse(r, 15, 20))} | {1000 * np.linalg.norm(r['e'][-1]):.2f} |")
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
        spatial = spatial_runs()
        bar.update()
    figure([paper[0]] + spatial, root / "docs/results/robot_loops.png")
    doc = root / "docs/robot-loops.md"
    text = doc.read_text()
    start, end = "<!-- robot-loops-table -->\n", "<!-- /robot-loops-table -->"
    i, j = text.index(start) + len(start), text.index(end)
    doc.write_text(text[:i] + table(paper, spatial, today) + text[j:])
    print(f"wrote {doc} and docs/results/robot_loops.png")
