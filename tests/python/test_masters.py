"""Independent masters (issue 4): the paper's case 1 in fmpy, the Rust `fmi` crate and DNV
libcosim (libcosimpy), which must agree on u to 1e-12.

Case 1 = both FMUs with their default parameters, h = 1e-4 s, here 2 s (20000 steps).
All masters load the same binaries, so any difference comes from the master.

Coupling. fmpy and the `fmi` crate run the project's Gauss-Seidel scheme
(docs/control-law.md): at t_k the controller gets the plant's outputs and steps, then the
plant gets u and steps over [t_k, t_k + h]. libcosim cannot: its only fixed-step master
algorithm (fixed_step_algorithm, the one `CosimExecution.from_step_size` creates) is a
Jacobi scheme. It steps all slaves in parallel from the inputs transferred after the
previous step, and transfers outputs to inputs only after every slave has stepped, so the
plant integrates [t_k, t_k + h] with the u computed at t_(k-1). Its initialization does
2 (= number of slaves) get/transfer iterations in initialization mode, then
fmi2ExitInitializationMode and one more transfer; its time is integer nanoseconds, so
t_k = (k 1e5 ns) / 1e9 and the step passed to fmi2DoStep is t_(k+1) - t_k. There is no
libcosim option that orders the slaves, so libcosim is compared with fmpy and the `fmi`
crate running that same Jacobi scheme (reproduced here and in
examples/fmi_crate_case1/case.rs). Gauss-Seidel is compared between fmpy and the `fmi`
crate. The two schemes give clearly different u (test_libcosim_is_jacobi...).

The `fmi` crate runs come from `cargo run --release --example fmi_crate_case1`, executed
by this module itself (no dependence on test order or on files left by other tests).
"""

import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

pytestmark = pytest.mark.slow  # 20 s and 2 s closed loops in four masters (module fixtures)

REPO = Path(__file__).resolve().parents[2]

STEPS = 20_000  # 2 s
H = 1e-4
H_NS = 100_000
TOLERANCE = 1e-12  # on |du| / max(|u|, 1)

MEASUREMENTS = ["theta[1]", "theta[2]", "theta_dot[1]", "theta_dot[2]",
                "x[1]", "x[2]", "x_dot[1]", "x_dot[2]"]
CURRENTS = ["u[1]", "u[2]"]


def libcosim_time(k):
    """libcosim's communication point k in seconds (int64 ns -> double, as libcosim)."""
    return (k * H_NS) / 1e9


def max_relative_difference(a, b):
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape, (a.shape, b.shape)
    return float(np.max(np.abs(a - b) / np.maximum(np.abs(a), 1.0)))


# ---------------------------------------------------------------------------------------
# fmpy
# ---------------------------------------------------------------------------------------

class FmpySlave:
    """An FMU through fmpy's FMU2Slave, in initialization mode after construction."""

    def __init__(self, path, name, integers=None):
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave

        md = read_model_description(str(path))
        self.unzipdir = extract(str(path))
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=self.unzipdir,
                             modelIdentifier=md.coSimulation.modelIdentifier,
                             instanceName=name)
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=0.0)
        for key, value in (integers or {}).items():
            self.fmu.setInteger([self.vr[key]], [value])
        self.fmu.enterInitializationMode()

    def vrs(self, names):
        return [self.vr[n] for n in names]

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()
        shutil.rmtree(self.unzipdir, ignore_errors=True)


