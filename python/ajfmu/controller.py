"""The adaptive inverse-Jacobian controller, (6)-(26), (41), (42), in plain Python floats.

An independent implementation of control-law.md, used to cross-check the Rust
controller FMU and, through pythonfmu, as a benchmark. Same parameters (FMI names), same
inputs and outputs, same sampled-data semantics as AdaptiveJacobianController.fmu:

* ``initialize(t0)`` (= fmi2ExitInitializationMode) computes u, e, s from the inputs set
  so far and the initial estimates;
* ``do_step(t, h)`` samples the inputs, sets u, e, s from them with the estimates at t,
  then advances the estimates to t + h by one explicit Euler step of (24)-(26).

One evaluation of the law at time t, with the estimates ϕ̂k, ϕ̂d, ϕ̂a:

    Δx = x - xd, Δẋ = ẋ - ẋd                                   (6)
    ẋr = ẋd - α Δx, ẍr = ẍd - α Δẋ                             (7)
    θ̇r = Ĵ⁻¹ ẋr, Ĵ = J(θ; ϕ̂k)                                  (16)
    dϕ̂k/dt = Γk Ykᵀ(θ, θ̇r) (φ Δẋ + Δx)                         (24)
    θ̈r = Ĵ⁻¹ (ẍr - (dĴ/dt) θ̇r),
        dĴ/dt = (∂Ĵ/∂θ) θ̇ + J(θ; dϕ̂k/dt)                      (17), total derivative
    s = θ̇ - θ̇r                                                 (9)
    δo = Kr s - Yd(θ, θ̇, θ̇r, θ̈r) ϕ̂d                            (23)
    u = K⁻¹ (-Kr s + Yd ϕ̂d + diag(δo) ϕ̂a)                      (22), law 1
    u = K⁻¹ (-Ĵᵀ (Kv Δẋ + Kp Δx) + Yd ϕ̂d + diag(δo) ϕ̂a)       (41), law 2
    u = K⁻¹ (-Kr s + Yd ϕ̂d)                                    (42), law 3
    dϕ̂d/dt = -Γd Ydᵀ s                                         (25)
    dϕ̂a/dt = -Γa diag(δo) s                                    (26)

The robust options of issue 9 (docs/design.md, "Robust options"), off by default:

* current limit ``u_max``: u is clipped to [-u_max, u_max]; while any channel is clipped
  the rates (24)-(26) are 0 (conditional integration); 0 (the default) or +inf: no limit;
* box ``phi_k_min`` < ϕ̂k < ``phi_k_max``: a component of (24) that points out of the box
  from its boundary is 0 (projection), and ϕ̂k is clipped to the box after the Euler step;
  equal bounds on a component (the default 0, 0): no bound there;
* ``blend_time`` T > 0: the internal circle c(t) is entered from x(t0) by
  xd = x0 + σ (c - x0), σ(τ) = 10τ³ - 15τ⁴ + 6τ⁵, τ = (t - t0)/T (derivatives by the
  product rule).

The remedies of the kinematic adaptation (issue 18; src/robust.rs), off by default (0):

* ``kinematic_normalisation`` c > 0: the rate (24) divided by 1 + c |Yk|² (Frobenius);
* ``det_J_hat_min`` δ > 0: while |det Ĵ| ≤ δ, a rate (after the box) that decreases
  |det Ĵ| loses its component along Γk ∇|det Ĵ| (the entries the box stopped excluded),
  with det Ĵ = ϕ̂k1 (ϕ̂k2 sin θ2 + ϕ̂k3 cos θ2) differentiated by hand here.
"""

import math

from .arm import jacobian

LAW_PROPOSED = 1  # (22)
LAW_TRANSPOSE_JACOBIAN = 2  # (41)
LAW_NO_ACTUATOR_ADAPTATION = 3  # (42)
LAWS = {"proposed": LAW_PROPOSED, "41": LAW_TRANSPOSE_JACOBIAN,
        "42": LAW_NO_ACTUATOR_ADAPTATION}

REFERENCE_INTERNAL = 1
REFERENCE_EXTERNAL = 2
VELOCITY_MEASURED = 1
VELOCITY_FILTERED = 2

