"""The controller FMU's online step-size check (issue 9; docs/design.md, "Online step-size
check"): the output step_bound, the one logStepSize warning with its limiting mode, and the
bound against the divergence boundary measured by step sweeps of the packaged FMUs
(fmpy for the warning, the native runner ajfmu-run for the sweeps, ajfmu.study_runs)."""
import math

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

from ajfmu import cases
from test_controller_options import CONTROLLER, MEASURED, PLANT, Recorder, open_fmu
from test_robust_options import run_driver

STEPS = [1e-4, 1.5e-4, 2e-4, 2.5e-4, 3e-4, 4e-4, 5e-4, 6e-4, 7e-4, 8e-4, 9e-4, 1e-3, 1.25e-3,
         1.5e-3, 2e-3]
TRANSIENT = 0.1
LAWS = {"22": "proposed", "41": "41", "42": "42"}
ONLINE = 2  # step_check = online (the default, initial, has no per-step cost)


def loop(law, case, h, seconds, controller=None):
    """Controller + plant FMUs of the paper's `case`, Gauss-Seidel at step h: (statuses of
    the controller's steps, the logStepSize messages, step_bound per step, the time the
    loop was refused or None)."""
    c_start, p_start = cases.start_values(LAWS[law], case)
    log = Recorder()
    c, cv = open_fmu(CONTROLLER, "controller",
                     {**c_start, "step_check": ONLINE, **(controller or {})}, log)
    p, pv = open_fmu(PLANT, "plant", p_start)
    p.exitInitializationMode()
    c_in, p_out = [cv[n] for n in MEASURED], [pv[n] for n in MEASURED]
    u_out, u_in = [cv["u[1]"], cv["u[2]"]], [pv["u[1]"], pv["u[2]"]]
    c.setReal(c_in, p.getReal(p_out))
    c.exitInitializationMode()
    statuses, bounds, refused = [], [], None
    for k in range(round(seconds / h)):
        t = k * h
        try:
            c.setReal(c_in, p.getReal(p_out))
            statuses.append(c._functions["fmi2DoStep"](c.component, t, h, 0))
            if statuses[-1] > 1:
                refused = t
                break
            bounds.append(c.getReal([cv["step_bound"]])[0])
            p.setReal(u_in, c.getReal(u_out))
            p.doStep(t, h)
        except FMICallException:
            refused = t
            break
    for fmu in (c, p):
        fmu.freeInstance()
    warnings = [m for _, cat, m in log.messages if cat == "logStepSize"]
    return statuses, warnings, np.array(bounds), refused


def test_warning_for_law_42_case_2_where_it_diverges_and_not_at_1e_4():
    # 0.6 ms: the loop diverges in the start transient (measured here: a component
    # refuses a step within 0.1 s); the check warns once, on an earlier step, naming the
    # phi Gamma_k term of (24) inside theta_ddot_r.
    h = 6e-4
    statuses, warnings, bounds, refused = loop("42", 2, h, TRANSIENT)
    assert refused is not None and refused < TRANSIENT, refused
    assert len(warnings) == 1, warnings
    k_warn = statuses.index(1)
    assert k_warn * h < refused and bounds[k_warn] < h
    assert "phi Gamma_k term of the kinematic adaptation (24)" in warnings[0], warnings[0]
    assert f"h = {h}" in warnings[0]
    # The bound at the first sample is the sliding loop's alone (phi_d_hat(0) = 0): far
    # above h, so the warning is the online check's, not the init check's.
    assert bounds[0] > 5 * h
    # 0.1 ms: no warning over 0.5 s through fmpy, and over the whole 20 s in the runner.
    statuses, warnings, bounds, refused = loop("42", 2, 1e-4, 0.5)
    assert refused is None and warnings == [] and set(statuses) == {0}
    assert bounds.min() > 1e-4


