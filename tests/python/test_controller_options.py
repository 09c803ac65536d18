"""The controller FMU's options and its behaviour at the boundary, through fmpy:
external reference, velocity from filtered position, damped inverse near a singular
estimated Jacobian, variable step sizes, and refusals of bad parameters and inputs.

Each test drives the packaged FMUs directly with fmpy's FMU2Slave (no project driver), so
it checks what a user scripting fmpy sees.
"""
import math

import numpy as np
import pytest

from fmu_helpers import (CONTROLLER, MEASURED, PLANT, Recorder, closed_loop, open_fmu,
                         refused_at_initialization)


def paper_circle(t):
    """xd(t) of control-law.md, written out here independently of the FMU."""
    a = 0.54 + 3.0 * t
    xd = (0.33 + 0.1 * math.sin(a), 0.41 + 0.1 * math.cos(a))
    xd_dot = (0.3 * math.cos(a), -0.3 * math.sin(a))
    xd_ddot = (-0.9 * math.sin(a), -0.9 * math.cos(a))
    return xd, xd_dot, xd_ddot


def test_external_reference_equals_builtin_circle():
    _, u_int, _ = closed_loop(0.5)
    _, u_ext, _ = closed_loop(0.5, {"reference": 2}, reference=paper_circle)
    # Same equations, the circle evaluated by Python's libm instead of Rust's.
    assert np.max(np.abs(u_int - u_ext)) <= 1e-9 * np.max(np.abs(u_int))


def test_external_reference_is_used():
    # A reference that differs from the built-in circle must change u.
    shifted = lambda t: tuple(np.array(v) + d for v, d in zip(paper_circle(t), (0.05, 0, 0)))
    _, u_int, _ = closed_loop(0.05)
    _, u_ext, _ = closed_loop(0.05, {"reference": 2}, reference=shifted)
    assert np.max(np.abs(u_int - u_ext)) > 1e-3


@pytest.mark.slow
def test_velocity_from_filtered_position_converges():
    # For masters that have no task velocity: x is differentiated in the FMU.
    ts, _, es = closed_loop(20.0, {"velocity_source": 2, "velocity_filter_time_constant": 0.002})
    err = np.linalg.norm(es, axis=1)
    assert err[-1] < 3e-3
    late = err[ts >= 15.0]
    early = err[(ts >= 5.0) & (ts < 10.0)]
    assert np.sqrt(np.mean(late ** 2)) < np.sqrt(np.mean(early ** 2))


@pytest.mark.slow
def test_variable_step_sizes():
    # Alternating steps of 1e-4 and 5e-5 s: the loop still converges, as with fixed steps.
    ts, _, es = closed_loop(20.0, steps=lambda k: 1e-4 if k % 2 == 0 else 5e-5)
    assert np.linalg.norm(es[-1]) < 3e-3


def test_singular_estimated_jacobian_gives_finite_output_and_a_warning():
    log = Recorder()
    # phi_k_hat0 = [0.3, 0, 0]: det J_hat = 0.3 (0 s2 + 0 c2) = 0 for every theta.
    c, cv = open_fmu(CONTROLLER, "controller", {"phi_k_hat0[1]": 0.3, "phi_k_hat0[2]": 0.0,
                                                "phi_k_hat0[3]": 0.0}, log)
    # The arm at rest at theta = [pi/2, pi/6] (x from the true kinematics).
    c.setReal([cv[n] for n in MEASURED], [math.pi / 2, math.pi / 6, 0.0, 0.0,
                                          -0.271592, 0.638991, 0.0, 0.0])
    c.exitInitializationMode()
    outputs = [cv[n] for n in ("u[1]", "u[2]", "s[1]", "s[2]", "phi_k_hat[1]",
                               "phi_k_hat[2]", "phi_k_hat[3]")]
    statuses = []
    for k in range(100):
        statuses.append(c._functions["fmi2DoStep"](c.component, k * 1e-4, 1e-4, 0))
        assert all(math.isfinite(v) for v in c.getReal(outputs))
    assert set(statuses) <= {0, 1}  # fmi2OK or fmi2Warning, never worse
    warnings = [m for s, cat, m in log.messages if cat == "logStatusWarning"]
    assert len(warnings) == 1 and "singular" in warnings[0]  # once per episode
    c.freeInstance()


