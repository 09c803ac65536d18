"""The paper's 2-DOF planar arm with DC motors, (1)-(3), in plain Python floats.

Written from control-law.md, independently of the Rust plant FMU, so that the two can
be tested against each other:

    M(θ) θ̈ + C(θ, θ̇) θ̇ = KT u,   x = f(θ),   ẋ = J(θ) θ̇

with the 4-parameter dynamics ϕd = [a1, a2, a3, a4]

    M11 = a1 + 2 a3 c2 + 2 a4 s2,  M12 = M21 = a2 + a3 c2 + a4 s2,  M22 = a2
    h = a3 s2 - a4 c2,  C = [[-h θ̇2, -h (θ̇1 + θ̇2)], [h θ̇1, 0]]

and the kinematics (40), ϕk = [l1, l2 + lo cos θo, lo sin θo]

    x = ϕk1 [c1, s1] + ϕk2 [c12, s12] + ϕk3 [-s12, c12].

`PlanarArm` has the same parameters, inputs, outputs and step semantics as
PlanarArmPlant.fmu: u (and KT when kt_source = 2) held over a communication step, KT from
the schedule evaluated at the step's midpoint, classical RK4 with equal sub-steps of at most
`max_substep`. The 2x2 algebra is written out by hand: for this size plain floats and `math`
are an order of magnitude faster than numpy, and 200,000 steps must take seconds.
"""

import math

# ---------------------------------------------------------------------------------------
# Model functions (also used by the controller model and the tests)
# ---------------------------------------------------------------------------------------


def phi_k_from_geometry(l1, l2, lo, theta_o):
    """ϕk = [l1, l2 + lo cos θo, lo sin θo] (40)."""
    return (l1, l2 + lo * math.cos(theta_o), lo * math.sin(theta_o))


def forward_kinematics(theta, phik):
    """x = f(θ; ϕk) (40)."""
    t1, t2 = theta
    p1, p2, p3 = phik
    c1, s1 = math.cos(t1), math.sin(t1)
    c12, s12 = math.cos(t1 + t2), math.sin(t1 + t2)
    return (p1 * c1 + p2 * c12 - p3 * s12, p1 * s1 + p2 * s12 + p3 * c12)


def jacobian(theta, phik):
    """J(θ; ϕk) = ∂f/∂θ as ((J11, J12), (J21, J22))."""
    t1, t2 = theta
    p1, p2, p3 = phik
    c1, s1 = math.cos(t1), math.sin(t1)
    c12, s12 = math.cos(t1 + t2), math.sin(t1 + t2)
    j12 = -p2 * s12 - p3 * c12
    j22 = p2 * c12 - p3 * s12
    return ((-p1 * s1 + j12, j12), (p1 * c1 + j22, j22))


def mass_matrix(theta2, phid):
    """M(θ) as (M11, M12, M22); M depends on θ2 only."""
    a1, a2, a3, a4 = phid
    c2, s2 = math.cos(theta2), math.sin(theta2)
    m12 = a2 + a3 * c2 + a4 * s2
    return (a1 + 2.0 * a3 * c2 + 2.0 * a4 * s2, m12, a2)


def coriolis_matrix(theta2, theta_dot, phid):
    """C(θ, θ̇) as ((C11, C12), (C21, C22))."""
    a3, a4 = phid[2], phid[3]
    h = a3 * math.sin(theta2) - a4 * math.cos(theta2)
    w1, w2 = theta_dot
    return ((-h * w2, -h * (w1 + w2)), (h * w1, 0.0))


def kinetic_energy(theta2, theta_dot, phid):
    """½ θ̇ᵀ M(θ) θ̇."""
    m11, m12, m22 = mass_matrix(theta2, phid)
    w1, w2 = theta_dot
    return 0.5 * (m11 * w1 * w1 + 2.0 * m12 * w1 * w2 + m22 * w2 * w2)


