"""Cross-check files in the form fmi-standard.org asks of exporting tools, for each FMU:
`<Model>_in.csv` (its inputs over time, recorded from the paper's case 1 closed loop),
`<Model>_ref.csv` (the outputs an importer gets from those inputs) and `<Model>_ref.opt`
(start, stop, step), in docs/cross-check/<Model>/. Run by scripts/cross-check;
tests/python/test_cross_check.py replays each _in.csv through the FMU with fmpy's
simulate_fmu and compares with _ref.csv.

How they are made: the controller FMU drives the plant FMU (Gauss-Seidel, h = 1e-4 s, the
README's example) for STOP_TIME; at every communication point t_k the controller's inputs
(the plant's outputs at t_k) and the plant's input u (set before the plant steps from t_k)
are recorded. Each FMU is then run ALONE from its recorded inputs, as an importer does: in
initialization mode the inputs of row 0 are set; at each t_k = k h the inputs of row k are
set and the FMU steps to t_(k+1); the outputs at t_k (after initialization for k = 0) form
row k of _ref.csv."""
import argparse
import csv
from pathlib import Path

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

ROOT = Path(__file__).resolve().parents[2]
FMU_DIR = ROOT / "target" / "fmu"
OUT_DIR = ROOT / "docs" / "cross-check"
STEP = 1e-4
STOP_TIME = 0.1
MEASURED = ["theta[1]", "theta[2]", "theta_dot[1]", "theta_dot[2]",
            "x[1]", "x[2]", "x_dot[1]", "x_dot[2]"]
INPUTS = {"AdaptiveJacobianController": MEASURED, "NullController": MEASURED,
          "PlanarArmPlant": ["u[1]", "u[2]"]}


class Slave:
    def __init__(self, model, name):
        path = FMU_DIR / f"{model}.fmu"
        self.md = read_model_description(str(path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.outputs = [v.name for v in self.md.modelVariables if v.causality == "output"]
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=extract(str(path)),
                             modelIdentifier=model, instanceName=name)
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()

    def set(self, names, values):
        self.fmu.setReal([self.vr[n] for n in names], list(values))

    def get(self, names):
        return self.fmu.getReal([self.vr[n] for n in names])

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


def steps():
    return round(STOP_TIME / STEP)


def point(k):
    """The k-th communication point, computed as fmpy's simulate_fmu does (start + k h,
    not by accumulation), so a replay there steps through exactly the same times."""
    return 0.0 + k * STEP


def closed_loop_inputs():
    """{model: rows of input values at t_0..t_N} from the case 1 closed loop."""
    controller, plant = Slave("AdaptiveJacobianController", "c"), Slave("PlanarArmPlant", "p")
    plant.fmu.exitInitializationMode()
    measured = plant.get(MEASURED)
    controller.set(MEASURED, measured)
    controller.fmu.exitInitializationMode()
    rows_c, rows_p = [], []
    for k in range(steps()):
        t, h = point(k), point(k + 1) - point(k)
        measured = plant.get(MEASURED)
        controller.set(MEASURED, measured)
        controller.fmu.doStep(t, h)
        u = controller.get(["u[1]", "u[2]"])
        plant.set(["u[1]", "u[2]"], u)
        plant.fmu.doStep(t, h)
        rows_c.append(measured)
        rows_p.append(u)
    rows_c.append(plant.get(MEASURED))
    rows_p.append(rows_p[-1])  # u is held; the last row only closes the time range
    controller.close()
    plant.close()
    return {"AdaptiveJacobianController": rows_c, "NullController": rows_c,
            "PlanarArmPlant": rows_p}


def replay(model, inputs):
    """Rows of the FMU's outputs at t_0..t_N from its input rows."""
    s = Slave(model, model)
    names = INPUTS[model]
    s.set(names, inputs[0])
    s.fmu.exitInitializationMode()
    rows = [s.get(s.outputs)]
    for k in range(steps()):
        s.set(names, inputs[k])
        s.fmu.doStep(point(k), point(k + 1) - point(k))
        rows.append(s.get(s.outputs))
    outputs = s.outputs
    s.close()
    return outputs, rows


def write_csv(path, names, rows):
    with open(path, "w", newline="") as f:
        w = csv.writer(f, quoting=csv.QUOTE_NONNUMERIC, lineterminator="\n")
        w.writerow(["time"] + names)
        for k, row in enumerate(rows):
            w.writerow([point(k)] + [float(v) for v in row])


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=OUT_DIR)
    args = parser.parse_args(argv)
    from tqdm import tqdm

    # One unit per run of the FMUs: the closed loop, then each model's replay.
    bar = tqdm(total=1 + len(INPUTS), desc="cross-check", unit="run")
    inputs = closed_loop_inputs()
    bar.update()
    for model, rows in inputs.items():
        d = args.out / model
        d.mkdir(parents=True, exist_ok=True)
        write_csv(d / f"{model}_in.csv", INPUTS[model], rows)
        outputs, ref = replay(model, rows)
        write_csv(d / f"{model}_ref.csv", outputs, ref)
        (d / f"{model}_ref.opt").write_text(
            f"StartTime, 0.0\nStopTime, {STOP_TIME}\nStepSize, {STEP}\nRelTol, 1e-09\n")
        bar.update()
        tqdm.write(f"wrote {d}/{model}_{{in.csv,ref.csv,ref.opt}} ({len(rows)} rows)")
    bar.close()


if __name__ == "__main__":
    main()
