"""The settings of the robustness study (issue 9) shared by python/ajfmu/robustness.py,
python/ajfmu/step_modes.py, python/ajfmu/online_twin.py and python/ajfmu/gamma_k_probe.py
(their own module, so that none of those imports another for them: issue 18): the paper
setting and the robust setting of each law and case, fixed by the rules in ROBUST_RULES
before any grid is run, and the step-size bound they use, computed independently of the
FMU.
"""
import functools
import math

import numpy as np

from ajfmu import gamma_k_rule

H_PAPER = 1e-4
H_ROBUST = 1e-3
U_MAX = 20.0
BLEND_TIME = 2.0
BOX = {"phi_k_min[1]": 0.2, "phi_k_min[2]": 0.05, "phi_k_min[3]": 0.0,
       "phi_k_max[1]": 0.5, "phi_k_max[2]": 0.6, "phi_k_max[3]": 0.2}
# The largest motor gains of each case (control-law.md): what the step-size check needs.
KT_MAX = {1: (1.2, 1.0), 2: (4.0, 3.0)}
# The step-size check's margin for the robust gain set: a one-step measurement delay turns
# s_(k+1) = (1 - hλ) s_k into s_(k+1) = s_k - hλ s_(k-1), stable iff hλ < 1, i.e. h below
# half the bound h* = 2/λ; so the robust gains are the largest with h* >= 2 h.
MARGIN = 2.0
ROBUST_RULES = (
    f"h = {H_ROBUST * 1e3:g} ms; u_max = {U_MAX:g} A; blend_time = {BLEND_TIME:g} s; "
    "ϕ̂k box [0.2, 0.05, 0] .. [0.5, 0.6, 0.2] m (contains the true ϕk and ϕ̂k(0)); "
    "feedback gain G = n·Kr with the largest integer n whose step-size bound (with KT at "
    f"the case's largest value) is at least {MARGIN:g} h: for (22) ϕ̂a(0) = 1 - n, for (42) "
    "Kr = 3.5 n; every other gain as in the paper")
# The robust_gk setting: robust, with Γk = γ I from the rule of ajfmu.gamma_k_rule
# (critically damped averaged kinematic adaptation along its least excited direction).
GK_RULE = ("robust, with Γk = γ I from the rule of python/ajfmu/gamma_k_rule.py (docs/design.md, "
           "\"A rule for Γk\"): the γ that makes the averaged task-error / kinematic-estimate "
           "pair of (7), (24) critically damped along its least excited direction")
PAPER_PHI_D = (0.6278, 0.2875, 0.1162, 0.2013)
LAWS = {"22": 1, "41": 2, "42": 3}
LAW_NAMES = {"22": "proposed", "41": "41", "42": "42"}  # for ajfmu.cases


# --- the step-size bound, computed independently of the FMU --------------------------

def inertia(theta2, phi_d=PAPER_PHI_D):
    a1, a2, a3, a4 = phi_d
    c, s = math.cos(theta2), math.sin(theta2)
    m12 = a2 + a3 * c + a4 * s
    return np.array([[a1 + 2 * a3 * c + 2 * a4 * s, m12], [m12, a2]])


def step_bound(gain_diag, kt, k=(0.8, 0.9), samples=360):
    """h* = min over θ2 of 2 Re λ / |λ|² over the eigenvalues λ of M⁻¹ KT K⁻¹ G, for a
    diagonal G (docs/design.md, "Step-size check")."""
    d = np.diag(np.array(kt) / np.array(k) * np.array(gain_diag))
    best = math.inf
    for n in range(samples):
        th2 = -math.pi + 2 * math.pi * n / samples
        for lam in np.linalg.eigvals(np.linalg.solve(inertia(th2), d)):
            best = min(best, 2 * lam.real / abs(lam) ** 2)
    return best


def paper_gain(law, phi_a0=(-19.0, -16.0), kr=3.5):
    if law == "22":
        return [(1 - a) * kr for a in phi_a0]
    if law == "41":  # ĴᵀKvĴ is small against -diag(ϕ̂a) Kr; left out here
        return [-a * kr for a in phi_a0]
    return [kr, kr]


@functools.lru_cache(maxsize=None)
def robust_n(case):
    n = 1
    while step_bound([3.5 * (n + 1)] * 2, KT_MAX[case]) >= MARGIN * H_ROBUST:
        n += 1
    return n


# --- plans ---------------------------------------------------------------------------

def case_params(law, case):
    c = {"law": LAWS[law]}
    p = {}
    if case == 2:
        c.update({"alpha": 3.5, "Kp[1]": 12.25, "Kp[2]": 12.25,
                  **{f"Gamma_k[{i}]": 2.5 for i in (1, 2, 3)}})
        p.update({"KT1[1]": 2.0, "KT1[2]": 1.2, "KT2[1]": 4.0, "KT2[2]": 3.0})
    c.update({"step_check_KT[1]": KT_MAX[case][0], "step_check_KT[2]": KT_MAX[case][1]})
    return c, p


@functools.lru_cache(maxsize=None)
def rule_gamma_k(case):
    c, _ = case_params("22", case)
    return float(gamma_k_rule.gamma_k(c.get("alpha", 3.2), 0.11)["gamma"])


