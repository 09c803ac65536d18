"""The controller FMU's robust options (issue 9): current limit with anti-windup,
projection of ϕ̂k onto a box, smooth start, step-size check, consistent input start values,
and the refusal of bad values. Through fmpy (FMU2Slave, as a user scripting fmpy), the
Python twin in python/ajfmu/controller.py, and, for the 20 s runs, the native runner
ajfmu-run (a Gauss-Seidel master over the `fmi` crate) through ajfmu.study_runs."""
import math

import numpy as np
import pytest
from fmpy import simulate_fmu

from ajfmu import cases
from fmu_helpers import (CONTROLLER, MEASURED, Recorder, closed_loop, fmu_matches_python_twin,
                         open_fmu, refused_at_initialization)

# A box around the paper's arm, true ϕk = [0.31, 0.4207, 0.0707], containing ϕ̂k(0) =
# [0.26, 0.08, 0.07]; ϕk1 >= 0.2 and ϕk2 >= 0.05 keep det Ĵ = ϕk1 (ϕk2 s2 + ϕk3 c2) away
# from the "estimate collapsed" singularities where (42) fails.
BOX = {"phi_k_min[1]": 0.2, "phi_k_min[2]": 0.05, "phi_k_min[3]": 0.0,
       "phi_k_max[1]": 0.5, "phi_k_max[2]": 0.6, "phi_k_max[3]": 0.2}
# The options off as the law sees them: the defaults (u_max = 0, equal box bounds, issue 18:
# no start value is INF) must run exactly as the infinities set explicitly.
OFF = {"u_max[1]": math.inf, "u_max[2]": math.inf, "blend_time": 0.0,
       **{f"phi_k_min[{i}]": -math.inf for i in (1, 2, 3)},
       **{f"phi_k_max[{i}]": math.inf for i in (1, 2, 3)}}
ESTIMATES = [f"phi_k_hat[{i}]" for i in (1, 2, 3)] + [f"phi_d_hat[{i}]" for i in (1, 2, 3, 4)] \
    + [f"phi_a_hat[{i}]" for i in (1, 2)]


def run_driver(tmp_path, rows):
    """Runs `rows` = [(id, h, t_end, controller, plant)] through the native runner
    (ajfmu.study_runs, one runner process): {id: the study's metrics}. The controller key
    `step_check_KT_from_plant` is the master's option kt_from_plant."""
    from ajfmu import cosim, study_runs
    runs = []
    for i, h, t, c, p in rows:
        c = dict(c)
        follow = bool(c.pop("step_check_KT_from_plant", 0))
        runs.append(study_runs.Run(i, h, t, c, p, follow_kt=follow))
    return study_runs.run_study(runs, cosim.CONTROLLER_FMU, cosim.PLANT_FMU, tmp_path,
                                use_sweep=False)


@pytest.mark.parametrize("law", [1, 2, 3])
def test_defaults_equal_the_options_set_to_off_bit_for_bit(law):
    _, u_default, _ = closed_loop(0.3, {"law": law})
    _, u_off, _ = closed_loop(0.3, {"law": law, **OFF})
    assert np.array_equal(u_default, u_off)


def test_python_twin_matches_the_fmu_with_the_robust_options(controller_fmu):
    csv, psv = cases.start_values("proposed", 1)
    csv = {**csv, **BOX, "u_max[1]": 20.0, "u_max[2]": 20.0, "blend_time": 0.3}
    r = fmu_matches_python_twin(controller_fmu, csv, psv)
    assert np.abs(r["u"]).max() <= 20.0


def hold_inputs_and_step(start, seconds, h=1e-3):
    """The controller alone, its inputs held at the start values (the arm at rest at
    θ(0), far from the circle): returns |u| per step and the estimates per step."""
    c, cv = open_fmu(CONTROLLER, "controller", start)
    c.exitInitializationMode()
    u_vr, est_vr = [cv["u[1]"], cv["u[2]"]], [cv[n] for n in ESTIMATES]
    us, ests = [], []
    for k in range(round(seconds / h)):
        c.doStep(k * h, h)
        us.append(c.getReal(u_vr))
        ests.append(c.getReal(est_vr))
    c.freeInstance()
    return np.abs(np.array(us)), np.array(ests)