def run_fmpy(controller_fmu, plant_fmu, scheme, steps=STEPS, controller_integers=None):
    """u after each controller step, (steps, 2)."""
    c = FmpySlave(controller_fmu, "controller", controller_integers)
    p = FmpySlave(plant_fmu, "plant")
    cy, cu = c.vrs(MEASUREMENTS), c.vrs(CURRENTS)
    pu, py = p.vrs(CURRENTS), p.vrs(MEASUREMENTS)
    trace = np.empty((steps, 2))
    try:
        if scheme == "gauss-seidel":
            p.fmu.exitInitializationMode()
            y = p.fmu.getReal(py)
            c.fmu.setReal(cy, y)
            c.fmu.exitInitializationMode()
            for k in range(steps):
                t = k * H
                c.fmu.setReal(cy, y)
                c.fmu.doStep(t, H)
                u = c.fmu.getReal(cu)
                trace[k] = u
                p.fmu.setReal(pu, u)
                p.fmu.doStep(t, H)
                y = p.fmu.getReal(py)
        elif scheme == "jacobi":
            for _ in range(2):  # libcosim: one iteration per slave
                y, u = p.fmu.getReal(py), c.fmu.getReal(cu)
                c.fmu.setReal(cy, y)
                p.fmu.setReal(pu, u)
            c.fmu.exitInitializationMode()
            p.fmu.exitInitializationMode()
            y, u = p.fmu.getReal(py), c.fmu.getReal(cu)
            for k in range(steps):
                t, t_next = libcosim_time(k), libcosim_time(k + 1)
                c.fmu.setReal(cy, y)
                p.fmu.setReal(pu, u)
                c.fmu.doStep(t, t_next - t)
                p.fmu.doStep(t, t_next - t)
                y, u = p.fmu.getReal(py), c.fmu.getReal(cu)
                trace[k] = u
        else:
            raise ValueError(scheme)
    finally:
        c.close()
        p.close()
    return trace


# ---------------------------------------------------------------------------------------
# libcosim
# ---------------------------------------------------------------------------------------

def run_libcosim(controller_fmu, plant_fmu, steps=STEPS, controller_integers=None):
    """u after each libcosim step (fixed_step_algorithm, h = 1e5 ns), (steps, 2)."""
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    # libcosim ignores Enumeration variables, so the FMUs declare their options (law,
    # reference, ...) as Integers with min and max; they are set here as initial values.
    log_output_level(CosimLogLevel.ERROR)
    execution = CosimExecution.from_step_size(step_size=H_NS)
    c = execution.add_local_slave(CosimLocalSlave(fmu_path=str(controller_fmu),
                                                  instance_name="controller"))
    p = execution.add_local_slave(CosimLocalSlave(fmu_path=str(plant_fmu),
                                                  instance_name="plant"))
    assert c >= 0 and p >= 0, "libcosim could not load the FMUs"

    def refs(index):
        return {v.name.decode(): v.reference for v in execution.slave_variables(index)}

    cv, pv = refs(c), refs(p)
    for key, value in (controller_integers or {}).items():
        assert execution.integer_initial_value(c, cv[key], value), key
    for name in MEASUREMENTS:
        assert execution.connect_real_variables(p, pv[name], c, cv[name]) == 0, name
    for name in CURRENTS:
        assert execution.connect_real_variables(c, cv[name], p, pv[name]) == 0, name
    observer = CosimObserver.create_time_series(buffer_size=steps + 10)
    assert execution.add_observer(observer)
    for name in CURRENTS:
        observer.start_time_series(c, cv[name], CosimVariableType.REAL)
    assert execution.step(steps), "libcosim step failed"
    status = execution.status()
    assert status.current_time == steps * H_NS
    columns = []
    for name in CURRENTS:
        times, step_numbers, values = observer.time_series_real_samples(
            c, cv[name], from_step=1, sample_count=steps)
        assert list(step_numbers) == list(range(1, steps + 1))
        assert times[0] == H_NS and times[-1] == steps * H_NS
        columns.append(values)
    return np.array(columns).T


# ---------------------------------------------------------------------------------------
# the fmi crate (Rust), via examples/fmi_crate_case1
# ---------------------------------------------------------------------------------------

def cargo():
    exe = shutil.which("cargo") or str(Path.home() / ".cargo" / "bin" / "cargo")
    assert Path(exe).exists(), "cargo not found: the fmi crate master needs it"
    return exe


def run_fmi_crate(scheme, out_dir, fmu_dir, steps=STEPS):
    out = Path(out_dir) / f"fmi_crate_{scheme}.csv"
    cmd = [cargo(), "run", "--quiet", "--release", "--example", "fmi_crate_case1", "--",
           "--scheme", scheme, "--steps", str(steps), "--fmu-dir", str(fmu_dir), str(out)]
    proc = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True,
                          env={**os.environ, "CARGO_TERM_COLOR": "never"})
    assert proc.returncode == 0, f"{' '.join(cmd)} failed:\n{proc.stdout}\n{proc.stderr}"
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    assert data.shape == (steps, 3)
    assert (data[:, 0] == np.arange(steps)).all()
    return data[:, 1:]