def kt_schedule(t, kt0, kt1, kt2, t_kt1, t_kt2):
    """Piecewise-constant KT: KT0 on t < t_KT1, KT1 on t_KT1 <= t < t_KT2, KT2 after."""
    if t < t_kt1:
        return kt0
    if t < t_kt2:
        return kt1
    return kt2


def rk4_interval(state, tau, h, n, phid):
    """Integrate θ̈ = M⁻¹ (τ - C θ̇) over h with n equal RK4 sub-steps, τ held.

    `state` is (θ1, θ2, θ̇1, θ̇2); returns the new state tuple. θ1 does not appear in the
    dynamics, so only cos θ2 and sin θ2 are evaluated.
    """
    a1, a2, a3, a4 = phid
    tau1, tau2 = tau

    def accel(t2, w1, w2):
        c2, s2 = math.cos(t2), math.sin(t2)
        m11 = a1 + 2.0 * a3 * c2 + 2.0 * a4 * s2
        m12 = a2 + a3 * c2 + a4 * s2
        hh = a3 * s2 - a4 * c2
        # r = τ - C θ̇
        r1 = tau1 + hh * (w2 * w1 + (w1 + w2) * w2)
        r2 = tau2 - hh * w1 * w1
        det = m11 * a2 - m12 * m12
        return (a2 * r1 - m12 * r2) / det, (m11 * r2 - m12 * r1) / det

    q1, q2, w1, w2 = state
    dt = h / n
    half = 0.5 * dt
    sixth = dt / 6.0
    for _ in range(n):
        # k1
        e1, e2 = accel(q2, w1, w2)
        # k2 at q + dt/2 * k1
        w1b, w2b = w1 + half * e1, w2 + half * e2
        f1, f2 = accel(q2 + half * w2, w1b, w2b)
        # k3 at q + dt/2 * k2
        w1c, w2c = w1 + half * f1, w2 + half * f2
        g1, g2 = accel(q2 + half * w2b, w1c, w2c)
        # k4 at q + dt * k3
        w1d, w2d = w1 + dt * g1, w2 + dt * g2
        k1, k2 = accel(q2 + dt * w2c, w1d, w2d)
        q1 += sixth * (w1 + 2.0 * w1b + 2.0 * w1c + w1d)
        q2 += sixth * (w2 + 2.0 * w2b + 2.0 * w2c + w2d)
        w1 += sixth * (e1 + 2.0 * f1 + 2.0 * g1 + k1)
        w2 += sixth * (e2 + 2.0 * f2 + 2.0 * g2 + k2)
    return (q1, q2, w1, w2)


def substeps(h, max_substep):
    """Number of equal sub-steps of at most max_substep covering h (at least 1)."""
    return max(1, math.ceil(h / max_substep * (1.0 - 1e-12)))


# ---------------------------------------------------------------------------------------
# The plant with the FMU's interface
# ---------------------------------------------------------------------------------------

# Parameter defaults of PlanarArmPlant.fmu (= the paper's case 1 with the repaired geometry).
PLANT_DEFAULTS = {
    "phi_d[1]": 0.6278, "phi_d[2]": 0.2875, "phi_d[3]": 0.1162, "phi_d[4]": 0.2013,
    "l1": 0.31, "l2": 0.35, "lo": 0.10, "theta_o": math.pi / 4,
    "theta0[1]": math.pi / 2, "theta0[2]": math.pi / 6,
    "theta_dot0[1]": 0.0, "theta_dot0[2]": 0.0,
    "kt_source": 1,
    "KT0[1]": 1.2, "KT0[2]": 1.0,
    "KT1[1]": 1.2, "KT1[2]": 1.0,
    "KT2[1]": 1.2, "KT2[2]": 1.0,
    "t_KT1": 5.0, "t_KT2": 13.0,
    "max_substep": 2.5e-5,
    "max_joint_rate": 1e4,
}


class ArmDiverged(RuntimeError):
    """The arm's state became non-finite (the FMU answers fmi2Discard in this case)."""


