"""Co-simulation of the controller and the plant on fmpy, fixed step, Gauss-Seidel (or libcosim's Jacobi sequence).

Each communication step k (t = t0 + k h):

1. the controller's inputs are set from the plant's outputs at t,
2. the controller does its step (samples the inputs, sets u, advances its estimates),
3. the plant gets u and integrates over [t, t + h] with u held.

Either side can be the FMU or the independent Python model: every component has the same
small interface (`set_plant_outputs`, `initialize`, `do_step`, `get_u`, ... below).
FMUs are extracted once per process and file version; value references come from
`fmpy.read_model_description`, by FMI name. On the hot path the FMI functions are called
through ctypes with preallocated buffers (fmpy's `setReal` builds new ctypes arrays on
every call, which costs more than the controller itself).

Samples are recorded every `record_dt` (every round(record_dt / h) steps) from t0 to t_end
inclusive: t, θ, θ̇, x, ẋ, xd, u, e, s and the estimates. The estimates are read before the
controller's step, so all values in a sample refer to the same time t. For the sample at
t_end the controller makes one more step (the plant does not), so that u(t_end) exists.
"""

import atexit
import ctypes
import math
import os
import shutil
import time
from pathlib import Path

import numpy as np

from . import cases
from .arm import ArmDiverged, PlanarArm
from .controller import AdaptiveJacobianController, circle_reference

REPO = Path(__file__).resolve().parents[2]
FMU_DIR = REPO / "target" / "fmu"
CONTROLLER_FMU = FMU_DIR / "AdaptiveJacobianController.fmu"
PLANT_FMU = FMU_DIR / "PlanarArmPlant.fmu"

CONTROLLER_INPUTS = ["theta[1]", "theta[2]", "theta_dot[1]", "theta_dot[2]",
                     "x[1]", "x[2]", "x_dot[1]", "x_dot[2]"]
CONTROLLER_OUTPUTS = ["u[1]", "u[2]", "e[1]", "e[2]", "s[1]", "s[2]"]
ESTIMATES = (["phi_k_hat[1]", "phi_k_hat[2]", "phi_k_hat[3]"]
             + [f"phi_d_hat[{i}]" for i in (1, 2, 3, 4)]
             + ["phi_a_hat[1]", "phi_a_hat[2]"])
PLANT_OUTPUTS = CONTROLLER_INPUTS  # the plant's outputs carry the same names

FMI2_OK, FMI2_WARNING, FMI2_DISCARD = 0, 1, 2


class SimulationDiverged(RuntimeError):
    """A component refused a step (fmi2Discard / non-finite state)."""

    def __init__(self, message, t):
        super().__init__(message)
        self.t = t


class FMIError(RuntimeError):
    pass


# ---------------------------------------------------------------------------------------
# FMUs
# ---------------------------------------------------------------------------------------

_EXTRACTED = {}


def _cleanup():
    for unzipdir, _ in _EXTRACTED.values():
        shutil.rmtree(unzipdir, ignore_errors=True)


atexit.register(_cleanup)


def load_fmu(path):
    """(unzip directory, model description) of the FMU at `path`, extracted once."""
    from fmpy import extract, read_model_description

    path = Path(path).resolve()
    if not path.is_file():
        raise FileNotFoundError(f"{path} does not exist (build it with scripts/build-fmus)")
    key = (str(path), path.stat().st_mtime_ns)
    if key not in _EXTRACTED:
        _EXTRACTED[key] = (extract(str(path)), read_model_description(str(path)))
    return _EXTRACTED[key]


