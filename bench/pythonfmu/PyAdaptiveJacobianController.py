"""The controller as users would otherwise write it: Python, packaged with pythonfmu.

The law is `ajfmu.controller.AdaptiveJacobianController` (the project's independent
pure-Python implementation of docs/control-law.md), wrapped in a pythonfmu `Fmi2Slave`
with the same variable names as AdaptiveJacobianController.fmu: inputs theta[1..2],
theta_dot, x, x_dot, xd, xd_dot, xd_ddot; outputs u, e, s and the estimates; parameters
as in `CONTROLLER_DEFAULTS`. `law`, `reference` and `velocity_source` are Integers here
(pythonfmu has no Enumeration type) with the values of our enumerations.

Semantics as ours: fmi2ExitInitializationMode builds the controller from the parameters
and computes u from the inputs set so far; fmi2DoStep(t, h) samples the inputs, sets u
from them and advances the estimates to t + h.

Build (scripts/bench does this):

    .venv/bin/pythonfmu build -f bench/pythonfmu/PyAdaptiveJacobianController.py \
        python/ajfmu -d target/pythonfmu

(the second argument ships the ajfmu package in the FMU's resources; it needs only the
Python standard library at run time).
"""

import math

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real

from ajfmu.controller import CONTROLLER_DEFAULTS, AdaptiveJacobianController

INTEGER_PARAMETERS = ("law", "reference", "velocity_source")
INPUTS = ("theta", "theta_dot", "x", "x_dot", "xd", "xd_dot", "xd_ddot")
INPUT_STARTS = {"theta": (math.pi / 2, math.pi / 6)}
OUTPUTS = (("u", 2), ("e", 2), ("s", 2), ("phi_k_hat", 3), ("phi_d_hat", 4),
           ("phi_a_hat", 2))


class PyAdaptiveJacobianController(Fmi2Slave):
    author = "adaptive-jacobian-fmu"
    description = ("Adaptive inverse-Jacobian controller (Zhou et al., Complexity 2020), "
                   "pure Python (ajfmu.controller) packaged with pythonfmu: the benchmark's "
                   "alternative to the native FMU")

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._params = dict(CONTROLLER_DEFAULTS)
        self._t0 = 0.0
        self._ctrl = AdaptiveJacobianController(self._params)
        for name in INPUTS:
            getattr(self._ctrl, name)[:] = INPUT_STARTS.get(name, (0.0, 0.0))
        for name in CONTROLLER_DEFAULTS:
            if not math.isfinite(CONTROLLER_DEFAULTS[name]):
                # pythonfmu would write start="inf", which is not an xs:double (INF); no
                # default is infinite since issue 18 (u_max = 0 and equal box bounds mean
                # "off"), the guard stays for any that would be.
                continue
            kind = Integer if name in INTEGER_PARAMETERS else Real
            self.register_variable(kind(
                name, causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed,
                getter=lambda n=name: self._params[n],
                setter=lambda v, n=name: self._params.__setitem__(n, v)))
        for name in INPUTS:
            for i in (0, 1):
                self.register_variable(Real(
                    f"{name}[{i + 1}]", causality=Fmi2Causality.input,
                    getter=lambda n=name, i=i: getattr(self._ctrl, n)[i],
                    setter=lambda v, n=name, i=i: getattr(self._ctrl, n).__setitem__(i, v)))
        for name, n in OUTPUTS:
            for i in range(n):
                self.register_variable(Real(
                    f"{name}[{i + 1}]", causality=Fmi2Causality.output,
                    getter=lambda n=name, i=i: getattr(self._ctrl, n)[i]))

    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        self._t0 = start_time

    def exit_initialization_mode(self):
        inputs = {name: list(getattr(self._ctrl, name)) for name in INPUTS}
        self._ctrl = AdaptiveJacobianController(self._params)
        for name, values in inputs.items():
            getattr(self._ctrl, name)[:] = values
        self._ctrl.initialize(self._t0)

    def do_step(self, current_time, step_size):
        self._ctrl.do_step(current_time, step_size)
        return True