def test_step_bound_is_an_output_that_only_reads_the_state(tmp_path):
    # The canonical run with the check is the run without it: u is bit for bit what the
    # law gives (the Python twin in test_robust_options and the cross-check files pin u);
    # here: the output is finite and positive along a canonical run, the init check's
    # value at the start is the sliding loop's, and a bad tunable KT is refused.
    _, _, bounds, _ = loop("22", 1, 1e-4, 0.05)
    assert np.all(np.isfinite(bounds)) and np.all(bounds > 0)
    log = Recorder()
    c, cv = open_fmu(CONTROLLER, "controller", {"step_check": ONLINE}, log)
    c.exitInitializationMode()
    c.doStep(0.0, 1e-4)
    # tunable: a new KT is taken between steps (a larger KT, a smaller bound) ...
    before = c.getReal([cv["step_bound"]])[0]
    c.setReal([cv["step_check_KT[1]"], cv["step_check_KT[2]"]], [2.4, 2.0])
    c.doStep(1e-4, 1e-4)
    after = c.getReal([cv["step_bound"]])[0]
    assert after < 0.75 * before, (before, after)
    # ... and a bad one is refused by the step (fmi2Discard), naming the parameter
    c.setReal([cv["step_check_KT[2]"]], [0.0])
    assert c._functions["fmi2DoStep"](c.component, 2e-4, 1e-4, 0) == 2
    assert "step_check_KT[2]" in log.text()
    c.freeInstance()


@pytest.fixture(scope="module")
def sweep(tmp_path_factory):
    """The paper's step sweep of every law and case at its start pose through the
    native runner, with step_check_KT following the plant's KT schedule."""
    rows = []
    for law in ("22", "41", "42"):
        for case in (1, 2):
            c, p = cases.start_values(LAWS[law], case)
            c = {**c, "step_check_KT_from_plant": 1}
            rows += [(f"{law}|{case}|{h!r}", h, 20.0, c, p) for h in STEPS]
    return run_driver(tmp_path_factory.mktemp("sweep"), rows)


@pytest.mark.slow
@pytest.mark.parametrize("law, case", [(l, c) for l in ("22", "41", "42") for c in (1, 2)])
def test_online_bound_predicts_the_measured_boundary_within_a_factor_2(sweep, law, case):
    runs = [(h, sweep[f"{law}|{case}|{h!r}"]) for h in STEPS]

    def boundary(diverged):
        div = [h for h, r in runs if diverged(r)]
        ok = [h for h, r in runs if not diverged(r) and all(d > h for d in div)]
        return (max(ok) if ok else None), (min(div) if div else None)

    below, first = boundary(lambda r: r["outcome"] == "diverged")
    key = "min_step_bound_s"
    if below is None:
        # (42) case 1 diverges at every h (the collapse of phi_k_hat after 0.3-0.6 s, not
        # sampling): its sampling boundary is that of the start transient.
        assert (law, case) == ("42", 1)
        below, first = boundary(lambda r: r["outcome"] == "diverged"
                                and float(r["t_stop"]) < TRANSIENT)
        key = "min_step_bound_transient_s"
    assert below is not None and first is not None, runs
    # the bound along the largest h that does not diverge (so the divergence never
    # enters it), against the boundary c in (below, first]
    b = float(dict(runs)[below][key])
    assert first / 2 <= b <= 2 * below, (b, below, first)
    # at the smallest diverging h the bound fell below h before the loop was refused
    d = dict(runs)[first]
    t_warn, t_stop = float(d["t_step_bound_exceeded"]), float(d["t_stop"])
    assert not math.isnan(t_warn) and t_warn < t_stop, (t_warn, t_stop)
    # and at h = 0.1 ms it never did (for (42) case 1: not before the collapse)
    r01 = dict(runs)[1e-4]
    t01 = float(r01["t_step_bound_exceeded"])
    if (law, case) == ("42", 1):
        assert t01 > 0.3, t01
    else:
        assert math.isnan(t01) and int(r01["warning_steps"]) == 0, r01
