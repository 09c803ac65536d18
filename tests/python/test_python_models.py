"""The independent Python models against identities and independent computations."""

import math
import random

import numpy as np
import pytest

from ajfmu import arm, cases, cosim
from ajfmu.controller import (AdaptiveJacobianController, circle_reference, inverse2,
                              jacobian_rate, yd_regressor, yk_regressor)

PHI_D = (0.6278, 0.2875, 0.1162, 0.2013)
PHI_K = arm.phi_k_from_geometry(0.31, 0.35, 0.10, math.pi / 4)
rng = random.Random(20200905)


def rand_vec(n, scale=1.0):
    return tuple(rng.uniform(-scale, scale) for _ in range(n))


def mat(m):
    return np.array(m, dtype=float)


SAMPLES = [(rand_vec(2, math.pi), rand_vec(2, 2.0), rand_vec(2, 2.0), rand_vec(2, 5.0))
           for _ in range(20)]


# --- arm ---------------------------------------------------------------------------------

def test_phi_k_from_geometry():
    assert PHI_K == pytest.approx((0.31, 0.420711, 0.070711), abs=1e-6)


def test_forward_kinematics_is_two_links_plus_offset_object():
    # x = l1 [c1, s1] + l2 [c12, s12] + lo [cos(θ1 + θ2 + θo), sin(θ1 + θ2 + θo)]
    for theta, *_ in SAMPLES:
        t1, t2 = theta
        expected = (0.31 * math.cos(t1) + 0.35 * math.cos(t1 + t2)
                    + 0.1 * math.cos(t1 + t2 + math.pi / 4),
                    0.31 * math.sin(t1) + 0.35 * math.sin(t1 + t2)
                    + 0.1 * math.sin(t1 + t2 + math.pi / 4))
        assert arm.forward_kinematics(theta, PHI_K) == pytest.approx(expected, abs=1e-15)


def test_jacobian_matches_finite_differences():
    eps = 1e-6
    for theta, *_ in SAMPLES:
        J = mat(arm.jacobian(theta, PHI_K))
        for j in range(2):
            tp = list(theta)
            tm = list(theta)
            tp[j] += eps
            tm[j] -= eps
            col = (np.array(arm.forward_kinematics(tp, PHI_K))
                   - np.array(arm.forward_kinematics(tm, PHI_K))) / (2 * eps)
            np.testing.assert_allclose(J[:, j], col, atol=1e-10)


def test_det_jacobian():
    for theta, *_ in SAMPLES:
        p1, p2, p3 = PHI_K
        expected = p1 * (p2 * math.sin(theta[1]) + p3 * math.cos(theta[1]))
        assert np.linalg.det(mat(arm.jacobian(theta, PHI_K))) == pytest.approx(expected,
                                                                            rel=1e-12)


def test_mdot_minus_2c_is_skew_symmetric():
    eps = 1e-6
    for theta, theta_dot, *_ in SAMPLES:
        def M(t2):
            m11, m12, m22 = arm.mass_matrix(t2, PHI_D)
            return mat([[m11, m12], [m12, m22]])
        mdot = (M(theta[1] + eps) - M(theta[1] - eps)) / (2 * eps) * theta_dot[1]
        N = mdot - 2 * mat(arm.coriolis_matrix(theta[1], theta_dot, PHI_D))
        np.testing.assert_allclose(N + N.T, 0.0, atol=1e-9)


def test_kt_schedule_and_midpoint_rule():
    a = arm.PlanarArm(cases.plant_start_values(2))
    a.initialize(0.0)
    assert a.kt_at(4.99) == (1.2, 1.0)
    assert a.kt_at(5.0) == (2.0, 1.2)
    assert a.kt_at(12.999) == (2.0, 1.2)
    assert a.kt_at(13.0) == (4.0, 3.0)
    # a step [4.9999, 5.0] uses KT at its midpoint: the first segment
    a.set_u((1.0, 1.0))
    a.do_step(5.0 - 1e-4, 1e-4)
    assert a.kt == (1.2, 1.0)
    a.do_step(5.0, 1e-4)
    assert a.kt == (2.0, 1.2)