class FMUComponent:
    """An FMI 2.0 Co-Simulation FMU, instantiated and in Initialization Mode.

    `start_values` maps FMI names to values; Real, Integer, Enumeration and Boolean
    variables are set with the matching fmi2Set* call; an enumeration may also be given
    by its item name.
    """

    def __init__(self, path, start_values=None, instance_name=None, t0=0.0, logging=False):
        from fmpy.fmi2 import FMU2Slave

        unzipdir, md = load_fmu(path)
        self.path = Path(path)
        self.model_description = md
        self.variables = {v.name: v for v in md.modelVariables}
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir,
                             modelIdentifier=md.coSimulation.modelIdentifier,
                             instanceName=instance_name or md.coSimulation.modelIdentifier)
        self.fmu.instantiate(loggingOn=logging)
        self._c = self.fmu.component
        self._dll = self.fmu.dll
        self._do_step = self._dll.fmi2DoStep
        self._do_step.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double,
                                  ctypes.c_int]
        self._do_step.restype = ctypes.c_int
        self._initialized = False
        try:
            self.fmu.setupExperiment(startTime=t0)
            self.set_start_values(start_values or {})
            self.fmu.enterInitializationMode()
        except BaseException:
            self.close()
            raise

    def vr(self, name):
        try:
            return self.variables[name].valueReference
        except KeyError:
            raise KeyError(f"{self.path.name} has no variable {name!r}") from None

    def set_start_values(self, start_values):
        for name, value in start_values.items():
            var = self.variables.get(name)
            if var is None:
                raise KeyError(f"{self.path.name} has no variable {name!r}")
            vr = [var.valueReference]
            if var.type == "Real":
                self.fmu.setReal(vr, [float(value)])
            elif var.type in ("Integer", "Enumeration"):
                if isinstance(value, str):
                    items = {i.name: int(i.value) for i in var.declaredType.items}
                    value = items[value]
                self.fmu.setInteger(vr, [int(value)])
            elif var.type == "Boolean":
                self.fmu.setBoolean(vr, [bool(value)])
            elif var.type == "String":
                self.fmu.setString(vr, [str(value)])
            else:
                raise TypeError(f"cannot set {name} of type {var.type}")

    def real_getter(self, names):
        """A function that returns the current values of `names` as a list."""
        n = len(names)
        vrs = (ctypes.c_uint * n)(*[self.vr(name) for name in names])
        buf = (ctypes.c_double * n)()
        f, c = self._dll.fmi2GetReal, self._c

        def get():
            status = f(c, vrs, n, buf)
            if status > FMI2_WARNING:
                raise FMIError(f"{self.path.name}: fmi2GetReal{tuple(names)} -> {status}")
            return buf[:]

        return get

    def real_setter(self, names):
        """A function that sets `names` to a sequence of len(names) floats."""
        n = len(names)
        vrs = (ctypes.c_uint * n)(*[self.vr(name) for name in names])
        buf = (ctypes.c_double * n)()
        f, c = self._dll.fmi2SetReal, self._c

        def set_(values):
            buf[:] = values
            status = f(c, vrs, n, buf)
            if status > FMI2_WARNING:
                raise FMIError(f"{self.path.name}: fmi2SetReal{tuple(names)} -> {status}")

        return set_

    def get(self, names):
        return self.real_getter(names)()

    def initialize(self, t0=0.0):
        self.fmu.exitInitializationMode()
        self._initialized = True

    def do_step(self, t, h):
        status = self._do_step(self._c, t, h, 1)
        if status == FMI2_DISCARD:
            raise SimulationDiverged(f"{self.path.name}: fmi2DoStep({t}, {h}) -> fmi2Discard",
                                     t)
        if status > FMI2_WARNING:
            raise FMIError(f"{self.path.name}: fmi2DoStep({t}, {h}) -> {status}")

    def close(self):
        if self.fmu is None:
            return
        try:
            if self._initialized:
                self.fmu.terminate()
        finally:
            self.fmu.freeInstance()
            self.fmu = None


class FMUController(FMUComponent):
    """AdaptiveJacobianController.fmu with the driver's controller interface."""

    def __init__(self, path=CONTROLLER_FMU, start_values=None, instance_name="controller",
                 **kw):
        super().__init__(path, start_values, instance_name, **kw)
        self.set_plant_outputs = self.real_setter(CONTROLLER_INPUTS)
        self._get_u = self.real_getter(["u[1]", "u[2]"])
        self.get_outputs = self.real_getter(CONTROLLER_OUTPUTS)
        self.get_estimates = self.real_getter(ESTIMATES)

    def get_u(self):
        return self._get_u()


class FMUPlant(FMUComponent):
    """PlanarArmPlant.fmu with the driver's plant interface."""

    def __init__(self, path=PLANT_FMU, start_values=None, instance_name="plant", **kw):
        super().__init__(path, start_values, instance_name, **kw)
        self.set_u = self.real_setter(["u[1]", "u[2]"])
        self.set_kt = self.real_setter(["KT[1]", "KT[2]"])
        self.outputs = self.real_getter(PLANT_OUTPUTS)
        self.get_tau = self.real_getter(["tau[1]", "tau[2]"])


