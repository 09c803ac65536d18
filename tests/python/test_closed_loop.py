"""The controller FMU in closed loop with the Python arm model, and against the Python
controller model fed the same inputs."""

import math

import numpy as np
import pytest

from ajfmu import cases, cosim
from fmu_helpers import fmu_matches_python_twin


@pytest.mark.slow
def test_case1_error_at_20s_below_3mm(case1_fmu_controller_python_arm):
    r = case1_fmu_controller_python_arm
    assert r["diverged_at"] is None
    assert len(r["t"]) == 20001 and r["t"][-1] == pytest.approx(20.0)
    assert cosim.error_norm_at_end(r) < 3e-3


@pytest.mark.slow
def test_case1_error_decreases(case1_fmu_controller_python_arm):
    r = case1_fmu_controller_python_arm
    assert cosim.rmse_norm(r, 15, 20) < cosim.rmse_norm(r, 5, 10)


@pytest.mark.slow
def test_e_output_is_x_minus_paper_circle(case1_fmu_controller_python_arm):
    """The FMU's internal reference is the paper's circle: e = x - xd at every sample."""
    r = case1_fmu_controller_python_arm
    np.testing.assert_allclose(r["e"], r["x"] - r["xd"], rtol=0, atol=1e-12)


@pytest.mark.slow
def test_fmu_and_python_controllers_give_same_20s_run(case1_fmu_controller_python_arm,
                                                      case1_python_models):
    """Same plant, controller FMU vs Python controller, 20 s: the trajectories coincide."""
    a, b = case1_fmu_controller_python_arm, case1_python_models
    np.testing.assert_allclose(a["x"], b["x"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(cosim.rmse(a), cosim.rmse(b), rtol=1e-7)
    for name in ("phi_k_hat", "phi_d_hat", "phi_a_hat"):
        np.testing.assert_allclose(a[name], b[name], rtol=1e-7, atol=1e-10)


def test_u_valid_after_exit_initialization(controller_fmu):
    csv, psv = cases.start_values("proposed", 1)
    plant = cosim.PythonPlant(psv)
    plant.initialize(0.0)
    y = plant.outputs()
    fmu = cosim.FMUController(controller_fmu, csv)
    py = cosim.PythonController(csv)
    try:
        for c in (fmu, py):
            c.set_plant_outputs(y)
            c.initialize(0.0)
        u_fmu, u_py = fmu.get_outputs(), py.get_outputs()
        assert all(math.isfinite(v) for v in u_fmu)
        assert abs(u_fmu[0]) > 1.0  # far from the circle at t = 0: a large current
        np.testing.assert_allclose(u_fmu, u_py, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(fmu.get_estimates(), py.get_estimates(), rtol=0,
                                   atol=0)
    finally:
        fmu.close()


@pytest.mark.parametrize("case", [1, 2])
@pytest.mark.parametrize("law", ["proposed", "41", "42"])
def test_fmu_u_matches_python_controller(controller_fmu, law, case):
    """0.5 s of closed loop (FMU controller + Python arm), the Python controller as a
    shadow on the same inputs at every step: u agrees to 1e-9 (relative, or absolute
    below 1 A), and so do the estimates at the end (for (42) too: ϕ̂a does not enter u
    there, but control-law.md says the comparison laws keep the same adaptation laws, so
    both implementations integrate (26))."""
    r = fmu_matches_python_twin(controller_fmu, *cases.start_values(law, case))
    assert np.abs(r["u"]).max() > 10.0  # the comparison covers the large initial currents


def test_fmu_u_matches_python_controller_variable_steps(controller_fmu):
    """Variable communication steps: FMU and Python controller stay identical."""
    csv, psv = cases.start_values("proposed", 2)
    ctrl = cosim.FMUController(controller_fmu, csv)
    py = cosim.PythonController(csv)
    plant = cosim.PythonPlant(psv)
    try:
        plant.initialize(0.0)
        y = plant.outputs()
        for c in (ctrl, py):
            c.set_plant_outputs(y)
            c.initialize(0.0)
        t = 0.0
        steps = [1e-4, 5e-5, 2e-5, 1.3e-4] * 500
        for h in steps:
            for c in (ctrl, py):
                c.set_plant_outputs(y)
                c.do_step(t, h)
            u = ctrl.get_u()
            np.testing.assert_allclose(u, py.get_u(), rtol=1e-9, atol=1e-9)
            plant.set_u(u)
            plant.do_step(t, h)
            y = plant.outputs()
            t += h
        np.testing.assert_allclose(ctrl.get_estimates(), py.get_estimates(), rtol=1e-9,
                                   atol=1e-12)
    finally:
        ctrl.close()


def test_fmu_u_matches_python_controller_filtered_velocity(controller_fmu):
    """velocity_source = 2 (x differentiated by the first-order filter inside the
    controller), 0.5 s of closed loop with the Python controller as a shadow."""
    csv, psv = cases.start_values("proposed", 1)
    csv.update(velocity_source=2, velocity_filter_time_constant=0.002)
    ctrl = cosim.FMUController(controller_fmu, csv)
    shadow = cosim.PythonController(csv)
    try:
        r = cosim.simulate(ctrl, cosim.PythonPlant(psv), t_end=0.5, shadow=shadow)
    finally:
        ctrl.close()
    assert r["shadow_max_rel_du"] < 1e-9, r["shadow_max_abs_du"]
    # the filter, not the x_dot input, is used: the run differs from the measured-ẋ run
    csv["velocity_source"] = 1
    ref = cosim.simulate(cosim.PythonController(csv), cosim.PythonPlant(psv), t_end=0.5)
    assert np.abs(r["u"] - ref["u"]).max() > 1e-3


def test_design_rule_violation_refused_by_fmu(controller_fmu):
    """α φ > 1 breaks Sec. 3.3: fmi2ExitInitializationMode fails, as in the Python model."""
    ctrl = cosim.FMUController(controller_fmu, {"alpha": 10.0, "phi": 0.11})
    try:
        ctrl.set_plant_outputs([0.0] * 8)
        with pytest.raises(Exception):
            ctrl.initialize(0.0)
    finally:
        ctrl.close()
    with pytest.raises(ValueError):
        cosim.PythonController({"alpha": 10.0, "phi": 0.11})
