"""A small version of bench/sweep_bench.py (issue 18, item 5), so that the benchmark
scripts/bench runs on an idle machine keeps working: 8 runs of 50 ms of the paper's case 1
and of Puma3 through scripts/sweep, with two of its variants side by side. Every variant
must give the same rows as the first (the script asserts it) and as the runner alone
(checked here); no time is asserted (speed lives in benchmarks)."""

import csv
import json
import subprocess
import sys

import pytest

from conftest import REPO

pytestmark = [pytest.mark.serial, pytest.mark.slow]  # Dask clusters on every core; ~1 min


def test_small_sweep_bench_measures_both_pairs_for_every_variant(tmp_path):
    out = tmp_path / "sweep.json"
    subprocess.run([sys.executable, str(REPO / "bench" / "sweep_bench.py"), "--out", str(out),
                    "--grid", "4x2", "--t-end", "0.05", "--rounds", "1", "--fmpy-runs", "1",
                    "--cost-repeats", "1",
                    "--variants", "now,processes", "--arms", "Puma3"],
                   check=True, cwd=REPO, capture_output=True, text=True)
    result = json.loads(out.read_text())
    assert [e["variant"] for e in result["sweeps"]] == ["now", "processes"]
    assert all(e["runs"] == 8 for e in result["sweeps"])
    arm = result["arm_sweeps"]["Puma3"]
    assert [e["variant"] for e in arm] == ["now", "processes"]
    assert all(e["runs"] == 8 and e["diverged"] == 0 for e in arm)
    assert result["arms"]["Puma3"]["variant"] == "now"
    # the sweep's rows are the runner's own for the same spec (wall_s aside)
    for spec, rows in (("sweep-1000.json", "sweep-1000.csv"),
                       ("sweep-1000-Puma3.json", "sweep-1000-Puma3.csv")):
        assert json.loads((tmp_path / spec).read_text())["T"] == 0.05
        serial = subprocess.run([str(REPO / "target" / "release" / "ajfmu-run"),
                                 str(tmp_path / spec)],
                                check=True, capture_output=True, text=True).stdout
        drop = lambda r: {k: v for k, v in r.items() if k != "wall_s"}  # noqa: E731
        swept = {r["run"]: drop(r) for r in csv.DictReader(open(tmp_path / rows))}
        alone = {r["run"]: drop(r) for r in csv.DictReader(serial.splitlines())}
        assert swept == alone
    # the report renders the pairs' table
    sys.path.insert(0, str(REPO / "bench"))
    import report_sweep
    text = "\n".join(report_sweep.section(result))
    assert "### Generated pairs" in text and "| Puma3 | 2 | `processes` |" in text