# ---------------------------------------------------------------------------------------
# Python models with the same interface
# ---------------------------------------------------------------------------------------


class PythonController(AdaptiveJacobianController):
    """The Python controller model with the driver's controller interface."""

    def set_plant_outputs(self, y):
        self.set_inputs(y[0:2], y[2:4], y[4:6], y[6:8])

    def get_u(self):
        return self.u

    def get_outputs(self):
        return (*self.u, *self.e, *self.s)

    def get_estimates(self):
        return (*self.phi_k_hat, *self.phi_d_hat, *self.phi_a_hat)

    def close(self):
        pass


class PythonPlant(PlanarArm):
    """The Python arm model with the driver's plant interface."""

    def do_step(self, t, h):
        try:
            super().do_step(t, h)
        except ArmDiverged as exc:
            raise SimulationDiverged(str(exc), t) from exc

    def get_tau(self):
        return self.tau

    def close(self):
        pass


def make_controller(kind, start_values, path=CONTROLLER_FMU):
    if kind == "fmu":
        return FMUController(path, start_values)
    if kind == "python":
        return PythonController(start_values)
    raise ValueError(f"controller kind {kind!r}: use 'fmu' or 'python'")


def make_plant(kind, start_values, path=PLANT_FMU):
    if kind == "fmu":
        return FMUPlant(path, start_values)
    if kind == "python":
        return PythonPlant(start_values)
    raise ValueError(f"plant kind {kind!r}: use 'fmu' or 'python'")


# ---------------------------------------------------------------------------------------
# The master
# ---------------------------------------------------------------------------------------

RECORDED = {  # name -> number of columns
    "theta": 2, "theta_dot": 2, "x": 2, "x_dot": 2, "u": 2, "e": 2, "s": 2,
    "phi_k_hat": 3, "phi_d_hat": 4, "phi_a_hat": 2,
}


