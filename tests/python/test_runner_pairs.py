"""The native runner `ajfmu-run` on any controller and plant pair, and its master options
(issue 18): the generated robots' FMUs against the fmpy driver of python/ajfmu/robots.py,
the smallest singular value of the paper's Ĵ against numpy's SVD, and measurement noise,
delay and the KT schedule against an fmpy loop written here from their definitions
(runner/src/spec.rs, runner/src/sim.rs).
"""

import collections
import csv
import io
import json
import math
import subprocess
from pathlib import Path

import numpy as np
import pytest

from ajfmu import cases, cosim, robot_loops, robots

REPO = Path(__file__).resolve().parents[2]
RUNNER = REPO / "target" / "release" / "ajfmu-run"
TOL = 1e-12


def run_runner(spec, tmp_path, *args, check=True):
    assert RUNNER.is_file(), f"{RUNNER} is missing: build it with scripts/build-fmus"
    path = tmp_path / "spec.json"
    path.write_text(json.dumps(spec))
    p = subprocess.run([str(RUNNER), str(path), *args], capture_output=True, text=True)
    if check:
        assert p.returncode == 0, p.stderr
    return p


def rows_of(text):
    return list(csv.DictReader(io.StringIO(text)))


def rel(a, b):
    return abs(a - b) / max(abs(b), 1e-300)


def prefixed(component, values):
    return {f"{component}.{k}": v for k, v in values.items()}


def robot_case(name):
    """The generated pair with every parameter at its default (issue 22: the circle centred
    on the measured start) but the plant's KT change of robot_loops."""
    return {}, robot_loops.kt_change(robots.ROBOTS[name].n)


@pytest.mark.parametrize("name", ["Puma3", "Scara3"])
def test_generated_pair_equals_the_fmpy_driver(tmp_path, name):
    """A generated pair through the same spec format: the per-coordinate RMSE, |e(T)| and
    the peak |u| equal robots.simulate's (fmpy, Gauss-Seidel) to 1e-12; the columns are
    those of n = m = 3; the paper-only det column is empty."""
    robot = robots.ROBOTS[name]
    h, t_end = float(robot_loops.default_experiment(robot.controller_fmu)[2]), 3.0
    assert h == 1e-3  # so that the 1 ms samples of fmpy are every step
    csv_, psv = robot_case(name)
    spec = {"controller": str(robot.controller_fmu), "plant": str(robot.plant_fmu),
            "h": h, "T": t_end, "base": {**prefixed("controller", csv_),
                                         **prefixed("plant", psv)}}
    (row,) = rows_of(run_runner(spec, tmp_path).stdout)
    fm = robot_loops.run(name, csv_, psv, h=h, t_end=t_end)
    assert row["diverged_at"] == "", row
    e = fm["e"]
    assert e.shape[1] == 3
    for i in range(3):
        r = float(np.sqrt(np.mean(e[:, i] ** 2)))
        assert rel(float(row[f"rmse_x{i + 1}"]), r) < TOL, (i, row[f"rmse_x{i + 1}"], r)
    assert "rmse_x4" not in row
    assert rel(float(row["err_T"]), float(np.linalg.norm(e[-1]))) < TOL
    assert rel(float(row["max_abs_u"]), float(np.max(np.abs(fm["u"])))) < TOL
    assert row["min_abs_det_J_hat"] == ""
    assert [k for k in row if k.startswith("phi_a_hat")] == [
        f"phi_a_hat{i}_T" for i in (1, 2, 3)]
    assert row["phi_a_hat1_T"] != ""


def test_pair_without_matching_names_is_refused(tmp_path):
    """The paper's controller with a 3-joint plant: no u[1..2] match; refused, naming it."""
    spec = {"controller": str(cosim.CONTROLLER_FMU),
            "plant": str(robots.ROBOTS["Puma3"].plant_fmu), "h": 1e-4, "T": 0.01}
    p = run_runner(spec, tmp_path, "--check", check=False)
    assert p.returncode == 1
    assert "has no Real inputs u[1..2]" in p.stderr, p.stderr


