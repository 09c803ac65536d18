"""The pythonfmu controller of the benchmark (bench/pythonfmu, issue 5) gives our u.

The FMU is built here, into a temporary directory, from
bench/pythonfmu/PyAdaptiveJacobianController.py with pythonfmu (it wraps the project's
pure-Python law, ajfmu.controller). Both controllers are driven by the same fmpy loop:
the closed loop of our controller FMU and the plant FMU (Gauss-Seidel, h = 1e-4 s), the
pythonfmu controller fed the same inputs at every step; and, separately, the pythonfmu
controller closing the loop with the plant on its own. Short runs (0.2 s), u to 1e-9.
"""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
SCRIPT = REPO / "bench" / "pythonfmu" / "PyAdaptiveJacobianController.py"

H = 1e-4
STEPS = 2000  # 0.2 s
TOLERANCE = 1e-9  # on |du| / max(|u|, 1)
MEASUREMENTS = ["theta[1]", "theta[2]", "theta_dot[1]", "theta_dot[2]",
                "x[1]", "x[2]", "x_dot[1]", "x_dot[2]"]
CURRENTS = ["u[1]", "u[2]"]
# (41) and (42) with the case-2 gains, as in the paper's Table 1
CASE2_GAINS = {"alpha": 3.5, "Gamma_k[1]": 2.5, "Gamma_k[2]": 2.5, "Gamma_k[3]": 2.5,
               "Kp[1]": 3.5 * 3.5, "Kp[2]": 3.5 * 3.5}


@pytest.fixture(scope="module")
def pythonfmu_controller(tmp_path_factory):
    out = tmp_path_factory.mktemp("pythonfmu")
    env = {**os.environ, "PYTHONPATH": str(REPO / "python")}
    cmd = [sys.executable, "-m", "pythonfmu", "build", "-f", str(SCRIPT),
           str(REPO / "python" / "ajfmu"), "-d", str(out)]
    proc = subprocess.run(cmd, cwd=REPO, env=env, capture_output=True, text=True)
    assert proc.returncode == 0, f"pythonfmu build failed:\n{proc.stdout}\n{proc.stderr}"
    fmu = out / "PyAdaptiveJacobianController.fmu"
    assert fmu.is_file()
    return fmu


class Slave:
    """An FMU through fmpy's FMU2Slave, parameters set, in initialization mode."""

    def __init__(self, path, name, parameters=None):
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave

        md = read_model_description(str(path))
        self.variables = {v.name: v for v in md.modelVariables}
        self.unzipdir = extract(str(path))
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=self.unzipdir,
                             modelIdentifier=md.coSimulation.modelIdentifier,
                             instanceName=name)
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=0.0)
        for n, value in (parameters or {}).items():
            v = self.variables[n]
            if v.type == "Real":
                self.fmu.setReal([v.valueReference], [value])
            else:  # Integer (pythonfmu) or Enumeration (ours)
                self.fmu.setInteger([v.valueReference], [int(value)])
        self.fmu.enterInitializationMode()

    def vrs(self, names):
        return [self.variables[n].valueReference for n in names]

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()
        shutil.rmtree(self.unzipdir, ignore_errors=True)


def relative(a, b):
    return max(abs(x - y) / max(abs(x), 1.0) for x, y in zip(a, b))


def shadow_run(controller_fmu, plant_fmu, python_fmu, parameters):
    """Our controller closes the loop; the pythonfmu one gets the same inputs.
    Returns the largest relative difference of u and the largest |u|."""
    ours = Slave(controller_fmu, "ours", parameters)
    py = Slave(python_fmu, "python", parameters)
    plant = Slave(plant_fmu, "plant")
    cy, cu = ours.vrs(MEASUREMENTS), ours.vrs(CURRENTS)
    qy, qu = py.vrs(MEASUREMENTS), py.vrs(CURRENTS)
    pu, py_out = plant.vrs(CURRENTS), plant.vrs(MEASUREMENTS)
    plant.fmu.exitInitializationMode()
    y = plant.fmu.getReal(py_out)
    for s, vrs in ((ours, cy), (py, qy)):
        s.fmu.setReal(vrs, y)
        s.fmu.exitInitializationMode()
    worst = largest = 0.0
    for k in range(STEPS):
        t = k * H
        ours.fmu.setReal(cy, y)
        ours.fmu.doStep(t, H)
        u = ours.fmu.getReal(cu)
        py.fmu.setReal(qy, y)
        py.fmu.doStep(t, H)
        up = py.fmu.getReal(qu)
        worst = max(worst, relative(u, up))
        largest = max(largest, *map(abs, u))
        plant.fmu.setReal(pu, u)
        plant.fmu.doStep(t, H)
        y = plant.fmu.getReal(py_out)
    for s in (ours, py, plant):
        s.close()
    return worst, largest


def closed_loop(controller_path, plant_fmu):
    """u of each step of the loop closed by the given controller (case 1)."""
    c = Slave(controller_path, "controller")
    plant = Slave(plant_fmu, "plant")
    cy, cu = c.vrs(MEASUREMENTS), c.vrs(CURRENTS)
    pu, py = plant.vrs(CURRENTS), plant.vrs(MEASUREMENTS)
    plant.fmu.exitInitializationMode()
    y = plant.fmu.getReal(py)
    c.fmu.setReal(cy, y)
    c.fmu.exitInitializationMode()
    trace = []
    for k in range(STEPS):
        t = k * H
        c.fmu.setReal(cy, y)
        c.fmu.doStep(t, H)
        u = c.fmu.getReal(cu)
        trace.append(u)
        plant.fmu.setReal(pu, u)
        plant.fmu.doStep(t, H)
        y = plant.fmu.getReal(py)
    c.close()
    plant.close()
    return trace


def test_same_interface(controller_fmu, pythonfmu_controller):
    from fmpy import read_model_description

    def interface(path):
        md = read_model_description(str(path))
        return {(v.name, v.causality) for v in md.modelVariables
                if v.causality in ("input", "output")}

    assert interface(pythonfmu_controller) == interface(controller_fmu)


@pytest.mark.parametrize("law", [1, 2, 3], ids=["proposed", "41", "42"])
def test_same_u_on_the_same_inputs(controller_fmu, plant_fmu, pythonfmu_controller, law):
    parameters = {"law": law, **(CASE2_GAINS if law != 1 else {})}
    worst, largest = shadow_run(controller_fmu, plant_fmu, pythonfmu_controller, parameters)
    assert largest > 1.0  # the transient is not trivial
    assert worst <= TOLERANCE, f"law {law}: max |du|/max(|u|,1) = {worst:.2e}"


def test_same_u_in_closed_loop(controller_fmu, plant_fmu, pythonfmu_controller):
    ours = closed_loop(controller_fmu, plant_fmu)
    theirs = closed_loop(pythonfmu_controller, plant_fmu)
    worst = max(relative(a, b) for a, b in zip(ours, theirs))
    assert worst <= TOLERANCE, f"closed loop: max |du|/max(|u|,1) = {worst:.2e}"