@pytest.mark.slow
def test_kinetic_energy_conserved_with_zero_input():
    plant = arm.PlanarArm({"theta_dot0[1]": 2.0, "theta_dot0[2]": -3.0})
    plant.initialize(0.0)
    e0 = plant.kinetic_energy()
    h = 1e-4
    drift = 0.0
    for k in range(round(5.0 / h)):
        plant.set_u((0.0, 0.0))
        plant.do_step(k * h, h)
        drift = max(drift, abs(plant.kinetic_energy() - e0) / e0)
    assert drift < 1e-9
    # and the motion is not trivial
    assert abs(plant.state[1] - math.pi / 6) > 1.0


def test_power_balance_with_input():
    """d/dt (½ θ̇ᵀ M θ̇) = θ̇ᵀ KT u: energy gained over a step = work of the torque."""
    plant = arm.PlanarArm({"theta_dot0[1]": 0.5, "theta_dot0[2]": -0.3,
                           "KT0[1]": 1.5, "KT0[2]": 0.7})
    plant.initialize(0.0)
    h = 1e-3
    work = 0.0
    e0 = plant.kinetic_energy()
    for k in range(2000):
        t = k * h
        u = (math.sin(3 * t), 0.5 * math.cos(2 * t))
        w_before = plant.state[2:]
        plant.set_u(u)
        plant.do_step(t, h)
        w_after = plant.state[2:]
        tau = (1.5 * u[0], 0.7 * u[1])
        # trapezoidal power integral; O(h^2) error
        work += 0.5 * h * sum(ti * (wb + wa) for ti, wb, wa in zip(tau, w_before, w_after))
    assert plant.kinetic_energy() - e0 == pytest.approx(work, rel=1e-5)


def test_x_dot_is_derivative_of_x_along_motion():
    plant = arm.PlanarArm({"theta_dot0[1]": 1.0, "theta_dot0[2]": 2.0})
    plant.initialize(0.0)
    h = 1e-5
    ys = []
    for k in range(3):
        ys.append(plant.outputs())
        plant.set_u((0.3, -0.2))
        plant.do_step(k * h, h)
    fd = ((ys[2][4] - ys[0][4]) / (2 * h), (ys[2][5] - ys[0][5]) / (2 * h))
    assert fd == pytest.approx(ys[1][6:8], abs=1e-8)


def test_rk4_is_fourth_order():
    def final_theta(n):
        state = (0.3, 0.5, 1.0, -2.0)
        return arm.rk4_interval(state, (0.4, -0.1), 0.5, n, PHI_D)
    ref = final_theta(4096)
    e1 = max(abs(a - b) for a, b in zip(final_theta(16), ref))
    e2 = max(abs(a - b) for a, b in zip(final_theta(32), ref))
    assert 12 < e1 / e2 < 20  # 2^4 = 16


# --- controller --------------------------------------------------------------------------

def test_yd_regressor_is_m_a_plus_c_v():
    for theta, theta_dot, v, a in SAMPLES:
        m11, m12, m22 = arm.mass_matrix(theta[1], PHI_D)
        M = mat([[m11, m12], [m12, m22]])
        C = mat(arm.coriolis_matrix(theta[1], theta_dot, PHI_D))
        expected = M @ np.array(a) + C @ np.array(v)
        np.testing.assert_allclose(mat(yd_regressor(theta, theta_dot, v, a)) @ PHI_D,
                                   expected, atol=1e-13)


def test_yk_regressor_is_j_zeta():
    for theta, zeta, *_ in SAMPLES:
        np.testing.assert_allclose(mat(yk_regressor(theta, zeta)) @ PHI_K,
                                   mat(arm.jacobian(theta, PHI_K)) @ zeta, atol=1e-14)


def test_jacobian_rate_matches_finite_differences():
    eps = 1e-6
    for theta, theta_dot, *_ in SAMPLES:
        tp = [q + eps * w for q, w in zip(theta, theta_dot)]
        tm = [q - eps * w for q, w in zip(theta, theta_dot)]
        fd = (mat(arm.jacobian(tp, PHI_K)) - mat(arm.jacobian(tm, PHI_K))) / (2 * eps)
        np.testing.assert_allclose(mat(jacobian_rate(theta, theta_dot, PHI_K)), fd,
                                   atol=1e-9)