# Parameter defaults of AdaptiveJacobianController.fmu = the paper's case 1.
CONTROLLER_DEFAULTS = {
    "law": LAW_PROPOSED,
    "alpha": 3.2, "phi": 0.11,
    "Kr[1]": 3.5, "Kr[2]": 3.5,
    "K[1]": 0.8, "K[2]": 0.9,
    "Kv[1]": 3.5, "Kv[2]": 3.5,
    "Kp[1]": 3.2 * 3.5, "Kp[2]": 3.2 * 3.5,
    "Gamma_k[1]": 2.8, "Gamma_k[2]": 2.8, "Gamma_k[3]": 2.8,
    "Gamma_d[1]": 0.001, "Gamma_d[2]": 0.001, "Gamma_d[3]": 0.001, "Gamma_d[4]": 0.001,
    "Gamma_a[1]": 0.001, "Gamma_a[2]": 0.001,
    "phi_k_hat0[1]": 0.26, "phi_k_hat0[2]": 0.08, "phi_k_hat0[3]": 0.07,
    "phi_d_hat0[1]": 0.0, "phi_d_hat0[2]": 0.0, "phi_d_hat0[3]": 0.0, "phi_d_hat0[4]": 0.0,
    "phi_a_hat0[1]": -19.0, "phi_a_hat0[2]": -16.0,
    "circle_center[1]": 0.33, "circle_center[2]": 0.41,
    "circle_radius": 0.1, "circle_rate": 3.0, "circle_phase": 0.54,
    "reference": REFERENCE_INTERNAL,
    "velocity_source": VELOCITY_MEASURED,
    "velocity_filter_time_constant": 0.002,
    "singularity_threshold": 1e-6,
    # off: 0 is no current limit, equal bounds no box (the model description has no ±INF)
    "u_max[1]": 0.0, "u_max[2]": 0.0,
    "phi_k_min[1]": 0.0, "phi_k_min[2]": 0.0, "phi_k_min[3]": 0.0,
    "phi_k_max[1]": 0.0, "phi_k_max[2]": 0.0, "phi_k_max[3]": 0.0,
    "blend_time": 0.0,
    "det_J_hat_min": 0.0, "kinematic_normalisation": 0.0,
    # used by the FMU's step-size check only
    "step_check_KT[1]": 1.2, "step_check_KT[2]": 1.0,
    "step_check_phi_d[1]": 0.6278, "step_check_phi_d[2]": 0.2875,
    "step_check_phi_d[3]": 0.1162, "step_check_phi_d[4]": 0.2013,
}


def circle_reference(t, center, radius, rate, phase):
    """xd, ẋd, ẍd of xd(t) = c + r [sin(phase + rate t), cos(phase + rate t)]."""
    a = phase + rate * t
    sa, ca = math.sin(a), math.cos(a)
    rw, rw2 = radius * rate, radius * rate * rate
    return ((center[0] + radius * sa, center[1] + radius * ca),
            (rw * ca, -rw * sa),
            (-rw2 * sa, -rw2 * ca))


def yk_regressor(theta, zeta):
    """Yk(θ, ζ) (40), 2x3, with J(θ; ϕk) ζ = Yk(θ, ζ) ϕk."""
    t1, t2 = theta
    c1, s1 = math.cos(t1), math.sin(t1)
    c12, s12 = math.cos(t1 + t2), math.sin(t1 + t2)
    z1, z12 = zeta[0], zeta[0] + zeta[1]
    return ((-s1 * z1, -s12 * z12, -c12 * z12),
            (c1 * z1, c12 * z12, -s12 * z12))


