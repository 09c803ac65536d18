"""The fast joint-velocity mode of the sampled closed loop along a trajectory (issue 9).

The controller's step-size check (docs/design.md, "Step-size check") bounds h from the
sliding loop at initialization, G = diag(1 - ϕ̂a) Kr etc. This script measures the same
quantity along the actual transient instead: at every 5th communication step of a run
(Python twins of both FMUs, h small), the 2x2 Jacobian J_ww = ∂θ̇(t_k + h)/∂θ̇(t_k) of the
one-step map (controller sample, u held, plant step) is taken by central differences with
the estimates and θ held; with λ the eigenvalues of (I - J_ww)/h the explicit-Euler bound
2 Re λ / |λ|² is evaluated, and its minimum over the run is printed. It contains every
velocity-dependent term of u (Ĉ(θ, θ̇) θ̇r and M̂ θ̈r in Yd ϕ̂d, through ϕ̂d and the
φ Γk term of dĴ/dt), which the initialization bound cannot see because ϕ̂d(0) = 0.

    python -m ajfmu.step_modes [law case [h [T]]]      (default: every law, both cases)
    python -m ajfmu.step_modes robust [law case]       (the robust setting, Γk x 1 ... 32)
"""

import math
import sys

import numpy as np

from ajfmu import cases
from ajfmu.arm import ArmDiverged, PlanarArm

# The start transient that the along-run bound follows (and the window in which a
# divergence of the step study counts as one of the start transient).
T_TRANSIENT = 0.1
from ajfmu.controller import AdaptiveJacobianController


def min_velocity_step_bound(law, case, h=1e-4, t_end=T_TRANSIENT, every=5, fd_phi=None,
                            controller=None, plant=None):
    """(min over the run of 2 Re λ/|λ|², time, λ, θ̇ there, max |θ̇|) for J_ww above.

    A run that blows up (|θ̇| beyond 1e9 rad/s or non-finite) gives a bound of 0.
    `fd_phi`: if given, φ of the controller is set to it in the perturbed steps only (the
    run itself keeps its φ): φ = 0 removes the φ Γk Ykᵀ ẋ̃ term of (24) from dĴ/dt in
    the linearisation, to identify the mode. `controller`, `plant`: start values that
    replace the case's."""
    plant_sv = {**cases.plant_start_values(case), **(plant or {})}
    plant_sv["max_joint_rate"] = 1e9  # observe the transient, do not stop it
    c = AdaptiveJacobianController({**cases.controller_start_values(law, case),
                                    **(controller or {})})
    p = PlanarArm(plant_sv)
    p.initialize(0.0)
    o = p.outputs()
    c.set_inputs(o[0:2], o[2:4], o[4:6], o[6:8])
    c.initialize(0.0)

    phi_run = c.phi

    def step(state, est, t, phi=None):
        c.phi = phi_run if phi is None else phi
        p.state = tuple(state)
        c.phi_k_hat, c.phi_d_hat, c.phi_a_hat = (list(e) for e in est)
        o = p.outputs()
        c.set_inputs(o[0:2], o[2:4], o[4:6], o[6:8])
        c.do_step(t, h)
        p.set_u(c.u)
        p.do_step(t, h)
        return np.array(p.state), (list(c.phi_k_hat), list(c.phi_d_hat), list(c.phi_a_hat))

    state = np.array(p.state)
    est = (list(c.phi_k_hat), list(c.phi_d_hat), list(c.phi_a_hat))
    best = (math.inf, 0.0, None, None)
    w_max = 0.0
    t = 0.0
    for k in range(int(round(t_end / h))):
        try:
            with np.errstate(all="ignore"):
                best, state, est, w_max = _one(k, every, state, est, t, h, step, best,
                                               w_max, fd_phi)
        except ArmDiverged:
            return (0.0, t, None, None, math.inf)
        t += h
    return best + (w_max,)