@pytest.mark.parametrize("parameter, value, words", [
    ("alpha", -1.0, ["alpha", "> 0"]),
    ("phi", -0.1, ["phi", ">= 0"]),
    ("phi", 0.5, ["alpha*phi <= 1"]),          # alpha = 3.2: alpha phi = 1.6 > 1
    ("Kr[2]", 0.0, ["Kr[2]", "> 0"]),
    ("K[1]", -0.8, ["K[1]", "> 0"]),
    ("Gamma_d[3]", 0.0, ["Gamma_d[3]"]),
    ("Gamma_a[1]", -1.0, ["Gamma_a[1]"]),
    ("velocity_filter_time_constant", 0.0, ["velocity_filter_time_constant"]),
    ("alpha", float("nan"), ["alpha", "finite"]),
])
def test_design_rule_violations_are_refused_with_the_parameter_named(parameter, value, words):
    # ... and the instance is usable again after fmi2Reset, with the start values back.
    refused_at_initialization({parameter: value}, words)


def test_nan_input_is_discarded_with_the_variable_named_and_nothing_changed():
    log = Recorder()
    c, cv = open_fmu(CONTROLLER, "controller", None, log)
    c.exitInitializationMode()
    c.doStep(0.0, 1e-4)
    outputs = [cv[n] for n in ("u[1]", "u[2]", "phi_k_hat[1]", "phi_d_hat[2]", "phi_a_hat[1]")]
    before = c.getReal(outputs)
    c.setReal([cv["theta_dot[2]"]], [float("nan")])
    status = c._functions["fmi2DoStep"](c.component, 1e-4, 1e-4, 0)
    assert status == 2  # fmi2Discard
    discards = [m for s, cat, m in log.messages if cat == "logStatusDiscard"]
    assert discards and "theta_dot[2]" in discards[-1]
    assert c.getReal(outputs) == before
    assert c.getRealStatus(2) == pytest.approx(1e-4)  # fmi2LastSuccessfulTime
    c.freeInstance()


def test_outputs_are_computed_in_initialization_mode():
    # FMI 2.0.5 §4.2.4: in initialization mode the outputs (the InitialUnknowns) can be
    # read, after the inputs and parameters they depend on are set. Masters such as
    # libcosim read them there to initialize connected FMUs.
    p, pv = open_fmu(PLANT, "plant", {"theta0[1]": 1.0, "theta0[2]": 0.5})
    theta, x = p.getReal([pv["theta[1]"], pv["theta[2]"]]), p.getReal([pv["x[1]"], pv["x[2]"]])
    assert theta == [1.0, 0.5]
    phi_k = (0.31, 0.35 + 0.1 * math.cos(math.pi / 4), 0.1 * math.sin(math.pi / 4))
    expected = (phi_k[0] * math.cos(1.0) + phi_k[1] * math.cos(1.5) - phi_k[2] * math.sin(1.5),
                phi_k[0] * math.sin(1.0) + phi_k[1] * math.sin(1.5) + phi_k[2] * math.cos(1.5))
    assert x == pytest.approx(expected, abs=1e-15)
    c, cv = open_fmu(CONTROLLER, "controller")
    measured = p.getReal([pv[n] for n in MEASURED])
    c.setReal([cv[n] for n in MEASURED], measured)
    u_init = c.getReal([cv["u[1]"], cv["u[2]"]])
    c.exitInitializationMode()
    u_after = c.getReal([cv["u[1]"], cv["u[2]"]])
    assert u_init == u_after and abs(u_init[0]) > 1.0
    for fmu in (c, p):
        fmu.freeInstance()


def test_fmpy_simulate_fmu_with_start_values():
    # The first thing many users try: fmpy.simulate_fmu with start values, which fmpy sets
    # in the instantiated state (inputs included) and in initialization mode.
    from fmpy import simulate_fmu
    r = simulate_fmu(str(PLANT), stop_time=0.5, step_size=1e-3,
                     start_values={"u[1]": 0.5, "theta0[1]": 0.3, "kt_source": 1})
    assert r["time"][-1] == pytest.approx(0.5)
    assert r["theta[1]"][0] == 0.3 and r["theta[1]"][-1] != 0.3
    assert np.all(np.isfinite(r["theta[2]"]))
    # The arm at rest on the paper's start point: the controller's u is the one it
    # computes there, whatever master sets the inputs.
    r = simulate_fmu(str(CONTROLLER), stop_time=1e-3, step_size=1e-4,
                     start_values={"law": 2, "theta[1]": math.pi / 2, "theta[2]": math.pi / 6,
                                   "x[1]": -0.271592, "x[2]": 0.638991})
    assert np.all(np.isfinite(r["u[1]"])) and abs(r["u[1]"][0]) > 1.0
