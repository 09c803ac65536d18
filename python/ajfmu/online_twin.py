"""A numpy twin of the controller's online step-size check (issue 9; docs/design.md,
"Online step-size check"), independent of src/online_step.rs: G = -∂(K u)/∂θ̇ by central
differences of the Python controller (python/ajfmu/controller.py) with the task velocity
ẋ = P θ̇ moved along, for P = J(θ; ϕk) (the arm's, what the FMU assumes through
step_check_phi_k) and P = J(θ; ϕ̂k); then min 2 Re λ/|λ|² over the eigenvalues of
M(θ)⁻¹ KT K⁻¹ G, minimised over the first 0.1 s of a run of the Python twins at the
paper's start pose, with KT = diag(1.2, 1) (the KT in effect for t < 5 s in both cases).

    ajfmu online-twin      (about a minute)
"""
import math

import numpy as np

from ajfmu import cases
from ajfmu.arm import PlanarArm
from ajfmu.controller import AdaptiveJacobianController, jacobian
from ajfmu.robust_settings import inertia

PHI_K = (0.31, 0.35 + 0.1 * math.cos(math.pi / 4), 0.1 * math.sin(math.pi / 4))


def _bound(a):
    lam = np.linalg.eigvals(a)
    return min([2 * v.real / abs(v) ** 2 for v in lam if v.real > 0] or [math.inf])


def transient_bounds(law, case, h, kt=(1.2, 1.0), t_end=0.1, every=5):
    """{"J": bound with P = J(θ; ϕk), "J_hat": bound with P = J(θ; ϕ̂k)} in s."""
    psv = cases.plant_start_values(case)
    psv["max_joint_rate"] = 1e9
    c = AdaptiveJacobianController(cases.controller_start_values(law, case))
    p = PlanarArm(psv)
    p.initialize(0.0)
    o = p.outputs()
    c.set_inputs(o[0:2], o[2:4], o[4:6], o[6:8])
    c.initialize(0.0)
    k_gain = np.array(c.K)
    out = {"J": math.inf, "J_hat": math.inf}
    t = 0.0
    for k in range(int(round(t_end / h))):
        o = p.outputs()
        th, thd, x = o[0:2], o[2:4], o[4:6]
        if k % every == 0:
            est = (list(c.phi_k_hat), list(c.phi_d_hat), list(c.phi_a_hat))
            for name, phik in (("J", PHI_K), ("J_hat", tuple(c.phi_k_hat))):
                pmat = np.array(jacobian(th, phik))
                g = np.zeros((2, 2))
                for i in range(2):
                    e = 1e-6 * max(1.0, abs(thd[i]))
                    us = []
                    for sign in (1, -1):
                        w = np.array(thd, float)
                        w[i] += sign * e
                        c.set_inputs(th, tuple(w), x, tuple(pmat @ w))
                        c._evaluate(t, c._measured_velocity())
                        us.append(np.array(c.u) * k_gain)
                    g[:, i] = -(us[0] - us[1]) / (2 * e)
                a = np.linalg.solve(inertia(th[1]), np.diag(np.array(kt) / k_gain) @ g)
                out[name] = min(out[name], _bound(a))
            c.phi_k_hat, c.phi_d_hat, c.phi_a_hat = est
        c.set_inputs(th, thd, x, o[6:8])
        c.do_step(t, h)
        p.set_u(c.u)
        p.do_step(t, h)
        t += h
    return out


def main(argv=None):
    import argparse

    argparse.ArgumentParser(description=__doc__.splitlines()[0]).parse_args(argv)
    from tqdm import tqdm

    runs = (("42", 2, 1e-4), ("42", 2, 5e-4), ("42", 1, 1e-4), ("42", 1, 4e-4),
            ("proposed", 1, 1e-4))
    for law, case, h in tqdm(runs, desc="online-twin", unit="run"):
        r = transient_bounds(law, case, h)
        tqdm.write(f"law {law} case {case} h = {h * 1e3:g} ms: min over the first 0.1 s "
                   f"with P = J: {r['J'] * 1e3:.3f} ms, with P = J_hat: {r['J_hat'] * 1e3:.3f} ms")


if __name__ == "__main__":
    main()