def paper_jacobian(theta, phi):
    """Ĵ entry by entry from (5): x = ϕk1 [c1, s1] + ϕk2 [c12, s12] + ϕk3 [-s12, c12]."""
    t1, t12 = theta[0], theta[0] + theta[1]
    d12 = phi[1] * np.array([-math.sin(t12), math.cos(t12)]) + \
        phi[2] * np.array([-math.cos(t12), -math.sin(t12)])
    d1 = phi[0] * np.array([-math.sin(t1), math.cos(t1)]) + d12
    return np.column_stack([d1, d12])


def test_min_sigma_of_the_paper_jacobian_equals_numpy_svd(tmp_path, controller_fmu,
                                                          plant_fmu):
    """min over the steps of σmin(Ĵ(θ, ϕ̂k)) from a 1 s run recorded at every step by fmpy,
    Ĵ built from (5) with θ1 (the runner's closed form drops it) and its singular values
    from numpy; also σmin <= |det Ĵ| / σmax identity: σmin σmax = |det Ĵ|."""
    t_end, h = 1.0, 1e-4
    csv_, psv = cases.start_values("proposed", 1)
    spec = {"controller": str(controller_fmu), "plant": str(plant_fmu), "h": h, "T": t_end,
            "base": {**prefixed("controller", csv_), **prefixed("plant", psv)}}
    (row,) = rows_of(run_runner(spec, tmp_path).stdout)
    ctrl, plant = cosim.FMUController(controller_fmu, csv_), cosim.FMUPlant(plant_fmu, psv)
    try:
        fm = cosim.simulate(ctrl, plant, h=h, t_end=t_end, record_dt=h,
                            circle=cases.circle_from(csv_))
    finally:
        ctrl.close()
        plant.close()
    sv = np.array([np.linalg.svd(paper_jacobian(th, ph), compute_uv=False)
                   for th, ph in zip(fm["theta"], fm["phi_k_hat"])])
    assert rel(float(row["min_sigma_J_hat"]), float(sv[:, 1].min())) < 1e-10
    det = np.abs(sv[:, 0] * sv[:, 1])
    assert rel(float(row["min_abs_det_J_hat"]), float(det.min())) < 1e-10


class Noise:
    """xorshift64* and Box-Muller, as runner/src/sim.rs documents it."""
    M = (1 << 64) - 1

    def __init__(self, seed):
        self.x = ((seed * 0x9E3779B97F4A7C15) & self.M) | 1

    def uniform(self):
        x = self.x
        x ^= x >> 12
        x ^= (x << 25) & self.M
        x ^= x >> 27
        self.x = x
        return ((((x * 0x2545F4914F6CDD1D) & self.M) >> 11) + 0.5) / float(1 << 53)

    def gaussian(self):
        u1, u2 = self.uniform(), self.uniform()
        return math.sqrt(-2.0 * math.log(u1)) * math.cos(2.0 * math.pi * u2)


def fmpy_measured_loop(controller_fmu, plant_fmu, csv_, psv, h, t_end, sd, seed, delay,
                       kt_from_plant=False):
    """Gauss-Seidel with the measurement model: the controller gets the plant's outputs
    with noise of sd on x[1], x[2] (one draw each, in that order, per measurement), each
    `delay` steps late; the error is the true one, x(t_k) - xd(t_k) with the circle."""
    ctrl, plant = cosim.FMUController(controller_fmu, csv_), cosim.FMUPlant(plant_fmu, psv)
    noise = Noise(seed)
    xd = robots.circle(*cases.circle_from(csv_))
    kt = plant.get(["KT0[1]", "KT0[2]", "KT1[1]", "KT1[2]", "KT2[1]", "KT2[2]",
                    "t_KT1", "t_KT2"])
    set_kt = ctrl.real_setter(["step_check_KT[1]", "step_check_KT[2]"])
    get_kt = ctrl.real_getter(["step_check_KT[1]", "step_check_KT[2]"])

    def measure(y):
        z = list(y)
        if sd > 0:
            z[4] += sd * noise.gaussian()
            z[5] += sd * noise.gaussian()
        return z

    steps, every = round(t_end / h), round(1e-3 / h)
    sq, n, peak, kts = np.zeros(2), 0, 0.0, []
    try:
        plant.initialize()
        y = plant.outputs()
        first = measure(y)
        line = collections.deque([first] * delay)
        ctrl.set_plant_outputs(first)
        ctrl.initialize()
        for k in range(steps + 1):
            t = k * h
            line.append(measure(y))
            ctrl.set_plant_outputs(line.popleft())
            if kt_from_plant:
                i = 0 if t < kt[6] else 1 if t < kt[7] else 2
                set_kt(kt[2 * i:2 * i + 2])
            ctrl.do_step(t, h)
            kts.append(get_kt())
            u = ctrl.get_u()
            peak = max(peak, abs(u[0]), abs(u[1]))
            e = np.array(y[4:6]) - xd(t)[0]
            if k % every == 0:
                sq += e * e
                n += 1
            if k < steps:
                plant.set_u(u)
                plant.do_step(t, h)
                y = plant.outputs()
    finally:
        ctrl.close()
        plant.close()
    return {"rmse": np.sqrt(sq / n), "err_T": float(np.linalg.norm(e)), "peak_u": peak,
            "kt": np.array(kts)}