def test_saturation_is_never_exceeded_and_the_estimates_do_not_wind_up():
    # 20 s of permanent saturation: |u| <= u_max at every step, and the estimates stay
    # at their initial values (conditional integration), while without the limit the
    # same 20 s move them far (what winding up would be).
    u, est = hold_inputs_and_step({"u_max[1]": 2.0, "u_max[2]": 3.0}, 20.0)
    assert np.all(u <= [2.0, 3.0]) and np.all(u.max(axis=0) == [2.0, 3.0])
    assert np.all(est == est[0])
    _, est_free = hold_inputs_and_step({}, 20.0)
    assert np.abs(est_free[-1] - est_free[0]).max() > 1.0
    # In closed loop with the plant: limited from the first step on, never exceeded.
    _, u_loop, _ = closed_loop(1.0, {"u_max[1]": 20.0, "u_max[2]": 20.0})
    assert np.abs(u_loop).max() == 20.0


@pytest.mark.slow
def test_projection_keeps_the_estimates_in_the_box_and_law_42_case_1_bounded(tmp_path):
    c1 = cases.start_values("42", 1)[0]
    rows = [("box", 1e-4, 20.0, {**c1, **BOX}, {}), ("nobox", 1e-4, 20.0, c1, {})]
    r = run_driver(tmp_path, rows)
    # docs/reproduction.md: (42) case 1 diverges at 0.60 s without the box.
    assert r["nobox"]["outcome"] == "diverged"
    assert r["box"]["outcome"] in ("converged", "bounded")
    assert float(r["box"]["t_stop"]) == 20.0
    assert r["box"]["phi_k_in_box"] == "true"  # at every step
    assert float(r["box"]["min_det_m2"]) > 1e-3
    # the estimates also through fmpy, at every step of the first 2 s
    c, cv = open_fmu(CONTROLLER, "controller", {**c1, **BOX})
    c.exitInitializationMode()
    lo = np.array([BOX[f"phi_k_min[{i}]"] for i in (1, 2, 3)])
    hi = np.array([BOX[f"phi_k_max[{i}]"] for i in (1, 2, 3)])
    vr = [cv[f"phi_k_hat[{i}]"] for i in (1, 2, 3)]
    touched = False
    for k in range(2000):  # inputs held: (24) pushes ϕ̂k against the box
        c.doStep(k * 1e-3, 1e-3)
        est = np.array(c.getReal(vr))
        assert np.all(est >= lo) and np.all(est <= hi)
        touched |= bool(np.any(est == lo) or np.any(est == hi))
    assert touched
    c.freeInstance()


def test_smooth_start_begins_with_zero_error_and_current():
    ts, u, e = closed_loop(0.2, {"blend_time": 1.0})
    assert np.abs(e[0]).max() == 0.0  # xd(0) = x(0)
    assert np.abs(u[0]).max() < 1e-9  # at rest on the reference: no feedback
    _, u_paper, e_paper = closed_loop(0.002)
    assert np.linalg.norm(e_paper[0]) > 0.6 and np.abs(u_paper).max() > 1000.0
    assert np.abs(u).max() < 0.05 * np.abs(u_paper).max()


def step_size_messages(steps):
    log = Recorder()
    c, cv = open_fmu(CONTROLLER, "controller", None, log)
    c.exitInitializationMode()
    statuses, t = [], 0.0
    for h in steps:
        statuses.append(c._functions["fmi2DoStep"](c.component, t, h, 0))
        t += h
    c.freeInstance()
    return statuses, [m for _, cat, m in log.messages if cat == "logStepSize"], log


def test_step_size_warning_at_1ms_with_the_paper_gains_and_not_at_1e_4():
    statuses, warnings, log = step_size_messages([1e-3] * 20)
    assert len(warnings) == 1, warnings  # once
    assert "h = 0.001" in warnings[0] and "bound" in warnings[0]
    assert statuses[0] == 1 and set(statuses[1:]) == {0}  # fmi2Warning on that step only
    statuses, warnings, log = step_size_messages([1e-4] * 20)
    assert warnings == [] and set(statuses) == {0}
    assert "step-size check" in log.text()  # the bound is logged at initialization
    # whenever the step changes: 1e-4 s, then 1 ms
    statuses, warnings, _ = step_size_messages([1e-4] * 5 + [1e-3] * 5)
    assert len(warnings) == 1 and statuses[5] == 1