def test_inverse2_and_damping():
    J = arm.jacobian((0.4, 1.1), PHI_K)
    inv, damped = inverse2(J, 1e-6)
    assert not damped
    np.testing.assert_allclose(mat(inv) @ mat(J), np.eye(2), atol=1e-13)
    singular = arm.jacobian((0.4, -math.atan2(PHI_K[2], PHI_K[1])), PHI_K)
    inv, damped = inverse2(singular, 1e-6)
    assert damped and all(math.isfinite(v) for row in inv for v in row)


def test_circle_reference_derivatives():
    c, r, w, p = (0.33, 0.41), 0.1, 3.0, 0.54
    eps = 1e-6
    for t in (0.0, 1.3, 17.2):
        xd, xdd, xddd = circle_reference(t, c, r, w, p)
        assert xd == pytest.approx((0.33 + 0.1 * math.sin(0.54 + 3 * t),
                                    0.41 + 0.1 * math.cos(0.54 + 3 * t)), abs=1e-15)
        xp, vp, _ = circle_reference(t + eps, c, r, w, p)
        xm, vm, _ = circle_reference(t - eps, c, r, w, p)
        assert xdd == pytest.approx([(a - b) / (2 * eps) for a, b in zip(xp, xm)], abs=1e-8)
        assert xddd == pytest.approx([(a - b) / (2 * eps) for a, b in zip(vp, vm)], abs=1e-7)


def _prescribed_motion(t):
    """A smooth joint motion θ(t) and its derivative, for open-loop controller tests."""
    return ((1.2 + 0.3 * math.sin(2 * t), 0.9 + 0.2 * math.cos(3 * t)),
            (0.6 * math.cos(2 * t), -0.6 * math.sin(3 * t)))


def _drive_open_loop(ctrl, t, h):
    theta, theta_dot = _prescribed_motion(t)
    x = arm.forward_kinematics(theta, PHI_K)
    J = arm.jacobian(theta, PHI_K)
    x_dot = (J[0][0] * theta_dot[0] + J[0][1] * theta_dot[1],
             J[1][0] * theta_dot[0] + J[1][1] * theta_dot[1])
    ctrl.set_inputs(theta, theta_dot, x, x_dot)
    ctrl.do_step(t, h)


def test_theta_r_ddot_is_total_derivative_of_theta_r_dot():
    """(17): θ̈r = d/dt θ̇r along the motion, including the ϕ̂k adaptation (24).

    Far from the circle the term J(θ; dϕ̂k/dt) θ̇r dominates θ̈r (about 700 of 700 rad/s²
    here): dropping it, or using a partial derivative, fails this test by orders of
    magnitude. The finite difference has an O(h) error from the Euler update of ϕ̂k.
    """
    ctrl = AdaptiveJacobianController()
    h = 1e-7
    t = 0.2
    rows = []
    for k in range(3):
        _drive_open_loop(ctrl, t + k * h, h)
        rows.append((ctrl.theta_r_dot, ctrl.theta_r_ddot))
    fd = [(a - b) / (2 * h) for a, b in zip(rows[2][0], rows[0][0])]
    assert rows[1][1] == pytest.approx(fd, rel=1e-4)
    assert abs(rows[1][1][0]) > 100.0


def test_sliding_vector_and_reference_velocity():
    ctrl = AdaptiveJacobianController()
    theta, theta_dot = _prescribed_motion(0.7)
    x = arm.forward_kinematics(theta, PHI_K)
    ctrl.set_inputs(theta, theta_dot, x, (0.01, -0.02))
    ctrl.initialize(0.7)
    xd, xdd, _ = circle_reference(0.7, (0.33, 0.41), 0.1, 3.0, 0.54)
    dx = np.subtract(x, xd)
    assert ctrl.e == pytest.approx(tuple(dx), abs=1e-15)
    # (16): Ĵ θ̇r = ẋd - α Δx, (9): s = θ̇ - θ̇r
    Jh = mat(arm.jacobian(theta, (0.26, 0.08, 0.07)))
    thr = np.linalg.solve(Jh, np.array(xdd) - 3.2 * dx)
    assert ctrl.s == pytest.approx(tuple(np.array(theta_dot) - thr), rel=1e-12)


def _law_outputs(law, **extra):
    sv = {"law": law, "phi_a_hat0[1]": -19.0, "phi_a_hat0[2]": -16.0,
          "phi_d_hat0[1]": 0.3, "phi_d_hat0[3]": 0.05}
    sv.update(extra)
    ctrl = AdaptiveJacobianController(sv)
    theta, theta_dot = _prescribed_motion(0.4)
    ctrl.set_inputs(theta, theta_dot, arm.forward_kinematics(theta, PHI_K), (0.02, 0.01))
    ctrl.initialize(0.4)
    return ctrl


