"""The cross-check files (docs/cross-check/<Model>/, written by scripts/cross-check) replay:
fmpy's simulate_fmu, given <Model>_in.csv as its input signals and the start, stop and step
of <Model>_ref.opt, gets <Model>_ref.csv from the FMU, as the fmi-standard.org cross-check
asks of an importer. The reference was written by stepping the FMU directly through
FMU2Slave; simulate_fmu takes its own path (input interpolation, its own loop and
recorder), so agreement says the files are consistent with the FMU and with each other. The
agreement is exact (every bit; the .csv files hold each double's shortest round-trip decimal)."""
import csv
import pathlib

import numpy as np
import pytest
from fmpy import simulate_fmu

ROOT = pathlib.Path(__file__).resolve().parents[2]
MODELS = ["AdaptiveJacobianController", "PlanarArmPlant", "NullController"]


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f, quoting=csv.QUOTE_NONNUMERIC))
    names, values = rows[0], np.array(rows[1:], dtype=float)
    return np.array([tuple(r) for r in values], dtype=[(n, float) for n in names])


def read_opt(path):
    opts = {}
    for line in path.read_text().splitlines():
        key, value = line.split(",")
        opts[key.strip()] = float(value)
    return opts


@pytest.mark.parametrize("model", MODELS)
def test_replay_of_in_csv_gives_ref_csv(model):
    d = ROOT / "docs" / "cross-check" / model
    inputs = read_csv(d / f"{model}_in.csv")
    ref = read_csv(d / f"{model}_ref.csv")
    opt = read_opt(d / f"{model}_ref.opt")
    assert opt["StartTime"] == inputs["time"][0] == ref["time"][0]
    assert np.isclose(opt["StopTime"], inputs["time"][-1]) and len(ref) == len(inputs) > 100
    outputs = [n for n in ref.dtype.names if n != "time"]
    result = simulate_fmu(str(ROOT / "target" / "fmu" / f"{model}.fmu"),
                          start_time=opt["StartTime"], stop_time=opt["StopTime"],
                          step_size=opt["StepSize"], output_interval=opt["StepSize"],
                          input=inputs, output=outputs)
    assert len(result) == len(ref)
    np.testing.assert_array_equal(result["time"], ref["time"])
    moving = 0
    for name in outputs:
        # bit for bit: the refactor of issue 17 must not move the paper FMUs by one bit
        # (tests/paper_bits.rs guards the closed loops the same way)
        np.testing.assert_array_equal(result[name], ref[name], err_msg=f"{model}.{name}")
        moving += np.ptp(ref[name]) > 0
    if model != "NullController":
        assert moving >= 4, "the reference hardly moves: a replay would prove little"