@pytest.mark.parametrize("start, words", [
    ({"u_max[1]": -0.5}, ["u_max[1]", "> 0"]),
    ({"u_max[2]": -5.0}, ["u_max[2]", "> 0"]),
    ({"u_max[1]": float("nan")}, ["u_max[1]"]),
    ({"phi_k_min[2]": 0.5, "phi_k_max[2]": 0.4}, ["phi_k_min[2]", "phi_k_max"]),
    ({"phi_k_min[1]": 0.3, "phi_k_max[1]": 0.5},
     ["phi_k_hat0[1]", "phi_k_min"]),  # ϕ̂k(0) = 0.26 outside
    # one bound set, the other left at its default 0 (equal bounds = no box): refused
    ({"phi_k_min[1]": 0.3}, ["phi_k_min[1]", "phi_k_max", "equal bounds"]),
    ({"blend_time": -1.0}, ["blend_time", ">= 0"]),
    ({"blend_time": float("inf")}, ["blend_time", "finite"]),
    ({"step_check_KT[2]": 0.0}, ["step_check_KT[2]", "> 0"]),
    ({"step_check_phi_d[2]": -1.0}, ["step_check_phi_d", "positive definite"]),
])
def test_bad_robust_parameters_are_refused_with_the_parameter_named(start, words):
    refused_at_initialization(start, words)


def test_input_start_values_are_one_state_of_the_paper_arm():
    from fmpy import read_model_description
    md = {v.name: v for v in read_model_description(CONTROLLER).modelVariables}
    start = {n: float(md[n].start) for n in MEASURED}
    th1, th2 = start["theta[1]"], start["theta[2]"]
    assert (th1, th2) == pytest.approx((math.pi / 2, math.pi / 6), abs=1e-15)
    k = (0.31, 0.35 + 0.1 * math.cos(math.pi / 4), 0.1 * math.sin(math.pi / 4))
    x = (k[0] * math.cos(th1) + k[1] * math.cos(th1 + th2) - k[2] * math.sin(th1 + th2),
         k[0] * math.sin(th1) + k[1] * math.sin(th1 + th2) + k[2] * math.cos(th1 + th2))
    assert (start["x[1]"], start["x[2]"]) == pytest.approx(x, abs=1e-15)
    assert [start[n] for n in ("theta_dot[1]", "theta_dot[2]", "x_dot[1]", "x_dot[2]")] \
        == [0.0] * 4
    # A standalone run with the default experiment and a current limit stays bounded.
    r = simulate_fmu(str(CONTROLLER), stop_time=20.0,
                     start_values={"u_max[1]": 20.0, "u_max[2]": 20.0})
    assert np.all(np.isfinite(r["u[1]"])) and np.abs(r["u[1]"]).max() <= 20.0


def test_the_options_travel_with_the_serialized_fmu_state():
    # An instance with the options, serialized after a few steps, restored into an
    # instance with the defaults: it goes on exactly as the original (limit, box and
    # smooth start included), and differently from a default instance.
    start = {"u_max[1]": 2.0, "u_max[2]": 2.0, "blend_time": 1.0, **BOX}
    a, av = open_fmu(CONTROLLER, "a", start)
    a.exitInitializationMode()
    for k in range(3):
        a.doStep(k * 1e-4, 1e-4)
    data = a.serializeFMUstate(a.getFMUstate())
    b, bv = open_fmu(CONTROLLER, "b")
    b.exitInitializationMode()
    b.setFMUstate(b.deSerializeFMUstate(data))
    outputs = ["u[1]", "u[2]", "e[1]", "e[2]"] + ESTIMATES
    # inputs far from the start: saturates with the limit, not without
    inputs = [0.3, 1.0, 2.0, -1.0, 0.1, 0.5, 0.2, 0.3]
    for fmu, vr in ((a, av), (b, bv)):
        fmu.setReal([vr[n] for n in MEASURED], inputs)
        fmu.doStep(3e-4, 1e-4)
    ya, yb = a.getReal([av[n] for n in outputs]), b.getReal([bv[n] for n in outputs])
    assert ya == yb and max(abs(ya[0]), abs(ya[1])) == 2.0
    c, cv = open_fmu(CONTROLLER, "c")
    c.exitInitializationMode()
    c.setReal([cv[n] for n in MEASURED], inputs)
    c.doStep(0.0, 1e-4)
    assert max(abs(v) for v in c.getReal([cv["u[1]"], cv["u[2]"]])) > 2.0
    for fmu in (a, b, c):
        fmu.freeInstance()


