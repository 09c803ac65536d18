"""Throughput of the native runner and of Dask sweeps (issue 10), for scripts/bench.

    PYTHONPATH=python .venv/bin/python bench/sweep_bench.py --out target/bench/sweep.json

1. `ajfmu-run --bench`: the paper's case 1 (20 s, h = 1e-4 s, both FMUs, Gauss-Seidel)
   as the runner runs it, against the controller alone and the plant alone replaying
   the same exchanged values with the same calls, round by round in one process
   (runner/src/bench.rs).
2. 1000 runs of 20 s at h = 1e-4 s (case 1 over a 40 x 25 grid of initial poses) through
   `scripts/sweep` on a LocalCluster (one worker per core), wall time from the command's
   start to its end (cluster start-up included); against the single-run throughput of
   the runner measured just before and just after on 20 runs of the same spec, in one
   process.
3. The same runs through the fmpy driver (python/ajfmu/cosim.py, the same coupling and
   settings), timed on a subset and extrapolated to 1000 runs on all cores assuming
   perfect scaling (which favours fmpy).
"""

import argparse
import csv
import io
import json
import os
import subprocess
import time
from pathlib import Path

import numpy as np

from ajfmu import cases, cosim

REPO = Path(__file__).resolve().parents[1]
RUNNER = REPO / "target" / "release" / "ajfmu-run"
SWEEP = REPO / "scripts" / "sweep"
THETA1 = np.linspace(1.45, 1.70, 40)
THETA2 = np.linspace(0.40, 0.65, 25)


def case1_spec(grid=None):
    csv_, psv = cases.start_values("proposed", 1)
    base = {f"controller.{k}": v for k, v in csv_.items()}
    base.update({f"plant.{k}": v for k, v in psv.items()})
    spec = {"controller": str(cosim.CONTROLLER_FMU), "plant": str(cosim.PLANT_FMU),
            "h": cases.H_CANONICAL, "T": cases.T_END, "coupling": "gauss-seidel",
            "base": base}
    if grid:
        spec["grid"] = grid
    return spec


def write(path, spec):
    path.write_text(json.dumps(spec, indent=1))
    return path


def serial(spec_path, ids):
    t = time.perf_counter()
    p = subprocess.run([str(RUNNER), str(spec_path), "--runs", ",".join(map(str, ids))],
                       capture_output=True, text=True, check=True)
    wall = time.perf_counter() - t
    rows = list(csv.DictReader(io.StringIO(p.stdout)))
    return wall / len(ids), [float(r["wall_s"]) for r in rows]


def fmpy_run(theta1, theta2):
    csv_, psv = cases.start_values("proposed", 1)
    psv.update({"theta0[1]": float(theta1), "theta0[2]": float(theta2)})
    t = time.perf_counter()
    ctrl = cosim.FMUController(cosim.CONTROLLER_FMU, csv_)
    plant = cosim.FMUPlant(cosim.PLANT_FMU, psv)
    try:
        r = cosim.simulate(ctrl, plant, h=cases.H_CANONICAL, t_end=cases.T_END,
                           circle=cases.circle_from(csv_))
    finally:
        ctrl.close()
        plant.close()
    return time.perf_counter() - t, cosim.rmse(r)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default=str(REPO / "target" / "bench" / "sweep.json"))
    ap.add_argument("--rounds", type=int, default=10)
    ap.add_argument("--fmpy-runs", type=int, default=4)
    a = ap.parse_args()
    bench_dir = Path(a.out).parent
    bench_dir.mkdir(parents=True, exist_ok=True)
    cores = os.cpu_count() or 1
    result = {"cores": cores}

    print("== ajfmu-run --bench (case 1)", flush=True)
    one = write(bench_dir / "sweep-case1.json", case1_spec())
    p = subprocess.run([str(RUNNER), str(one), "--bench", str(a.rounds)],
                       capture_output=True, text=True, check=True)
    result["overhead"] = json.loads(p.stdout)

    print("== 1000 runs through scripts/sweep (LocalCluster)", flush=True)
    grid = {"plant.theta0[1]": [float(x) for x in THETA1],
            "plant.theta0[2]": [float(x) for x in THETA2]}
    big = write(bench_dir / "sweep-1000.json", case1_spec(grid))
    sample = list(range(0, 1000, 50))
    before, before_runs = serial(big, sample)
    out = bench_dir / "sweep-1000.csv"
    out.unlink(missing_ok=True)
    t = time.perf_counter()
    subprocess.run([str(SWEEP), str(big), "--out", str(out), "--no-progress"], check=True)
    sweep_wall = time.perf_counter() - t
    after, after_runs = serial(big, sample)
    rows = list(csv.DictReader(out.open()))
    assert len(rows) == 1000 and len({r["run"] for r in rows}) == 1000
    result["sweep"] = {
        "runs": len(rows), "wall_s": sweep_wall,
        "diverged": sum(1 for r in rows if r["diverged_at"]),
        "single_before_s": before, "single_after_s": after,
        "single_runs_wall_s": before_runs + after_runs,
        "run_wall_s_in_sweep": [float(r["wall_s"]) for r in rows],
    }

    print("== fmpy subset", flush=True)
    times, ratios = [], []
    by_id = {int(r["run"]): r for r in rows}
    for i in np.linspace(0, 999, a.fmpy_runs).round().astype(int):
        i = int(i)
        th1, th2 = THETA1[i // len(THETA2)], THETA2[i % len(THETA2)]
        wall, rmse = fmpy_run(th1, th2)
        assert abs(rmse[0] - float(by_id[i]["rmse_x1"])) <= 1e-12 * rmse[0], (i, rmse)
        times.append(wall)
        _, native = serial(big, [i])
        ratios.append(wall / native[0])
    result["fmpy"] = {"runs": len(times), "run_s": times, "ratio_to_runner": ratios}
    result["load"] = open("/proc/loadavg").read().split()[:3]
    Path(a.out).write_text(json.dumps(result, indent=1))
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