def test_laws_22_41_42():
    c22 = _law_outputs(1)
    delta = np.array(c22.delta_o)
    K = np.array([0.8, 0.9])
    pa = np.array([-19.0, -16.0])
    # (23): δo = Kr s - Yd ϕ̂d; (22) = -K⁻¹ diag(1 - ϕ̂a) δo
    Yd = mat(yd_regressor(c22.theta, c22.theta_dot, c22.theta_r_dot, c22.theta_r_ddot))
    ydp = Yd @ np.array([0.3, 0.0, 0.05, 0.0])
    np.testing.assert_allclose(delta, 3.5 * np.array(c22.s) - ydp, rtol=1e-12)
    np.testing.assert_allclose(c22.u, -(1 - pa) * delta / K, rtol=1e-12)
    # (42): K⁻¹ (-Kr s + Yd ϕ̂d) = -K⁻¹ δo
    c42 = _law_outputs(3)
    np.testing.assert_allclose(c42.u, -delta / K, rtol=1e-12)
    # (41): K⁻¹ (-Ĵᵀ (Kv Δẋ + Kp Δx) + Yd ϕ̂d + diag(δo) ϕ̂a)
    c41 = _law_outputs(2, **{"Kv[1]": 3.0, "Kv[2]": 4.0, "Kp[1]": 9.0, "Kp[2]": 11.0})
    Jh = mat(arm.jacobian(c41.theta, (0.26, 0.08, 0.07)))
    xd, xdd, _ = circle_reference(0.4, (0.33, 0.41), 0.1, 3.0, 0.54)
    dx = np.subtract(c41.x, xd)
    dxd = np.subtract(c41.x_dot, xdd)
    f = np.array([3.0, 4.0]) * dxd + np.array([9.0, 11.0]) * dx
    np.testing.assert_allclose(c41.u, (-Jh.T @ f + ydp + delta * pa) / K, rtol=1e-12)


def test_adaptation_laws_explicit_euler():
    ctrl = _law_outputs(1)
    th, thd, thr, thrr = ctrl.theta, ctrl.theta_dot, ctrl.theta_r_dot, ctrl.theta_r_ddot
    s = np.array(ctrl.s)
    delta = np.array(ctrl.delta_o)
    pk0, pd0, pa0 = map(np.array, ctrl.estimates())
    xd, xdd, _ = circle_reference(0.4, (0.33, 0.41), 0.1, 3.0, 0.54)
    dx = np.subtract(ctrl.x, xd)
    dxd = np.subtract(ctrl.x_dot, xdd)
    h = 1e-3
    ctrl.do_step(0.4, h)
    pk1, pd1, pa1 = map(np.array, ctrl.estimates())
    Yk = mat(yk_regressor(th, thr))
    Yd = mat(yd_regressor(th, thd, thr, thrr))
    np.testing.assert_allclose(pk1, pk0 + h * 2.8 * Yk.T @ (0.11 * dxd + dx), rtol=1e-12)  # (24)
    np.testing.assert_allclose(pd1, pd0 - h * 0.001 * Yd.T @ s, rtol=1e-12, atol=1e-15)  # (25)
    np.testing.assert_allclose(pa1, pa0 - h * 0.001 * delta * s, rtol=1e-12)  # (26)


def test_design_rules_refused():
    for bad in ({"alpha": 0.0}, {"phi": -0.1}, {"alpha": 10.0, "phi": 0.11},
                {"K[2]": 0.0}, {"Gamma_a[1]": -1.0}, {"Gamma_k[3]": 0.0}):
        with pytest.raises(ValueError):
            AdaptiveJacobianController(bad)


@pytest.mark.slow
def test_python_closed_loop_case1_converges(case1_python_models):
    """Both Python models, case 1, proposed law: the reference run of the FMU tests."""
    r = case1_python_models
    assert r["diverged_at"] is None
    assert len(r["t"]) == 20001 and r["t"][-1] == pytest.approx(20.0)
    assert cosim.error_norm_at_end(r) < 3e-3
    assert cosim.rmse_norm(r, 15, 20) < cosim.rmse_norm(r, 5, 10)