@pytest.mark.parametrize("sd, seed, delay", [(1e-3, 5, 0), (0.0, 1, 3), (5e-4, 11, 2)])
def test_noise_and_delay_equal_an_fmpy_loop(tmp_path, controller_fmu, plant_fmu,
                                            sd, seed, delay):
    h, t_end = 1e-4, 0.5
    csv_, psv = cases.start_values("proposed", 1)
    spec = {"controller": str(controller_fmu), "plant": str(plant_fmu), "h": h, "T": t_end,
            "base": {**prefixed("controller", csv_), **prefixed("plant", psv)},
            "cases": [{"noise.x": sd, "noise_seed": seed, "delay_steps": delay}, {}]}
    altered, plain = rows_of(run_runner(spec, tmp_path).stdout)
    fm = fmpy_measured_loop(controller_fmu, plant_fmu, csv_, psv, h, t_end, sd, seed, delay)
    for i in (1, 2):
        assert rel(float(altered[f"rmse_x{i}"]), fm["rmse"][i - 1]) < TOL, (i, altered, fm)
    assert rel(float(altered["err_T"]), fm["err_T"]) < TOL
    assert rel(float(altered["max_abs_u"]), fm["peak_u"]) < TOL
    # and the options do change the run
    assert altered["max_abs_u"] != plain["max_abs_u"]


def test_noise_is_reproducible_and_follows_the_seed(tmp_path, controller_fmu, plant_fmu):
    csv_, psv = cases.start_values("proposed", 1)
    spec = {"controller": str(controller_fmu), "plant": str(plant_fmu), "h": 1e-4,
            "T": 0.2, "noise": {"x": 1e-3},
            "base": {**prefixed("controller", csv_), **prefixed("plant", psv)},
            "grid": {"noise_seed": [1, 2, 1]}}
    a, b, c = rows_of(run_runner(spec, tmp_path).stdout)
    again = rows_of(run_runner(spec, tmp_path, "--runs", "2").stdout)[0]
    assert a["rmse_x1"] == c["rmse_x1"] == again["rmse_x1"]
    assert a["rmse_x1"] != b["rmse_x1"]