# ---------------------------------------------------------------------------------------
# fixtures (module scope: each run once)
# ---------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def fmu_dir(controller_fmu, plant_fmu):
    assert controller_fmu.parent == plant_fmu.parent
    return controller_fmu.parent


@pytest.fixture(scope="module")
def fmpy_gauss_seidel(controller_fmu, plant_fmu):
    return run_fmpy(controller_fmu, plant_fmu, "gauss-seidel")


@pytest.fixture(scope="module")
def fmpy_jacobi(controller_fmu, plant_fmu):
    return run_fmpy(controller_fmu, plant_fmu, "jacobi")


@pytest.fixture(scope="module")
def libcosim_trace(controller_fmu, plant_fmu):
    return run_libcosim(controller_fmu, plant_fmu)


@pytest.fixture(scope="module")
def fmi_crate_out(tmp_path_factory):
    return tmp_path_factory.mktemp("fmi_crate")


@pytest.fixture(scope="module")
def fmi_crate_gauss_seidel(fmi_crate_out, fmu_dir):
    return run_fmi_crate("gauss-seidel", fmi_crate_out, fmu_dir)


@pytest.fixture(scope="module")
def fmi_crate_jacobi(fmi_crate_out, fmu_dir):
    return run_fmi_crate("jacobi", fmi_crate_out, fmu_dir)


# ---------------------------------------------------------------------------------------
# tests
# ---------------------------------------------------------------------------------------

def test_runs_are_sane(fmpy_gauss_seidel, libcosim_trace):
    for trace in (fmpy_gauss_seidel, libcosim_trace):
        assert trace.shape == (STEPS, 2)
        assert np.isfinite(trace).all()
        # after the transient the currents are of order 1 A (the loop tracks the circle)
        assert np.abs(trace[-1000:]).max() < 10.0


def test_gauss_seidel_fmpy_and_fmi_crate_agree(fmpy_gauss_seidel, fmi_crate_gauss_seidel):
    d = max_relative_difference(fmpy_gauss_seidel, fmi_crate_gauss_seidel)
    assert d <= TOLERANCE, f"fmpy vs fmi crate (Gauss-Seidel): {d:.3e}"


def test_libcosim_agrees_with_fmpy_and_fmi_crate_under_its_jacobi_scheme(
        libcosim_trace, fmpy_jacobi, fmi_crate_jacobi):
    d_fmpy = max_relative_difference(libcosim_trace, fmpy_jacobi)
    d_rust = max_relative_difference(libcosim_trace, fmi_crate_jacobi)
    assert d_fmpy <= TOLERANCE, f"libcosim vs fmpy (Jacobi): {d_fmpy:.3e}"
    assert d_rust <= TOLERANCE, f"libcosim vs fmi crate (Jacobi): {d_rust:.3e}"


def test_libcosim_is_jacobi_not_gauss_seidel(libcosim_trace, fmpy_gauss_seidel):
    # Steps 0 and 1 sample the same plant outputs in both schemes: libcosim reads u in
    # initialization mode (the FMU computes it there), so the plant's first step uses
    # u(t0) in both ...
    assert max_relative_difference(libcosim_trace[:2], fmpy_gauss_seidel[:2]) <= TOLERANCE
    # ... from then on the plant lags u by one step under libcosim.
    assert max_relative_difference(libcosim_trace[2:3], fmpy_gauss_seidel[2:3]) > 1e-2
    assert max_relative_difference(libcosim_trace, fmpy_gauss_seidel) > 1e-2



def test_libcosim_sets_the_law_parameter(controller_fmu, plant_fmu):
    """The options are Integers, so libcosim can select law (41); it then agrees with fmpy
    running the same scheme, and differs from the proposed law."""
    steps = 2000
    law41 = {"law": 2}
    cosim_41 = run_libcosim(controller_fmu, plant_fmu, steps, law41)
    fmpy_41 = run_fmpy(controller_fmu, plant_fmu, "jacobi", steps, law41)
    assert max_relative_difference(cosim_41, fmpy_41) <= TOLERANCE
    cosim_22 = run_libcosim(controller_fmu, plant_fmu, steps)
    assert max_relative_difference(cosim_41, cosim_22) > 1e-3
