"""Helpers shared by the tests that drive the packaged FMUs: directly with fmpy's FMU2Slave
(as a user scripting fmpy: `open_fmu`, `closed_loop`, `refused_at_initialization`), or
through the project's driver with the Python controller as a shadow
(`fmu_matches_python_twin`)."""
import pathlib
from ctypes import byref

import numpy as np
import pytest
from fmpy import calloc, extract, free, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)
from fmpy.logging import addLoggerProxy

from ajfmu import cosim

ROOT = pathlib.Path(__file__).resolve().parents[2]
CONTROLLER = ROOT / "target" / "fmu" / "AdaptiveJacobianController.fmu"
PLANT = ROOT / "target" / "fmu" / "PlanarArmPlant.fmu"
MEASURED = ["theta[1]", "theta[2]", "theta_dot[1]", "theta_dot[2]",
            "x[1]", "x[2]", "x_dot[1]", "x_dot[2]"]
_extracted = {}
# fmpy's C logger proxy keeps one global pointer, to the logger of the callbacks it was
# last given: every instance that logs through a proxy (fmpy's default callbacks too)
# calls the newest one. Freed, it would crash a later test; so they all stay alive.
_loggers_alive = []


class Recorder:
    """fmpy logger callback that keeps every message."""

    def __init__(self):
        self.messages = []

    def __call__(self, env, instance, status, category, message):
        self.messages.append((status, category.decode(), message.decode()))

    def text(self):
        return "\n".join(m for _, _, m in self.messages)


def open_fmu(path, name, start=None, logger=None):
    start = start or {}
    md = read_model_description(path)
    variables = {v.name: v for v in md.modelVariables}
    if path not in _extracted:
        _extracted[path] = extract(path)
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=_extracted[path],
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
    if logger is None:
        fmu.instantiate()
    else:
        # Our own callbacks; fmpy's C proxy expands the "%s" format before calling us.
        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(logger)
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        addLoggerProxy(byref(cb))
        _loggers_alive.append(cb)  # keep the ctypes objects alive (above)
        fmu.instantiate(loggingOn=True, callbacks=cb)
    fmu.setupExperiment(startTime=0.0)
    for key, value in start.items():
        vr = [variables[key].valueReference]
        if variables[key].type in ("Integer", "Enumeration"):
            fmu.setInteger(vr, [value])
        else:
            fmu.setReal(vr, [value])
    fmu.enterInitializationMode()
    return fmu, {k: v.valueReference for k, v in variables.items()}


def closed_loop(seconds, controller_start=None, steps=None, reference=None, logger=None):
    """Controller FMU + plant FMU, Gauss-Seidel. `steps` is a function k -> h;
    `reference(t)` -> (xd, xd_dot, xd_ddot) feeds the external reference inputs."""
    c, cv = open_fmu(CONTROLLER, "controller", controller_start, logger)
    p, pv = open_fmu(PLANT, "plant")
    p.exitInitializationMode()
    plant_out = [pv[n] for n in MEASURED]
    c_in = [cv[n] for n in MEASURED]
    ref_in = [cv[n] for n in ("xd[1]", "xd[2]", "xd_dot[1]", "xd_dot[2]",
                              "xd_ddot[1]", "xd_ddot[2]")]
    u_out, u_in = [cv["u[1]"], cv["u[2]"]], [pv["u[1]"], pv["u[2]"]]
    e_out = [cv["e[1]"], cv["e[2]"]]

    def set_reference(t):
        if reference is not None:
            xd, xd_dot, xd_ddot = reference(t)
            c.setReal(ref_in, list(xd) + list(xd_dot) + list(xd_ddot))

    c.setReal(c_in, p.getReal(plant_out))
    set_reference(0.0)
    c.exitInitializationMode()
    t, k, us, es, ts = 0.0, 0, [], [], []
    while t < seconds - 1e-12:
        h = steps(k) if steps else 1e-4
        c.setReal(c_in, p.getReal(plant_out))
        set_reference(t)
        c.doStep(t, h)
        u = c.getReal(u_out)
        us.append(u)
        es.append(c.getReal(e_out))
        ts.append(t)
        p.setReal(u_in, u)
        p.doStep(t, h)
        t += h
        k += 1
    for fmu in (c, p):
        fmu.terminate()
        fmu.freeInstance()
    return np.array(ts), np.array(us), np.array(es)


def refused_at_initialization(start, words):
    """The controller with the start values `start` refuses fmi2ExitInitializationMode
    with an error log naming each of `words`; after fmi2Reset the instance, its start
    values back, initializes and steps."""
    log = Recorder()
    c, _ = open_fmu(CONTROLLER, "controller", start, log)
    with pytest.raises(FMICallException):
        c.exitInitializationMode()
    errors = "\n".join(m for s, cat, m in log.messages if cat == "logStatusError")
    for word in words:
        assert word in errors, errors
    c.reset()
    c.setupExperiment(startTime=0.0)
    c.enterInitializationMode()
    c.exitInitializationMode()
    c.doStep(0.0, 1e-4)
    c.freeInstance()


def fmu_matches_python_twin(controller_fmu, controller_start, plant_start, t_end=0.5):
    """`t_end` of closed loop (controller FMU + Python arm), the Python controller as a
    shadow on the same inputs at every step: u agrees to 1e-9 (relative, or absolute
    below 1 A), and so do the estimates at the end. Returns the run."""
    ctrl = cosim.FMUController(controller_fmu, controller_start)
    shadow = cosim.PythonController(controller_start)
    try:
        r = cosim.simulate(ctrl, cosim.PythonPlant(plant_start), t_end=t_end, shadow=shadow)
        assert r["shadow_max_rel_du"] < 1e-9, r["shadow_max_abs_du"]
        np.testing.assert_allclose(ctrl.get_estimates(), shadow.get_estimates(),
                                   rtol=1e-9, atol=1e-12)
    finally:
        ctrl.close()
    return r