def test_kt_from_plant_sets_the_step_check_kt_of_the_schedule(tmp_path, controller_fmu,
                                                              plant_fmu):
    """Case 2's KT schedule (1.2, 1.0) -> (2.0, 1.2) at 5 s -> (4.0, 3.0) at 13 s: with
    kt_from_plant the controller's step_check_KT takes the three values (min and max of
    `track` over 14 s; the fmpy loop for the first 5.1 s), and u is unchanged (the law
    does not use step_check_KT)."""
    h = 1e-4
    csv_, psv = cases.start_values("proposed", 2)
    keys = ["controller.step_check_KT[1]", "controller.step_check_KT[2]"]
    spec = {"controller": str(controller_fmu), "plant": str(plant_fmu), "h": h, "T": 14.0,
            "base": {**prefixed("controller", csv_), **prefixed("plant", psv)},
            "track": keys, "cases": [{"kt_from_plant": True}, {}]}
    follow, fixed = rows_of(run_runner(spec, tmp_path).stdout)
    assert [float(follow[f"min_{k}"]) for k in keys] == [psv["KT0[1]"], psv["KT0[2]"]]
    assert [float(follow[f"max_{k}"]) for k in keys] == [psv["KT2[1]"], psv["KT2[2]"]]
    assert float(fixed[f"min_{keys[0]}"]) == float(fixed[f"max_{keys[0]}"])
    assert follow["rmse_x1"] == fixed["rmse_x1"]
    assert follow["max_abs_u"] == fixed["max_abs_u"]
    fm = fmpy_measured_loop(controller_fmu, plant_fmu, csv_, psv, h, 5.1, 0.0, 1, 0,
                            kt_from_plant=True)
    assert fm["kt"][0].tolist() == [psv["KT0[1]"], psv["KT0[2]"]]
    assert fm["kt"][-1].tolist() == [psv["KT1[1]"], psv["KT1[2]"]]


@pytest.mark.parametrize("entry, message", [
    ({"noise": {"tau": 1e-3}}, "tau is no plant output the controller gets"),
    ({"noise": {"x": -1.0}}, "must be a standard deviation >= 0"),
    ({"base": {"delay_steps": 1}}, "is the master's"),
    ({"grid": {"delay_steps": [1.5]}}, "must be an integer >= 0"),
    ({"kt_from_plant": 1}, "must be true or false"),
    ({"track": ["controller.nothing"]}, "has no variable nothing"),
    ({"track": ["plant.kt_source"]}, "is not a Real"),
])
def test_bad_master_options_are_refused(tmp_path, controller_fmu, plant_fmu, entry,
                                        message):
    spec = {"controller": str(controller_fmu), "plant": str(plant_fmu), "h": 1e-4,
            "T": 0.01, **entry}
    p = run_runner(spec, tmp_path, "--check", check=False)
    assert p.returncode == 1
    assert message in p.stderr, p.stderr


@pytest.mark.parametrize("name", sorted(robots.ROBOTS))
def test_generated_controller_sigma_min_equals_pinocchio(tmp_path, name):
    """The generated controller's local sigma_min_J_hat after initialization (ϕ̂k = ϕ̂k(0),
    the nominal description's offsets) is the smallest singular value of the nominal
    arm's task Jacobian from Pinocchio (numpy's SVD) at the input θ; and the runner's
    min_sigma_J_hat reads it (the min over a run is at most its value at the start)."""
    import pinocchio as pin

    robot = robots.ROBOTS[name]
    n, m = robot.n, len(robot.task)
    # the chain the FMU controls: the URDF's sub-chain for robots with --joints
    model, data, frame = robots.pinocchio_model(robot, robot.urdf)
    rng = np.random.default_rng(18)
    for _ in range(5):
        q = rng.uniform(model.lowerPositionLimit, model.upperPositionLimit)
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        j = pin.computeFrameJacobian(model, data, q, frame, pin.LOCAL_WORLD_ALIGNED)[:m]
        x = data.oMf[frame].translation[:m]
        ctrl = robots.RobotControllerFMU(robot.controller_fmu, n)
        try:
            ctrl.set_plant_outputs([*q, *[0.0] * n, *x, *[0.0] * m])
            ctrl.initialize()
            (sigma,) = ctrl.get(["sigma_min_J_hat"])
        finally:
            ctrl.close()
        reference = np.linalg.svd(j, compute_uv=False).min()
        assert rel(sigma, reference) < 1e-9, (name, q, sigma, reference)
    csv_, psv = robot_case(name) if name != "Planar2R" else ({}, {})
    spec = {"controller": str(robot.controller_fmu), "plant": str(robot.plant_fmu),
            "h": 1e-3, "T": 0.5, "base": {**prefixed("controller", csv_),
                                          **prefixed("plant", psv)}}
    (row,) = rows_of(run_runner(spec, tmp_path).stdout)
    assert 0.0 < float(row["min_sigma_J_hat"]) < math.inf
