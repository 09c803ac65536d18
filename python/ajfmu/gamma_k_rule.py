"""A rule for the kinematic adaptation gain Γk (issue 9; docs/design.md, "A rule for Γk").

With the sliding loop fast (s ≈ 0, θ̇ ≈ θ̇r), J θ̇r = Ĵ θ̇r - Yk(θ̇r) Δϕk (Δϕk = ϕ̂k - ϕk),
so the task error e = x - xd and the kinematic estimate obey

    ė = -α e - Yk Δϕk,        Δϕ̇k = Γk Ykᵀ (φ ė + e) = Γk Ykᵀ ((1 - αφ) e - φ Yk Δϕk)   (7), (24).

Averaged over one period of the desired trajectory (averaging theory: the circle is
periodic and Yk persistently exciting), along an eigenvector of the averaged Gram matrix
Ȳ = mean(Ykᵀ Yk) with eigenvalue σ̄², Γk = γ I gives the pair (e, Δϕk) the characteristic
polynomial

    λ² + (α + φ κ) λ + κ,        κ = γ σ̄².

The paper's γ puts the least excited direction (smallest σ̄²) deep in the overdamped
regime, with a slow root ≈ κ/(α + φκ) of about 0.2 s⁻¹ (a time constant of 5 s: the
residual error at 20 s). The rule: the γ for which this least excited direction is
critically damped, (α + φκ)² = 4κ (the smaller root κ*): the fastest convergence without
oscillation, with the double root -(α + φκ*)/2. Every other direction has a larger σ̄²
and converges at least as fast (underdamped, Re λ = -(α + φκ)/2). Nothing in the rule
looks at the study's outcome: it needs α, φ, the desired circle and the nominal
kinematics. The fast loop is checked separately (the online step-size check).

    ajfmu gamma-k-rule     (prints the rule's numbers)
"""
import math

import numpy as np

# The paper's arm (control-law.md): ϕk = [l1, l2 + lo cos θo, lo sin θo].
PHI_K = (0.31, 0.35 + 0.1 * math.cos(math.pi / 4), 0.1 * math.sin(math.pi / 4))
CIRCLE = {"center": (0.33, 0.41), "radius": 0.1, "rate": 3.0, "phase": 0.54}
SAMPLES = 2000


def _fk(th, k=PHI_K):
    t1, t2 = th
    return np.array([k[0] * math.cos(t1) + k[1] * math.cos(t1 + t2) - k[2] * math.sin(t1 + t2),
                     k[0] * math.sin(t1) + k[1] * math.sin(t1 + t2) + k[2] * math.cos(t1 + t2)])


def _jac(th, k=PHI_K):
    t1, t2 = th
    s1, c1, s12, c12 = math.sin(t1), math.cos(t1), math.sin(t1 + t2), math.cos(t1 + t2)
    j12, j22 = -k[1] * s12 - k[2] * c12, k[1] * c12 - k[2] * s12
    return np.array([[-k[0] * s1 + j12, j12], [k[0] * c1 + j22, j22]])


def _yk(th, z):
    t1, t2 = th
    s1, c1, s12, c12 = math.sin(t1), math.cos(t1), math.sin(t1 + t2), math.cos(t1 + t2)
    z1, z12 = z[0], z[0] + z[1]
    return np.array([[-s1 * z1, -s12 * z12, -c12 * z12], [c1 * z1, c12 * z12, -s12 * z12]])


def averaged_excitation(theta_start=(math.pi / 2, math.pi / 6), circle=CIRCLE):
    """Eigenvalues (ascending) of the mean of Ykᵀ Yk(θd, θ̇d) over one period of the
    circle, θd by Newton inverse kinematics from the branch of `theta_start`, θ̇d = J⁻¹ ẋd."""
    th = np.array(theta_start, dtype=float)
    c, r, w, p = circle["center"], circle["radius"], circle["rate"], circle["phase"]
    gram = np.zeros((3, 3))
    for n in range(SAMPLES):
        a = p + 2 * math.pi * n / SAMPLES
        xd = np.array([c[0] + r * math.sin(a), c[1] + r * math.cos(a)])
        xd_dot = np.array([r * w * math.cos(a), -r * w * math.sin(a)])
        for _ in range(30):
            th = th - np.linalg.solve(_jac(th), _fk(th) - xd)
        y = _yk(th, np.linalg.solve(_jac(th), xd_dot))
        gram += y.T @ y
    return np.linalg.eigvalsh(gram / SAMPLES)


def critical_kappa(alpha, phi):
    """The smaller root κ* of (α + φκ)² = 4κ (real for αφ < 1, the paper's design rule)."""
    a, b, c = phi * phi, 2 * alpha * phi - 4.0, alpha * alpha
    return (-b - math.sqrt(b * b - 4 * a * c)) / (2 * a) if phi > 0 else alpha * alpha / 4


def gamma_k(alpha, phi):
    """The rule's γ (Γk = γ I) and the numbers behind it."""
    sigma2 = averaged_excitation()[0]
    kappa = critical_kappa(alpha, phi)
    return {"gamma": kappa / sigma2, "sigma2_min": sigma2, "kappa": kappa,
            "double_root": -(alpha + phi * kappa) / 2}


def slow_root(alpha, phi, gamma, sigma2):
    """The slow root of λ² + (α + φκ)λ + κ, κ = γ σ̄² (real part, s⁻¹)."""
    kappa = gamma * sigma2
    return max(np.roots([1.0, alpha + phi * kappa, kappa]).real)


def main(argv=None):
    import argparse

    argparse.ArgumentParser(description=__doc__.splitlines()[0]).parse_args(argv)
    ev = averaged_excitation()
    print(f"averaged excitation mean(Yk^T Yk) over the circle: eigenvalues {np.round(ev, 4)} (rad/s)^2")
    for case, alpha, phi, gk in ((1, 3.2, 0.11, 2.8), (2, 3.5, 0.11, 2.5)):
        r = gamma_k(alpha, phi)
        print(f"case {case} (alpha = {alpha}, phi = {phi}): paper Gamma_k = {gk}, slow root "
              f"{slow_root(alpha, phi, gk, ev[0]):.3f} 1/s; rule: kappa* = {r['kappa']:.3f}, "
              f"Gamma_k = {r['gamma']:.3f} ({r['gamma'] / gk:.2f} x paper), double root "
              f"{r['double_root']:.3f} 1/s")


if __name__ == "__main__":
    main()