class PlanarArm:
    """Python twin of PlanarArmPlant.fmu.

    Parameters are given by their FMI names (e.g. ``{"KT1[1]": 2.0}``); unknown names are
    an error. Use: ``initialize(t0)``, then per communication step ``set_u((u1, u2))``
    (and ``set_kt`` when kt_source = 2), ``do_step(t, h)``, ``outputs()``.
    """

    def __init__(self, start_values=None):
        p = dict(PLANT_DEFAULTS)
        for name, value in (start_values or {}).items():
            if name not in p:
                raise KeyError(f"PlanarArm has no parameter {name!r}")
            p[name] = value
        self.params = p
        self.phid = tuple(float(p[f"phi_d[{i}]"]) for i in (1, 2, 3, 4))
        self.phik = phi_k_from_geometry(p["l1"], p["l2"], p["lo"], p["theta_o"])
        self.kt_source = int(p["kt_source"])
        self.kt_segments = tuple(
            (float(p[f"KT{j}[1]"]), float(p[f"KT{j}[2]"])) for j in (0, 1, 2)
        )
        self.t_kt1, self.t_kt2 = float(p["t_KT1"]), float(p["t_KT2"])
        self.max_substep = float(p["max_substep"])
        self.max_joint_rate = float(p["max_joint_rate"])
        self.u = (0.0, 0.0)
        self.kt_input = self.kt_segments[0]
        self.state = None
        self.t = None
        self.kt = self.kt_segments[0]

    def initialize(self, t0=0.0):
        p = self.params
        self.state = (float(p["theta0[1]"]), float(p["theta0[2]"]),
                      float(p["theta_dot0[1]"]), float(p["theta_dot0[2]"]))
        self.t = t0
        self.kt = self.kt_at(t0)

    def kt_at(self, t):
        if self.kt_source == 2:
            return self.kt_input
        k0, k1, k2 = self.kt_segments
        return kt_schedule(t, k0, k1, k2, self.t_kt1, self.t_kt2)

    def set_u(self, u):
        """u = (u1, u2), held over the next step."""
        self.u = (u[0], u[1])

    def set_kt(self, kt):
        """KT = (kt1, kt2) for the next step (used when kt_source = 2)."""
        self.kt_input = (kt[0], kt[1])

    def do_step(self, t, h):
        """Advance over [t, t + h] with u held and KT evaluated at t + h/2."""
        kt = self.kt_at(t + 0.5 * h)
        self.kt = kt
        tau = (kt[0] * self.u[0], kt[1] * self.u[1])
        try:
            new = rk4_interval(self.state, tau, h, substeps(h, self.max_substep), self.phid)
        except (ValueError, OverflowError, ZeroDivisionError) as exc:  # cos(inf), ...
            raise ArmDiverged(f"arm state non-finite in step at t = {t}: {exc}") from exc
        if not all(math.isfinite(v) for v in new):
            raise ArmDiverged(f"arm state non-finite at t = {t + h}: {new}")
        if max(abs(new[2]), abs(new[3])) > self.max_joint_rate:
            raise ArmDiverged(f"|θ̇| > max_joint_rate = {self.max_joint_rate} rad/s at "
                              f"t = {t + h}: {new}")
        self.state = new
        self.t = t + h

    @property
    def tau(self):
        """KT u with the KT of the last step (or of t0 before the first step)."""
        return (self.kt[0] * self.u[0], self.kt[1] * self.u[1])

    def outputs(self):
        """(θ1, θ2, θ̇1, θ̇2, x1, x2, ẋ1, ẋ2) with the true kinematics."""
        q1, q2, w1, w2 = self.state
        x1, x2 = forward_kinematics((q1, q2), self.phik)
        (j11, j12), (j21, j22) = jacobian((q1, q2), self.phik)
        return (q1, q2, w1, w2, x1, x2, j11 * w1 + j12 * w2, j21 * w1 + j22 * w2)

    def kinetic_energy(self):
        return kinetic_energy(self.state[1], self.state[2:], self.phid)
