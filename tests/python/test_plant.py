"""The plant FMU against the Python arm model, energy conservation, and the closed loop
with both FMUs."""

import math

import numpy as np
import pytest

from ajfmu import arm, cases, cosim

PHI_D = (0.6278, 0.2875, 0.1162, 0.2013)


def _u(t):
    return (0.5 * math.sin(2 * t) + 0.2 * math.sin(7 * t),
            0.3 * math.cos(3 * t) - 0.1 * math.sin(11 * t))


def _open_loop(plant, steps, kt=None):
    """Drive a plant with the fixed input sequence u(t_k) held over each step."""
    plant.initialize(0.0)
    out = [plant.outputs()]
    t = 0.0
    for h in steps:
        plant.set_u(_u(t))
        if kt is not None:
            plant.set_kt(kt(t))
        plant.do_step(t, h)
        out.append(plant.outputs())
        t += h
    return np.array(out)


PLANT_SV = {"theta_dot0[1]": 0.4, "theta_dot0[2]": -0.8,
            "KT0[1]": 1.2, "KT0[2]": 1.0, "KT1[1]": 2.0, "KT1[2]": 1.2,
            "KT2[1]": 4.0, "KT2[2]": 3.0, "t_KT1": 0.7003, "t_KT2": 1.4003,
            "max_substep": 1e-4}


@pytest.mark.parametrize("steps", [
    pytest.param([1e-3] * 2000, id="h=1e-3"),
    pytest.param([1e-4] * 20000, id="h=1e-4"),
    pytest.param([1e-3, 2.5e-4, 5e-4, 2.5e-4] * 1000, id="variable-h"),
])
def test_plant_fmu_matches_python_arm(plant_fmu, steps):
    """Same input sequence, 2 s, KT schedule switching inside a step (midpoint rule)."""
    fmu = cosim.FMUPlant(plant_fmu, PLANT_SV)
    try:
        a = _open_loop(fmu, steps)
    finally:
        fmu.close()
    b = _open_loop(cosim.PythonPlant(PLANT_SV), steps)
    assert abs(b[-1, 1] - b[0, 1]) > 0.1  # the arm moves
    np.testing.assert_allclose(a[:, 0:2], b[:, 0:2], rtol=0, atol=1e-8)  # θ, rad
    np.testing.assert_allclose(a[:, 2:4], b[:, 2:4], rtol=0, atol=1e-8)  # θ̇
    np.testing.assert_allclose(a[:, 4:8], b[:, 4:8], rtol=0, atol=1e-8)  # x, ẋ


def test_plant_fmu_kt_input(plant_fmu):
    """kt_source = 2: KT comes from the KT[1..2] input."""
    sv = dict(PLANT_SV, kt_source=2)

    def kt(t):
        return (1.0 + 0.5 * math.sin(t), 2.0 - 0.3 * t)

    steps = [1e-3] * 2000
    fmu = cosim.FMUPlant(plant_fmu, sv)
    try:
        a = _open_loop(fmu, steps, kt)
        tau = fmu.get_tau()
    finally:
        fmu.close()
    b = _open_loop(cosim.PythonPlant(sv), steps, kt)
    np.testing.assert_allclose(a, b, rtol=0, atol=1e-8)
    t_last = 1999e-3
    u_last, kt_last = _u(t_last), kt(t_last)
    assert tau == pytest.approx([kt_last[0] * u_last[0], kt_last[1] * u_last[1]], rel=1e-12)


def test_plant_fmu_tau_is_kt_u(plant_fmu):
    fmu = cosim.FMUPlant(plant_fmu, cases.plant_start_values(2), t0=6.0)
    try:
        fmu.initialize(6.0)
        fmu.set_u([0.7, -0.4])
        fmu.do_step(6.0, 1e-3)  # in the second segment, KT = diag(2, 1.2)
        assert fmu.get_tau() == pytest.approx([1.4, -0.48], rel=1e-12)
    finally:
        fmu.close()


def test_plant_fmu_conserves_kinetic_energy(plant_fmu):
    sv = {"theta_dot0[1]": 2.0, "theta_dot0[2]": -3.0}
    fmu = cosim.FMUPlant(plant_fmu, sv)
    try:
        fmu.initialize(0.0)
        h = 1e-3
        y = fmu.outputs()
        e0 = arm.kinetic_energy(y[1], y[2:4], PHI_D)
        drift = 0.0
        for k in range(round(5.0 / h)):
            fmu.set_u([0.0, 0.0])
            fmu.do_step(k * h, h)
            y = fmu.outputs()
            drift = max(drift, abs(arm.kinetic_energy(y[1], y[2:4], PHI_D) - e0) / e0)
    finally:
        fmu.close()
    assert drift < 1e-9
    assert abs(y[1] - math.pi / 6) > 1.0  # the arm moved


@pytest.mark.slow
def test_closed_loop_plant_fmu_vs_python_arm(case1_fmu_controller_fmu_plant,
                                             case1_fmu_controller_python_arm):
    a, b = case1_fmu_controller_fmu_plant, case1_fmu_controller_python_arm
    assert a["diverged_at"] is None and b["diverged_at"] is None
    np.testing.assert_allclose(cosim.rmse(a), cosim.rmse(b), rtol=1e-3)


@pytest.mark.slow
def test_proposed_case1_error_at_20s_plant_fmu(case1_fmu_controller_fmu_plant):
    assert cosim.error_norm_at_end(case1_fmu_controller_fmu_plant) < 3e-3


@pytest.mark.slow
def test_proposed_case2_error_at_20s_plant_fmu(controller_fmu, plant_fmu):
    r = cosim.run_case("proposed", 2, controller="fmu", plant="fmu",
                       controller_path=controller_fmu, plant_path=plant_fmu)
    assert r["diverged_at"] is None
    assert cosim.error_norm_at_end(r) < 3e-3
    assert cosim.rmse_norm(r, 15, 20) < cosim.rmse_norm(r, 5, 10)