def simulate(controller, plant, h=cases.H_CANONICAL, t_end=cases.T_END, t0=0.0,
             record_dt=1e-3, circle=None, shadow=None, scheme="gauss-seidel",
             progress=None):
    """Run the closed loop from t0 to t_end with communication step h.

    `controller` and `plant` are fresh components (constructed, not initialized); they are
    initialized here, not closed. `circle` = (center, radius, rate, phase) of the desired
    trajectory used for the recorded xd (default: the paper's). `shadow`, if given, is a
    second controller fed the same inputs at every step; the result then holds the
    largest difference between its u and the controller's u.

    Returns a dict of numpy arrays (keys "t", "xd" and those of RECORDED, one row per
    sample) plus "h", "steps", "wall_time" and, with a shadow, "shadow_max_abs_du" and
    "shadow_max_rel_du" (|Δu| / max(|u|, 1), maximised over steps and components).
    If a component refuses a step, SimulationDiverged is raised with the samples so far
    in its `partial` attribute.

    `scheme`: "gauss-seidel" (the default, control-law.md: the plant is driven over
    [t_k, t_k + h] by the u computed from the samples at t_k) or "jacobi", the sequence of
    libcosim's fixed-step master: both components step from the values exchanged before
    the step, so the plant is driven by the u of the previous controller step (by the u of
    initialization in the first step), and the communication points are libcosim's,
    t_k = (t0_ns + k h_ns) / 1e9 with integer nanoseconds, each step t_(k+1) - t_k.

    `progress`: a label for a progress bar (tqdm, on stderr) of the communication steps,
    advanced at each recorded sample; none without it.
    """
    if scheme not in ("gauss-seidel", "jacobi"):
        raise ValueError(f"scheme {scheme!r}: use 'gauss-seidel' or 'jacobi'")
    jacobi = scheme == "jacobi"
    n_steps = round((t_end - t0) / h)
    if not math.isclose(n_steps * h, t_end - t0, rel_tol=1e-9):
        raise ValueError(f"h = {h} does not divide [{t0}, {t_end}]")
    every = round(record_dt / h)
    if every < 1 or not math.isclose(every * h, record_dt, rel_tol=1e-9):
        raise ValueError(f"h = {h} does not divide record_dt = {record_dt}")
    center, radius, rate, phase = circle or (cases.CIRCLE["circle_center"],
                                             cases.CIRCLE["circle_radius"],
                                             cases.CIRCLE["circle_rate"],
                                             cases.CIRCLE["circle_phase"])
    rows = []
    ctrl_set, ctrl_step, ctrl_u = (controller.set_plant_outputs, controller.do_step,
                                   controller.get_u)
    plant_set, plant_step, plant_out = plant.set_u, plant.do_step, plant.outputs
    max_abs = max_rel = 0.0
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=n_steps + 1, desc=progress, unit="step", unit_scale=True)

    wall = time.perf_counter()
    plant.initialize(t0)
    y = plant_out()
    ctrl_set(y)
    controller.initialize(t0)
    if shadow is not None:
        shadow.set_plant_outputs(y)
        shadow.initialize(t0)
    if jacobi:
        t0_ns, h_ns = round(t0 * 1e9), round(h * 1e9)
        u = ctrl_u()  # what libcosim passes to the plant in the first step
    k = 0
    try:
        for k in range(n_steps + 1):
            if jacobi:
                t = (t0_ns + k * h_ns) / 1e9
                h_k = (t0_ns + (k + 1) * h_ns) / 1e9 - t
                u_held = u
            else:
                t, h_k = t0 + k * h, h
            ctrl_set(y)
            if k % every == 0:
                est = controller.get_estimates()
                ctrl_step(t, h_k)
                out = controller.get_outputs()
                u = out[0:2]
                rows.append((t, *y, *circle_reference(t, center, radius, rate, phase)[0],
                             *out, *est))
                if bar is not None:
                    bar.update(min(every, n_steps + 1 - k))
            else:
                ctrl_step(t, h_k)
                u = ctrl_u()
            if shadow is not None:
                shadow.set_plant_outputs(y)
                shadow.do_step(t, h_k)
                us = shadow.get_u()
                for a, b in zip(u, us):
                    d = abs(a - b)
                    max_abs = max(max_abs, d)
                    max_rel = max(max_rel, d / max(abs(a), 1.0))
            if k < n_steps:
                plant_set(u_held if jacobi else u)
                plant_step(t, h_k)
                y = plant_out()
    except SimulationDiverged as exc:
        exc.partial = _to_arrays(rows)
        exc.partial["h"] = h
        raise
    finally:
        if bar is not None:
            bar.close()
    result = _to_arrays(rows)
    result.update(h=h, steps=n_steps, wall_time=time.perf_counter() - wall)
    if shadow is not None:
        result.update(shadow_max_abs_du=max_abs, shadow_max_rel_du=max_rel)
    return result


def _to_arrays(rows):
    a = np.array(rows, dtype=float).reshape(len(rows), -1)
    out = {"t": a[:, 0]}
    col = 1
    for name, n in [("theta", 2), ("theta_dot", 2), ("x", 2), ("x_dot", 2), ("xd", 2),
                    ("u", 2), ("e", 2), ("s", 2), ("phi_k_hat", 3), ("phi_d_hat", 4),
                    ("phi_a_hat", 2)]:
        out[name] = a[:, col:col + n]
        col += n
    return out


def rmse(result, t_from=None, t_to=None):
    """RMSE (43) per coordinate of x - xd over the samples with t_from <= t <= t_to."""
    t = result["t"]
    mask = np.ones_like(t, dtype=bool)
    eps = 1e-9
    if t_from is not None:
        mask &= t >= t_from - eps
    if t_to is not None:
        mask &= t <= t_to + eps
    d = result["x"][mask] - result["xd"][mask]
    return np.sqrt(np.mean(d * d, axis=0))


def rmse_norm(result, t_from=None, t_to=None):
    """RMSE of the error norm |x - xd| over [t_from, t_to]."""
    r = rmse(result, t_from, t_to)
    return float(math.hypot(r[0], r[1]))


def error_norm_at_end(result):
    d = result["x"][-1] - result["xd"][-1]
    return float(math.hypot(d[0], d[1]))