def robust_params(law, case, gk_rule=False, normalised=False):
    """The robust setting; `gk_rule`: Γk from the rule; `normalised`: with the normalised
    kinematic adaptation (kinematic_normalisation from its rule) and, with `gk_rule`, Γk
    from the rule applied to the normalised law (rule_gamma_k_normalised)."""
    c, p = case_params(law, case)
    if gk_rule:
        gamma = rule_gamma_k_normalised(case) if normalised else rule_gamma_k(case)
        c.update({f"Gamma_k[{i}]": gamma for i in (1, 2, 3)})
    if normalised:
        c["kinematic_normalisation"] = rule_normalisation()
    n = robust_n(case)
    c.update({"u_max[1]": U_MAX, "u_max[2]": U_MAX, "blend_time": BLEND_TIME, **BOX})
    if law == "42":
        c.update({"Kr[1]": 3.5 * n, "Kr[2]": 3.5 * n})
    else:
        c.update({"phi_a_hat0[1]": 1.0 - n, "phi_a_hat0[2]": 1.0 - n})
    return c, p


# --- the remedies of the kinematic adaptation (issue 18), each set by a rule ----------
#
# Both look only at the nominal arm (gamma_k_rule.PHI_K) along the desired circle (θd by
# inverse kinematics from the branch of the paper's start pose, θ̇d = J⁻¹ ẋd), never at a
# run: src/robust.rs, docs/robustness.md "Remedies".

# det_J_hat_min = DET_FLOOR_SHARE x the smallest |det J| of the nominal arm along the
# circle: the estimate may not make the arm look more than twice as close to its
# singularity as the nominal arm ever is on the task.
DET_FLOOR_SHARE = 0.5
# kinematic_normalisation c: the normalised rate stays within NORMALISATION_LOSS of (24)
# along the circle, 1/(1 + c max |Yk(θd, θ̇d)|²) = 1 - NORMALISATION_LOSS, so that the
# Γk rule (which assumes the circle's excitation) still holds there and only the larger
# regressors of a transient are damped.
NORMALISATION_LOSS = 0.1
REMEDY_RULES = (
    f"det_J_hat_min = {DET_FLOOR_SHARE:g} x the smallest |det J| of the nominal arm along the "
    "desired circle; kinematic_normalisation c with 1/(1 + c max|Yk(θd, θ̇d)|²) = "
    f"{1 - NORMALISATION_LOSS:g} along the circle")


@functools.lru_cache(maxsize=None)
def reference_kinematics(samples=gamma_k_rule.SAMPLES):
    """(min |det J(θd)|, max |Yk(θd, θ̇d)|²_F, [Yk(θd, θ̇d)]) of the nominal arm over one
    period of the desired circle (the samples of gamma_k_rule.averaged_excitation)."""
    k = gamma_k_rule.PHI_K
    circle = gamma_k_rule.CIRCLE
    th = np.array((math.pi / 2, math.pi / 6))
    c, r, w, p = circle["center"], circle["radius"], circle["rate"], circle["phase"]
    min_det, max_yk, yks = math.inf, 0.0, []
    for n in range(samples):
        a = p + 2 * math.pi * n / samples
        xd = np.array([c[0] + r * math.sin(a), c[1] + r * math.cos(a)])
        xd_dot = np.array([r * w * math.cos(a), -r * w * math.sin(a)])
        for _ in range(30):
            th = th - np.linalg.solve(gamma_k_rule._jac(th, k), gamma_k_rule._fk(th, k) - xd)
        j = gamma_k_rule._jac(th, k)
        min_det = min(min_det, abs(np.linalg.det(j)))
        y = gamma_k_rule._yk(th, np.linalg.solve(j, xd_dot))
        max_yk = max(max_yk, float(np.sum(y * y)))
        yks.append(y)
    return min_det, max_yk, tuple(yks)


def rule_det_floor():
    return DET_FLOOR_SHARE * reference_kinematics()[0]


def rule_normalisation():
    return (1.0 / (1.0 - NORMALISATION_LOSS) - 1.0) / reference_kinematics()[1]


@functools.lru_cache(maxsize=None)
def rule_gamma_k_normalised(case):
    """The Γk rule (gamma_k_rule) applied to the normalised law: the smallest eigenvalue
    σ̄² of mean(Ykᵀ Yk / (1 + c |Yk|²)) along the circle in place of mean(Ykᵀ Yk), so that
    the least excited direction of the normalised law is critically damped as the rule
    asks of (24)."""
    cn = rule_normalisation()
    yks = reference_kinematics()[2]
    gram = sum(y.T @ y / (1.0 + cn * float(np.sum(y * y))) for y in yks) / len(yks)
    sigma2 = float(np.linalg.eigvalsh(gram)[0])
    c, _ = case_params("22", case)
    return gamma_k_rule.critical_kappa(c.get("alpha", 3.2), 0.11) / sigma2


def remedy_params(det_floor=True, normalisation=False):
    """The controller parameters of the remedies (docs/robustness.md, "Remedies")."""
    c = {}
    if det_floor:
        c["det_J_hat_min"] = rule_det_floor()
    if normalisation:
        c["kinematic_normalisation"] = rule_normalisation()
    return c