def yd_regressor(theta, theta_dot, v, a):
    """Yd(θ, θ̇, v, a) (4), 2x4, with Yd ϕd = M(θ) a + C(θ, θ̇) v."""
    c2, s2 = math.cos(theta[1]), math.sin(theta[1])
    w1, w2 = theta_dot
    v1, v2 = v
    a1, a2 = a
    # C(θ, θ̇) v = h [-(θ̇2 v1 + (θ̇1 + θ̇2) v2), θ̇1 v1] with h = a3 s2 - a4 c2
    q = w2 * v1 + (w1 + w2) * v2
    p = w1 * v1
    return ((a1, a2, 2.0 * c2 * a1 + c2 * a2 - s2 * q, 2.0 * s2 * a1 + s2 * a2 + c2 * q),
            (0.0, a1 + a2, c2 * a1 + s2 * p, s2 * a1 - c2 * p))


def jacobian_rate(theta, theta_dot, phik):
    """(∂J/∂θ) θ̇ for fixed ϕk, i.e. dJ/dt along the motion."""
    t1, t2 = theta
    p1, p2, p3 = phik
    c1, s1 = math.cos(t1), math.sin(t1)
    c12, s12 = math.cos(t1 + t2), math.sin(t1 + t2)
    w1, w12 = theta_dot[0], theta_dot[0] + theta_dot[1]
    d12 = (-p2 * c12 + p3 * s12) * w12
    d22 = (-p2 * s12 - p3 * c12) * w12
    return ((-p1 * c1 * w1 + d12, d12), (-p1 * s1 * w1 + d22, d22))


def inverse2(m, threshold):
    """Inverse of a 2x2 matrix; a damped least-squares inverse when |det| < threshold.

    The damped inverse Jᵀ (J Jᵀ + λ² I)⁻¹ with λ² = threshold stays bounded at a
    singularity. Returns (inverse, damped?).
    """
    (a, b), (c, d) = m
    det = a * d - b * c
    if abs(det) >= threshold:
        return ((d / det, -b / det), (-c / det, a / det)), False
    lam2 = threshold
    # G = J Jᵀ + λ² I
    g11, g12, g22 = a * a + b * b + lam2, a * c + b * d, c * c + d * d + lam2
    gdet = g11 * g22 - g12 * g12
    i11, i12, i22 = g22 / gdet, -g12 / gdet, g11 / gdet
    # Jᵀ G⁻¹
    return ((a * i11 + c * i12, a * i12 + c * i22),
            (b * i11 + d * i12, b * i12 + d * i22)), True


def _mv(m, v):
    return (m[0][0] * v[0] + m[0][1] * v[1], m[1][0] * v[0] + m[1][1] * v[1])


def _tmv(m, v):
    """mᵀ v for a 2xN matrix m (rows as tuples)."""
    return tuple(m[0][j] * v[0] + m[1][j] * v[1] for j in range(len(m[0])))