def _one(k, every, state, est, t, h, step, best, w_max, fd_phi):
    """One communication step of the run, with the linearisation at every `every`th."""
    if k % every == 0:
        j_ww = np.zeros((2, 2))
        for i in range(2):
            e = 1e-6 * max(1.0, abs(state[2 + i]))
            sp, sm = state.copy(), state.copy()
            sp[2 + i] += e
            sm[2 + i] -= e
            plus, minus = step(sp, est, t, fd_phi)[0], step(sm, est, t, fd_phi)[0]
            j_ww[:, i] = (plus[2:] - minus[2:]) / (2 * e)
        lam = np.linalg.eigvals((np.eye(2) - j_ww) / h)
        bound = min(2 * l.real / abs(l) ** 2 if l.real > 0 else math.inf for l in lam)
        if bound < best[0]:
            best = (bound, t, lam, state[2:].copy())
    state, est = step(state, est, t)
    w_max = max(w_max, float(np.max(np.abs(state[2:]))))
    return best, state, est, w_max


def along_run_boundary(law, case, steps):
    """The self-consistent prediction: for h in `steps` (ascending) the along-run bound
    b(h) of a run at that h; returns (h_ok, b(h_ok), h_bad): the largest h with
    b(h) >= h before the first h with b(h) < h (None if there is none)."""
    h_ok = b_ok = None
    for h in steps:
        b = min_velocity_step_bound(law, case, h, T_TRANSIENT, every=1)[0]
        if b < h:
            return h_ok, b_ok, h
        h_ok, b_ok = h, b
    return h_ok, b_ok, None


# The multipliers of the robust setting's Γk that `ajfmu step-modes robust` runs.
ROBUST_MULTIPLIERS = (1, 4, 8, 16, 32)


def robust_gamma_k(law="22", case=2, multipliers=ROBUST_MULTIPLIERS, t_end=4.0):
    """The along-run bound of the study's robust setting (h = 1 ms, smooth start) at the
    paper's start pose with Γk multiplied by each of `multipliers`: [(multiplier, b)]."""
    from ajfmu import robust_settings as robustness
    c, p = robustness.robust_params(law, case)
    gk = 2.8 if case == 1 else 2.5  # the paper's Γk of the case (control-law.md)
    out = []
    for m in multipliers:
        cc = {**c, **{f"Gamma_k[{i}]": gk * m for i in (1, 2, 3)}}
        b = min_velocity_step_bound(robustness.LAW_NAMES[law], case, robustness.H_ROBUST,
                                    t_end, every=10, controller=cc, plant=p)[0]
        out.append((m, b))
    return out


def main(argv=None):
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv[:1] in (["-h"], ["--help"]):
        print("usage: ajfmu step-modes [robust [LAW CASE] | LAW CASE [H [T_END]]]\n\n"
              + __doc__.splitlines()[0])
        return
    from tqdm import tqdm

    if argv[:1] == ["robust"]:
        law, case = (argv[1], int(argv[2])) if len(argv) > 2 else ("22", 2)
        for m in tqdm(ROBUST_MULTIPLIERS, desc="step-modes robust", unit="run"):
            ((_, b),) = robust_gamma_k(law, case, (m,))
            tqdm.write(f"robust setting, law ({law}) case {case}, Γk x {m}: along-run bound "
                       f"over the first 4 s at h = 1 ms: {b * 1e3:.2f} ms")
        return
    runs = [(law, case) for law in ("proposed", "41", "42") for case in (1, 2)]
    h, t_end = 1e-4, 0.1
    if len(argv) >= 2:
        runs = [(argv[0], int(argv[1]))]
        h = float(argv[2]) if len(argv) > 2 else h
        t_end = float(argv[3]) if len(argv) > 3 else t_end
    print(f"h = {h:g} s, first {t_end:g} s of each run")
    for law, case in tqdm(runs, desc="step-modes", unit="run"):
        bound, t, lam, w, w_max = min_velocity_step_bound(law, case, h, t_end)
        tqdm.write(f"law {law} case {case}: min 2Reλ/|λ|² = {bound * 1e3:.3f} ms at "
                   f"t = {t:.4f} s (λ = {np.round(lam, 0)}, θ̇ = {np.round(w, 1)} rad/s); "
                   f"max |θ̇| = {w_max:.0f} rad/s")


if __name__ == "__main__":
    main(sys.argv[1:])
