"""The studies of docs/reproduction.md run through the native runner (issue 10, item 6):
the runner's per-run keys `h` and `T`, its `windows` RMSEs and the metrics added for the
studies, against the fmpy driver (python/ajfmu/cosim.py) to 1e-12, and the study's
summary of a runner row against its summary of the fmpy run (same definitions).
"""

import csv
import io
import json
import math
import subprocess
from pathlib import Path

import numpy as np
import pytest

from ajfmu import cases, cosim, studies

REPO = Path(__file__).resolve().parents[2]
RUNNER = REPO / "target" / "release" / "ajfmu-run"
TOL = 1e-12


def run_spec(tmp_path, spec):
    assert RUNNER.is_file(), f"{RUNNER} is missing: build it with scripts/build-fmus"
    path = tmp_path / "spec.json"
    path.write_text(json.dumps(spec))
    p = subprocess.run([str(RUNNER), str(path)], capture_output=True, text=True, cwd=REPO)
    assert p.returncode == 0, p.stderr
    return list(csv.DictReader(io.StringIO(p.stdout)))


def close(a, b):
    return abs(a - b) <= TOL * max(abs(b), 1e-300)


def test_per_run_h_and_t_and_windows_equal_fmpy(tmp_path):
    """Runs of one spec with their own h (and one with its own T), laws (22) and (42),
    both cases: every study metric equals the fmpy driver's run with that h and T."""
    runs = [dict(law="proposed", case=1, h=5e-4, T=1.0), dict(law="42", case=2, h=2e-4, T=1.0),
            dict(law="41", case=2, h=1e-4, T=0.6)]
    spec = studies.sweep_spec(runs)
    for case, r in zip(spec["cases"], runs):
        if r["T"] != 1.0:
            case["T"] = r["T"]
    spec.update(T=1.0, windows=[[0.2, 0.6], [0.5, 1.0], [0.0, 0.3]])
    spec["controller"], spec["plant"] = str(cosim.CONTROLLER_FMU), str(cosim.PLANT_FMU)
    rows = run_spec(tmp_path, spec)
    assert [float(row["h"]) for row in rows] == [r["h"] for r in runs]
    for row, r in zip(rows, runs):
        fm = cosim.run_case(r["law"], r["case"], h=r["h"], t_end=r["T"])
        assert fm["diverged_at"] is None and row["diverged_at"] == ""
        assert len(fm["t"]) == round(r["T"] / 1e-3) + 1
        assert close(float(row["err_T"]), cosim.error_norm_at_end(fm)), r
        for a, b in spec["windows"]:  # (for T = 0.6 the window [0.5, 1] is [0.5, 0.6])
            want = cosim.rmse(fm, a, b)
            for i in (0, 1):
                got = float(row[f"rmse_x{i + 1}_{a:g}_{b:g}"])
                assert close(got, want[i]), (r, a, b, got, want[i])
        assert close(float(row["max_abs_u_sampled"]), float(np.max(np.abs(fm["u"]))))
        assert close(float(row["min_abs_det_J_hat_sampled"]), studies.min_det_jhat(fm))
        for i in (0, 1):
            assert close(float(row[f"phi_a_hat{i + 1}_T"]), fm["phi_a_hat"][-1][i])
        for i in (0, 1, 2):
            assert close(float(row[f"phi_k_hat{i + 1}_T"]), fm["phi_k_hat"][-1][i])
        # the sampled peak is a lower bound of the peak over every step
        assert float(row["max_abs_u_sampled"]) <= float(row["max_abs_u"])


@pytest.mark.slow
def test_summary_of_a_runner_row_equals_the_fmpy_summary(tmp_path, case1_fmu_controller_fmu_plant):
    """The 20 s canonical run of Table 1 through the studies' spec: summary_of_row (from
    the runner's CSV row) equals summary (from the fmpy run), field by field."""
    spec = studies.sweep_spec([dict(law="proposed", case=1, h=cases.H_CANONICAL)])
    spec["controller"], spec["plant"] = str(cosim.CONTROLLER_FMU), str(cosim.PLANT_FMU)
    (row,) = run_spec(tmp_path, spec)
    got = studies.summary_of_row(row)
    want = studies.summary(case1_fmu_controller_fmu_plant)
    assert set(got) == set(want)
    assert got["status"] == want["status"] == "converged"
    for key, w in want.items():
        if key in ("status", "wall_time_s") or w is None:
            assert key == "wall_time_s" or got[key] == w, key
            continue
        for a, b in zip(np.atleast_1d(got[key]), np.atleast_1d(w)):
            assert close(float(a), float(b)), (key, a, b)


def test_a_diverging_run_is_summarised_as_diverged(tmp_path):
    """(42) in case 1 diverges (docs/reproduction.md): the same refused step as fmpy."""
    spec = studies.sweep_spec([dict(law="42", case=1, h=cases.H_CANONICAL)])
    spec["controller"], spec["plant"] = str(cosim.CONTROLLER_FMU), str(cosim.PLANT_FMU)
    spec.update(T=2.0)
    (row,) = run_spec(tmp_path, spec)
    got = studies.summary_of_row(row)
    fm = cosim.run_case("42", 1, t_end=2.0)
    assert fm["diverged_at"] is not None
    assert got["status"] == "diverged" and got["diverged_at"] == fm["diverged_at"]
    assert got["rmse"] is None and got["phi_a_hat_end"] is None
    assert close(got["max_abs_u"], float(np.nanmax(np.abs(fm["u"]))))
    assert row["rmse_x1_1_20"] == "" and row["phi_k_hat1_T"] == ""


@pytest.mark.parametrize("entry, message", [
    ({"base": {"h": 1e-4}}, 'base: "h" is the master\'s'),
    ({"cases": [{"h": 3e-4}]}, "h: 0.0003 does not divide 0.02"),
    ({"cases": [{"h": -1e-4}]}, '"h" = -0.0001 must be a positive number'),
    ({"cases": [{"T": 0.0}]}, '"T" = 0.0 must be a positive number'),
    ({"windows": [[2.0, 1.0]]}, '"windows": [2.0,1.0] must be [a, b]'),
])
def test_bad_master_keys_are_refused(tmp_path, entry, message):
    spec = {"controller": str(cosim.CONTROLLER_FMU), "plant": str(cosim.PLANT_FMU),
            "h": 1e-4, "T": 0.02, **entry}
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(spec))
    p = subprocess.run([str(RUNNER), str(path)], capture_output=True, text=True)
    assert p.returncode != 0 and p.stdout == ""
    assert message in p.stderr, p.stderr
