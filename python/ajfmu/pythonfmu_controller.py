"""The Python controller model as an FMU through pythonfmu (for benchmarks and tests).

Same variable names as AdaptiveJacobianController.fmu; `law`, `reference` and
`velocity_source` are Integer here (pythonfmu has no Enumeration type), with the same
values. Build with

    PYTHONPATH=python .venv/bin/pythonfmu build -f python/ajfmu/pythonfmu_controller.py \
        python/ajfmu -d target/fmu-python

(the second argument ships the ajfmu package in the FMU's resources).
"""

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real

from ajfmu.controller import CONTROLLER_DEFAULTS, AdaptiveJacobianController

INTEGER_PARAMETERS = ("law", "reference", "velocity_source")


class AdaptiveJacobianControllerPy(Fmi2Slave):
    author = "adaptive-jacobian-fmu"
    description = ("Adaptive inverse-Jacobian controller (Zhou et al. 2020), Python model "
                   "(ajfmu.controller) packaged with pythonfmu")

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._params = dict(CONTROLLER_DEFAULTS)
        self._t0 = 0.0
        self._ctrl = AdaptiveJacobianController(self._params)
        for name in CONTROLLER_DEFAULTS:
            kind = Integer if name in INTEGER_PARAMETERS else Real
            self.register_variable(kind(
                name, causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed,
                getter=lambda n=name: self._params[n],
                setter=lambda v, n=name: self._params.__setitem__(n, v)))
        for vec in ("theta", "theta_dot", "x", "x_dot", "xd", "xd_dot", "xd_ddot"):
            for i in (0, 1):
                self.register_variable(Real(
                    f"{vec}[{i + 1}]", causality=Fmi2Causality.input,
                    getter=lambda vec=vec, i=i: getattr(self._ctrl, vec)[i],
                    setter=lambda v, vec=vec, i=i: getattr(self._ctrl, vec).__setitem__(i, v)))
        for vec, n in (("u", 2), ("e", 2), ("s", 2), ("phi_k_hat", 3), ("phi_d_hat", 4),
                       ("phi_a_hat", 2)):
            for i in range(n):
                self.register_variable(Real(
                    f"{vec}[{i + 1}]", causality=Fmi2Causality.output,
                    getter=lambda vec=vec, i=i: getattr(self._ctrl, vec)[i]))

    def setup_experiment(self, start_time, stop_time, tolerance):
        self._t0 = start_time

    def exit_initialization_mode(self):
        old = self._ctrl
        self._ctrl = AdaptiveJacobianController(self._params)
        for vec in ("theta", "theta_dot", "x", "x_dot", "xd", "xd_dot", "xd_ddot"):
            getattr(self._ctrl, vec)[:] = getattr(old, vec)
        self._ctrl.initialize(self._t0)

    def do_step(self, current_time, step_size):
        self._ctrl.do_step(current_time, step_size)
        return True
