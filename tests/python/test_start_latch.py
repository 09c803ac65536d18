"""Issue 22: a generated controller (circle_center_source = start, the default) driven as
fmpy's simulate_ssp drives it, through fmpy's FMU2Slave with our logger: a first step
whose inputs are 0 (no arm inside the phi_k box measures theta = 0, x = 0) outputs u = 0
and says why once, through the master's logger (logEvents, status OK); the next step with
a real measurement latches the start and drives the arm; after fmi2Reset the instance does
the same again. The rule itself (tolerance, at most 10 held steps, the box off) is tested
in src/models/robot_controller_tests.rs."""

from fmpy import read_model_description

from conftest import REPO
from fmu_helpers import Recorder, open_fmu

FMU = str(REPO / "target" / "fmu" / "Puma3Controller.fmu")
MEASURED = [f"{n}[{i}]" for n in ("theta", "theta_dot", "x", "x_dot") for i in (1, 2, 3)]
U = ["u[1]", "u[2]", "u[3]"]


def test_zero_inputs_hold_u_at_zero_then_the_measurement_latches_the_start():
    md = read_model_description(FMU)
    start = {v.name: float(v.start) for v in md.modelVariables if v.name in MEASURED}
    log = Recorder()
    fmu, vr = open_fmu(FMU, "controller", logger=log)
    try:
        for attempt in range(2):  # the second after fmi2Reset
            if attempt:
                fmu.reset()
                fmu.setupExperiment(startTime=0.0)
                fmu.enterInitializationMode()
            fmu.exitInitializationMode()
            log.messages.clear()
            fmu.setReal([vr[n] for n in MEASURED], [0.0] * len(MEASURED))
            fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=1e-3)
            assert fmu.getReal([vr[n] for n in U]) == [0.0, 0.0, 0.0]
            held = [m for m in log.messages if "not yet a measurement" in m[2]]
            assert len(held) == 1, log.text()
            status, category, _ = held[0]
            assert (status, category) == (0, "logEvents")
            # The start values: the home pose and its tip, a measurement of the nominal arm
            # (the PUMA's gravity load needs a current at once).
            fmu.setReal([vr[n] for n in MEASURED], [start[n] for n in MEASURED])
            fmu.doStep(currentCommunicationPoint=1e-3, communicationStepSize=1e-3)
            assert any(u != 0.0 for u in fmu.getReal([vr[n] for n in U]))
            assert not [m for m in log.messages if m[0] != 0], log.text()
    finally:
        fmu.terminate()
        fmu.freeInstance()