def run_case(law, case, controller="fmu", plant="fmu", h=cases.H_CANONICAL,
             t_end=cases.T_END, controller_overrides=None, plant_overrides=None,
             controller_path=CONTROLLER_FMU, plant_path=PLANT_FMU, scheme="gauss-seidel",
             progress=None):
    """Build the components for (law, case), run, close them, return the result.
    `progress`: a label for simulate's progress bar.

    A top-level function so that it can run in a worker process. If the run diverges the
    result holds the samples so far and "diverged_at" (the time of the refused step).
    """
    csv, psv = cases.start_values(law, case)
    csv.update(controller_overrides or {})
    psv.update(plant_overrides or {})
    ctrl = make_controller(controller, csv, controller_path)
    try:
        pl = make_plant(plant, psv, plant_path)
        try:
            try:
                result = simulate(ctrl, pl, h=h, t_end=t_end, circle=cases.circle_from(csv),
                                  scheme=scheme, progress=progress)
                result.update(diverged_at=None, diverged_because=None)
            except SimulationDiverged as exc:
                result = exc.partial
                result.update(diverged_at=exc.t, diverged_because=str(exc), steps=None,
                              wall_time=None)
        finally:
            pl.close()
    finally:
        ctrl.close()
    result.update(law=cases.normalize_law(law), case=case, controller=controller,
                  plant=plant, pid=os.getpid())
    return result


def _run_case_kw(kw):
    return run_case(**kw)


def run_many(specs, jobs=None, progress=None):
    """run_case(**spec) for every spec, in `jobs` worker processes (default: CPU count).

    Returns the results in the order of `specs`. Each worker extracts the FMUs once.
    `progress`: a label for a progress bar (tqdm, on stderr) of the finished runs; none
    without it.
    """
    specs = list(specs)
    jobs = jobs or os.cpu_count() or 1
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(specs), desc=progress, unit="run")
    try:
        if jobs == 1 or len(specs) == 1:
            results = []
            for kw in specs:
                results.append(run_case(**kw))
                if bar is not None:
                    bar.update()
            return results
        from concurrent.futures import ProcessPoolExecutor, as_completed

        with ProcessPoolExecutor(max_workers=min(jobs, len(specs))) as pool:
            futures = [pool.submit(_run_case_kw, kw) for kw in specs]
            for f in as_completed(futures):
                if bar is not None:
                    bar.update()
            return [f.result() for f in futures]
    finally:
        if bar is not None:
            bar.close()


def main(argv=None):
    """`ajfmu run`: one closed loop of the paper's cases; prints its RMSE (43)."""
    import argparse

    ap = argparse.ArgumentParser(description="One closed loop of the paper's canonical cases "
                                 "(control-law.md): the controller drives the plant "
                                 "(Gauss-Seidel, fmpy); prints the RMSE (43) and the error "
                                 "at the end.")
    ap.add_argument("law", choices=("proposed", "22", "41", "42"))
    ap.add_argument("case", type=int, choices=(1, 2))
    ap.add_argument("--controller", choices=("fmu", "python"), default="fmu")
    ap.add_argument("--plant", choices=("fmu", "python"), default="fmu")
    ap.add_argument("--h", type=float, default=cases.H_CANONICAL,
                    help="communication step (s), default 1e-4")
    ap.add_argument("--t-end", type=float, default=cases.T_END, help="end time (s)")
    ap.add_argument("--csv", help="write t, x1, x2, xd1, xd2, u1, u2 to this file")
    a = ap.parse_args(argv)
    r = run_case(a.law, a.case, controller=a.controller, plant=a.plant, h=a.h,
                 t_end=a.t_end, progress=f"law {a.law} case {a.case}")
    if r["diverged_at"] is not None:
        print(f"diverged at t = {r['diverged_at']:.4f} s: {r['diverged_because']}")
        return 1
    e1, e2 = rmse(r)
    print(f"law {a.law}, case {a.case}, h = {a.h:g} s, {a.controller} controller, {a.plant} "
          f"plant: RMSE x1 {e1:.6f} m, x2 {e2:.6f} m; |x - xd| at {a.t_end:g} s "
          f"{1e3 * error_norm_at_end(r):.4f} mm")
    if a.csv:
        table = np.column_stack([r["t"], r["x"], r["xd"], r["u"]])
        np.savetxt(a.csv, table, delimiter=",", header="t,x1,x2,xd1,xd2,u1,u2", comments="")
        print(f"wrote {a.csv}")
    return 0