class AdaptiveJacobianController:
    """Python twin of AdaptiveJacobianController.fmu (see the module docstring).

    Parameters by FMI name (e.g. ``{"alpha": 3.5, "Gamma_k[1]": 2.5}``); `law`,
    `reference` and `velocity_source` are the FMU's enumeration values (1, 2, 3) or, for
    `law`, one of "proposed", "41", "42".
    """

    def __init__(self, start_values=None):
        p = dict(CONTROLLER_DEFAULTS)
        for name, value in (start_values or {}).items():
            if name not in p:
                raise KeyError(f"AdaptiveJacobianController has no parameter {name!r}")
            p[name] = value
        if isinstance(p["law"], str):
            p["law"] = LAWS[p["law"]]
        self.params = p

        def vec(name, n):
            return tuple(float(p[f"{name}[{i}]"]) for i in range(1, n + 1))

        self.law = int(p["law"])
        self.alpha, self.phi = float(p["alpha"]), float(p["phi"])
        self.Kr, self.K, self.Kv, self.Kp = vec("Kr", 2), vec("K", 2), vec("Kv", 2), vec("Kp", 2)
        self.Gk, self.Gd, self.Ga = vec("Gamma_k", 3), vec("Gamma_d", 4), vec("Gamma_a", 2)
        self.center = vec("circle_center", 2)
        self.radius = float(p["circle_radius"])
        self.rate = float(p["circle_rate"])
        self.phase = float(p["circle_phase"])
        self.reference = int(p["reference"])
        self.velocity_source = int(p["velocity_source"])
        self.tau_f = float(p["velocity_filter_time_constant"])
        self.threshold = float(p["singularity_threshold"])
        self.u_max = tuple(math.inf if v == 0 else v for v in vec("u_max", 2))
        boxes = [(-math.inf, math.inf) if lo == hi else (lo, hi)
                 for lo, hi in zip(vec("phi_k_min", 3), vec("phi_k_max", 3))]
        self.pk_min = tuple(lo for lo, _ in boxes)
        self.pk_max = tuple(hi for _, hi in boxes)
        self.blend_time = float(p["blend_time"])
        self.det_min = float(p["det_J_hat_min"])
        self.c_norm = float(p["kinematic_normalisation"])
        self._blend_from = None  # (x0, t0) of the smooth start
        self.saturated = False
        self._check_design_rules()

        # estimates
        self.phi_k_hat = list(vec("phi_k_hat0", 3))
        self.phi_d_hat = list(vec("phi_d_hat0", 4))
        self.phi_a_hat = list(vec("phi_a_hat0", 2))
        # inputs
        self.theta = [0.0, 0.0]
        self.theta_dot = [0.0, 0.0]
        self.x = [0.0, 0.0]
        self.x_dot = [0.0, 0.0]
        self.xd = [0.0, 0.0]
        self.xd_dot = [0.0, 0.0]
        self.xd_ddot = [0.0, 0.0]
        # outputs
        self.u = (0.0, 0.0)
        self.e = (0.0, 0.0)
        self.s = (0.0, 0.0)
        self.damped = False
        # intermediate values of the last evaluation, for tests and diagnostics
        self.theta_r_dot = self.theta_r_ddot = self.delta_o = (0.0, 0.0)
        self._x_filter = None  # state of the velocity filter (velocity_source = 2)

    def _check_design_rules(self):
        """Sec. 3.3: α > 0, φ ≥ 0, α φ ≤ 1, positive diagonal gains."""
        if not self.alpha > 0:
            raise ValueError("alpha must be > 0")
        if not self.phi >= 0:
            raise ValueError("phi must be >= 0")
        if self.alpha * self.phi > 1:
            raise ValueError("alpha * phi must be <= 1")
        for name in ("Kr", "K", "Kv", "Kp", "Gk", "Gd"):
            if not all(g > 0 for g in getattr(self, name)):
                raise ValueError(f"{name} must be positive")
        # Γa = 0 is allowed (as by the FMU): it freezes ϕ̂a, used in the ϕ̂a(0) study
        if not all(g >= 0 for g in self.Ga):
            raise ValueError("Gamma_a must be >= 0")
        if self.velocity_source == VELOCITY_FILTERED and not self.tau_f > 0:
            raise ValueError("velocity_filter_time_constant must be > 0")
        if not all(v > 0 for v in self.u_max):
            raise ValueError("u_max must be > 0 (0: no current limit)")
        if not all(lo < hi for lo, hi in zip(self.pk_min, self.pk_max)):
            raise ValueError("phi_k_min must be < phi_k_max")
        if not (math.isfinite(self.blend_time) and self.blend_time >= 0):
            raise ValueError("blend_time must be finite and >= 0")

    # --- inputs -------------------------------------------------------------------------

    def set_inputs(self, theta, theta_dot, x, x_dot):
        self.theta[:] = theta
        self.theta_dot[:] = theta_dot
        self.x[:] = x
        self.x_dot[:] = x_dot

    def set_reference(self, xd, xd_dot, xd_ddot):
        """External reference (used when reference = 2)."""
        self.xd[:] = xd
        self.xd_dot[:] = xd_dot
        self.xd_ddot[:] = xd_ddot

    # --- FMI-like life cycle -------------------------------------------------------------

    def initialize(self, t0=0.0):
        """= fmi2ExitInitializationMode: outputs from the current inputs."""
        self._x_filter = list(self.x)
        self._blend_from = (tuple(self.x), t0)
        self._evaluate(t0, self._measured_velocity())

    def do_step(self, t, h):
        """Sample the inputs, set u, e, s; advance the estimates by explicit Euler."""
        xdot = self._measured_velocity()
        dk, dd, da = self._evaluate(t, xdot)
        for i in range(3):
            self.phi_k_hat[i] += h * dk[i]
        for i in range(4):
            self.phi_d_hat[i] += h * dd[i]
        for i in range(2):
            self.phi_a_hat[i] += h * da[i]
        for i in range(3):  # projection onto the box (a no-op inside it)
            self.phi_k_hat[i] = min(max(self.phi_k_hat[i], self.pk_min[i]), self.pk_max[i])
        if self.velocity_source == VELOCITY_FILTERED:
            # first-order filter z' = (x - z) / τ, ẋ ≈ (x - z) / τ; exact discretisation
            # with x held over the step (stable for any h)
            decay = math.exp(-h / self.tau_f)
            for i in range(2):
                self._x_filter[i] = self.x[i] + (self._x_filter[i] - self.x[i]) * decay

    def _measured_velocity(self):
        if self.velocity_source == VELOCITY_MEASURED:
            return tuple(self.x_dot)
        xf = self._x_filter
        return ((self.x[0] - xf[0]) / self.tau_f, (self.x[1] - xf[1]) / self.tau_f)

    # --- the law -------------------------------------------------------------------------

    def _evaluate(self, t, xdot):
        """Set u, e, s at time t; return the estimate rates (dϕ̂k, dϕ̂d, dϕ̂a)."""
        th, thd = self.theta, self.theta_dot
        if self.reference == REFERENCE_INTERNAL:
            xd, xdd, xddd = circle_reference(t, self.center, self.radius, self.rate,
                                             self.phase)
            if self.blend_time > 0:
                xd, xdd, xddd = self._blend(t, xd, xdd, xddd)
        else:
            xd, xdd, xddd = self.xd, self.xd_dot, self.xd_ddot
        alpha = self.alpha
        # (6)
        dx = (self.x[0] - xd[0], self.x[1] - xd[1])
        dxd = (xdot[0] - xdd[0], xdot[1] - xdd[1])
        # (7)
        xr_d = (xdd[0] - alpha * dx[0], xdd[1] - alpha * dx[1])
        xr_dd = (xddd[0] - alpha * dxd[0], xddd[1] - alpha * dxd[1])
        # (16)
        pk = self.phi_k_hat
        Jh = jacobian(th, pk)
        Jinv, self.damped = inverse2(Jh, self.threshold)
        thr_d = _mv(Jinv, xr_d)
        # (24)
        ek = (self.phi * dxd[0] + dx[0], self.phi * dxd[1] + dx[1])
        Yk = yk_regressor(th, thr_d)
        dk = tuple(g * y for g, y in zip(self.Gk, _tmv(Yk, ek)))
        if self.c_norm > 0:  # normalised (24)
            n2 = sum(v * v for row in Yk for v in row)
            dk = tuple(v / (1.0 + self.c_norm * n2) for v in dk)
        raw = dk
        # projection: no rate out of the box from its boundary
        dk = tuple(0.0 if (pk[i] >= self.pk_max[i] and dk[i] > 0)
                   or (pk[i] <= self.pk_min[i] and dk[i] < 0) else dk[i] for i in range(3))
        if self.det_min > 0:
            dk = self._keep_det_above(th, pk, raw, dk)
        # (17), total derivative of Ĵ
        Jr = jacobian_rate(th, thd, pk)
        Jk = jacobian(th, dk)
        dJ = ((Jr[0][0] + Jk[0][0], Jr[0][1] + Jk[0][1]),
              (Jr[1][0] + Jk[1][0], Jr[1][1] + Jk[1][1]))
        dJt = _mv(dJ, thr_d)
        thr_dd = _mv(Jinv, (xr_dd[0] - dJt[0], xr_dd[1] - dJt[1]))
        # (9)
        s = (thd[0] - thr_d[0], thd[1] - thr_d[1])
        # (23)
        Yd = yd_regressor(th, thd, thr_d, thr_dd)
        pd = self.phi_d_hat
        ydp = (sum(Yd[0][j] * pd[j] for j in range(4)), sum(Yd[1][j] * pd[j] for j in range(4)))
        Kr = self.Kr
        delta = (Kr[0] * s[0] - ydp[0], Kr[1] * s[1] - ydp[1])
        pa = self.phi_a_hat
        K = self.K
        if self.law == LAW_PROPOSED:  # (22)
            v = (-Kr[0] * s[0] + ydp[0] + delta[0] * pa[0],
                 -Kr[1] * s[1] + ydp[1] + delta[1] * pa[1])
        elif self.law == LAW_TRANSPOSE_JACOBIAN:  # (41)
            f = (self.Kv[0] * dxd[0] + self.Kp[0] * dx[0],
                 self.Kv[1] * dxd[1] + self.Kp[1] * dx[1])
            jtf = _tmv(Jh, f)
            v = (-jtf[0] + ydp[0] + delta[0] * pa[0], -jtf[1] + ydp[1] + delta[1] * pa[1])
        elif self.law == LAW_NO_ACTUATOR_ADAPTATION:  # (42)
            v = (-Kr[0] * s[0] + ydp[0], -Kr[1] * s[1] + ydp[1])
        else:
            raise ValueError(f"unknown law {self.law}")
        u = (v[0] / K[0], v[1] / K[1])
        self.u = tuple(min(max(u[i], -self.u_max[i]), self.u_max[i]) for i in range(2))
        self.saturated = any(abs(u[i]) > self.u_max[i] for i in range(2))
        self.e = dx
        self.s = s
        self.theta_r_dot, self.theta_r_ddot, self.delta_o = thr_d, thr_dd, delta
        # (25), (26)
        ydts = _tmv(Yd, s)
        dd = tuple(-g * y for g, y in zip(self.Gd, ydts))
        da = (-self.Ga[0] * delta[0] * s[0], -self.Ga[1] * delta[1] * s[1])
        if self.saturated:  # conditional integration: no adaptation while limited
            return (0.0,) * 3, (0.0,) * 4, (0.0,) * 2
        return dk, dd, da

    def _keep_det_above(self, th, pk, raw, dk):
        s2, c2 = math.sin(th[1]), math.cos(th[1])
        inner = pk[1] * s2 + pk[2] * c2
        det = pk[0] * inner
        if abs(det) > self.det_min:
            return dk
        sign = -1.0 if det < 0 else 1.0
        g = (sign * inner, sign * pk[0] * s2, sign * pk[0] * c2)  # ∇|det Ĵ|
        descent = sum(g[i] * dk[i] for i in range(3))
        if not descent < 0:
            return dk
        free = [0.0 if (raw[i] != 0 and dk[i] == 0) else self.Gk[i] for i in range(3)]
        den = sum(g[i] * free[i] * g[i] for i in range(3))
        if not den > 0:
            return (0.0,) * 3
        return tuple(dk[i] - free[i] * g[i] * descent / den for i in range(3))

    def _blend(self, t, c, c_dot, c_ddot):
        """Smooth start: quintic blend from x(t0) at rest into the circle over T."""
        (x0, t0), T = self._blend_from, self.blend_time
        if t >= t0 + T:
            return c, c_dot, c_ddot
        tau = max((t - t0) / T, 0.0)
        sig = tau ** 3 * (10 - 15 * tau + 6 * tau ** 2)
        sig_d = 30 * tau ** 2 * (1 - tau) ** 2 / T
        sig_dd = 60 * tau * (1 - tau) * (1 - 2 * tau) / T ** 2
        off = (c[0] - x0[0], c[1] - x0[1])
        xd = tuple(x0[i] + sig * off[i] for i in range(2))
        xd_d = tuple(sig_d * off[i] + sig * c_dot[i] for i in range(2))
        xd_dd = tuple(sig_dd * off[i] + 2 * sig_d * c_dot[i] + sig * c_ddot[i]
                      for i in range(2))
        return xd, xd_d, xd_dd

    # --- outputs -------------------------------------------------------------------------

    def estimates(self):
        """(ϕ̂k, ϕ̂d, ϕ̂a) as tuples."""
        return tuple(self.phi_k_hat), tuple(self.phi_d_hat), tuple(self.phi_a_hat)