@pytest.mark.slow
def test_along_run_step_bound_predicts_the_fmu_boundary_of_law_42_case_2(tmp_path):
    """The sliding-loop bound at initialization says 5.1 ms for (42) case 2; the loop
    diverges from 0.6 ms on. The along-run bound of ajfmu.step_modes (finite-difference
    linearisation of the one-step map of the Python twins) must place the boundary where
    the packaged FMUs, run by the native runner, find it: stable at 0.5 ms, diverging
    within the start transient at 0.6 ms; and its limiting mode must be the φ Γk term of
    (24) in dĴ/dt: with φ = 0 in the linearisation the fast eigenvalue disappears."""
    from ajfmu.step_modes import T_TRANSIENT, along_run_boundary, min_velocity_step_bound
    h_ok, b, h_bad = along_run_boundary("42", 2, [5e-4, 6e-4])
    assert (h_ok, h_bad) == (5e-4, 6e-4) and 5e-4 <= b < 6e-4, (h_ok, b, h_bad)
    c, p = cases.start_values("42", 2)
    fmu = run_driver(tmp_path, [(f"h{h}", h, T_TRANSIENT, c, p) for h in (5e-4, 6e-4)])
    assert fmu["h0.0005"]["outcome"] != "diverged", fmu["h0.0005"]
    assert fmu["h0.0006"]["outcome"] == "diverged", fmu["h0.0006"]
    # the mode: the bound along the run at 0.1 ms is below 1.5 ms with φ = 0.11 ...
    assert min_velocity_step_bound("42", 2, 1e-4)[0] < 1.5e-3
    # ... and with φ = 0 in the perturbed steps (same run) the velocity loop is slow
    assert min_velocity_step_bound("42", 2, 1e-4, fd_phi=0.0)[0] > 10e-3


# --- the remedies of the kinematic adaptation (issue 18) ---

@pytest.mark.slow
def test_python_twin_matches_the_fmu_with_the_remedies(controller_fmu):
    """A folded start (θ2(0) = 2.8 rad: det Ĵ(0) = -0.010 m², the true det J = 0.023 m²,
    both below the rule's floor 0.0596 m², so the projection acts from the first step),
    with the study's robust setting and both remedies: the FMU (Rust: the adjugate
    gradient of src/robust.rs) and the Python twin (the closed form of det Ĵ, differentiated
    by hand) agree; and the remedies change the estimates (they are not inert)."""
    from ajfmu import robust_settings
    csv, psv = cases.start_values("proposed", 2)
    psv = {**psv, "theta0[1]": 0.4, "theta0[2]": 2.8}
    # the study's robust setting of case 2 (current limit, box, smooth start, Γk rule)
    robust, _ = robust_settings.robust_params("22", 2, gk_rule=True, normalised=True)
    csv = {**csv, **robust, "det_J_hat_min": robust_settings.rule_det_floor()}
    with_remedies = fmu_matches_python_twin(controller_fmu, csv, psv)
    without = fmu_matches_python_twin(
        controller_fmu, {**csv, "det_J_hat_min": 0.0, "kinematic_normalisation": 0.0}, psv)
    assert not np.array_equal(with_remedies["u"], without["u"])
    det_floor_only = fmu_matches_python_twin(controller_fmu, {**csv, "kinematic_normalisation": 0.0}, psv)
    assert not np.array_equal(det_floor_only["u"], without["u"])


@pytest.mark.parametrize("start, words", [
    ({"det_J_hat_min": -1e-3}, ["det_J_hat_min", ">= 0"]),
    ({"det_J_hat_min": float("nan")}, ["det_J_hat_min"]),
    ({"kinematic_normalisation": -1.0}, ["kinematic_normalisation", ">= 0"]),
    ({"kinematic_normalisation": float("inf")}, ["kinematic_normalisation", "finite"]),
])
def test_bad_remedy_parameters_are_refused_with_the_parameter_named(start, words):
    refused_at_initialization(start, words)
