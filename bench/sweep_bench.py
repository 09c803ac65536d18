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
   process. Each of --variants (VARIANTS: the sweep as it is, and as it was before its
   batches went to runners kept alive on threads) is run --repeats times, interleaved,
   each between two serial measurements, so that their ratios are taken side by side.
3. The same runs through the fmpy driver (python/ajfmu/cosim.py, the same coupling and
   settings), timed on a subset and extrapolated to 1000 runs on all cores assuming
   perfect scaling (which favours fmpy).
4. (issue 18) 1000 runs of a generated pair, Puma3Controller.fmu and Puma3Plant.fmu (its
   default experiment, 20 s at the controller's default step; every parameter at its
   default, the circle centred on the start position, robot_loops' KT change; over a
   40 x 25 grid of circle phase and radius) through
   `scripts/sweep` with each of --variants side by side (interleaved as in 2), against
   the single-run throughput measured before and after on 20 runs. --arms '' skips it.

--grid AxB (default 40x25) and --t-end (default 20 s) shrink sections 2 and 4 (A x B
runs of t-end each): tests/python/test_sweep_bench.py runs a small version (--grid 4x2
--t-end 0.05) to keep this script working; the timings are taken on an idle machine by
scripts/bench with the defaults.
"""

import argparse
import csv
import io
import json
import os
import resource
import statistics
import subprocess
import time
from pathlib import Path

import numpy as np

from ajfmu import cases, cosim

REPO = Path(__file__).resolve().parents[1]
RUNNER = REPO / "target" / "release" / "ajfmu-run"
SWEEP = REPO / "scripts" / "sweep"
# The grids of sections 2 and 4 (40 x 25 = 1000 runs; --grid changes them) and the runs'
# length (--t-end).
SHAPE = {"a": 40, "b": 25, "t_end": None}


def theta_grid():
    return np.linspace(1.45, 1.70, SHAPE["a"]), np.linspace(0.40, 0.65, SHAPE["b"])


def n_runs():
    return SHAPE["a"] * SHAPE["b"]


def sample_ids():
    """The 20 runs (or all, for a small grid) of the serial throughput measurement."""
    return list(range(0, n_runs(), max(1, n_runs() // 20)))
# scripts/sweep's options per variant.
VARIANTS = {
    # as it is: LocalCluster threads, a runner kept alive per worker, guided batches
    "now": [],
    # the same with one runner process per batch (a process start and an unzip each)
    "runner-per-batch": ["--runner-per-batch"],
    # the same on worker processes
    "processes": ["--processes"],
    # as it was until this change: worker processes, batches of 50, a runner per batch
    "before": ["--processes", "--batch-size", "50", "--runner-per-batch"],
}


FMUS = {"controller": cosim.CONTROLLER_FMU, "plant": cosim.PLANT_FMU}  # --fmu-dir changes


def case1_spec(grid=None):
    csv_, psv = cases.start_values("proposed", 1)
    base = {f"controller.{k}": v for k, v in csv_.items()}
    base.update({f"plant.{k}": v for k, v in psv.items()})
    spec = {"controller": str(FMUS["controller"]), "plant": str(FMUS["plant"]),
            "h": cases.H_CANONICAL, "T": SHAPE["t_end"] or cases.T_END,
            "coupling": "gauss-seidel",
            "base": base}
    if grid:
        spec["grid"] = grid
    return spec


ARM_T_END = 20.0  # s: section 4's runs (issue 18, item 5: "1000 Puma3 runs (20 s ...)")


def arm_spec(name):
    """1000 runs of robot `name` (section 4 of the module doc)."""
    phases = np.linspace(0.0, 2 * np.pi, SHAPE["a"], endpoint=False)
    radii = np.linspace(0.02, 0.06, SHAPE["b"])
    from ajfmu import robot_loops
    from ajfmu.robots import ROBOTS

    robot = ROBOTS[name]
    # issue 22's defaults (the circle centred on the measured start, the default current
    # limit) with robot_loops' KT change, at the controller's default step; 20 s as issue
    # 18's item 5 asks (the default experiment's stop time is 60 s)
    _, _, h = robot_loops.default_experiment(robot.controller_fmu)
    base = {f"plant.{k}": v for k, v in robot_loops.kt_change(robot.n).items()}
    return {"controller": str(robot.controller_fmu), "plant": str(robot.plant_fmu),
            "h": h, "T": SHAPE["t_end"] or ARM_T_END, "base": base,
            "grid": {"controller.circle_phase": [float(x) for x in phases],
                     "controller.circle_radius": [float(x) for x in radii]}}


def write(path, spec):
    path.write_text(json.dumps(spec, indent=1))
    return path


def children_cpu_s():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def serial(spec_path, ids):
    """(wall s per run, CPU s per run, each run's own wall_s) of the runner on `ids`."""
    cpu, t = children_cpu_s(), time.perf_counter()
    p = subprocess.run([str(RUNNER), str(spec_path), "--runs", ",".join(map(str, ids))],
                       capture_output=True, text=True, check=True)
    wall = time.perf_counter() - t
    cpu = children_cpu_s() - cpu
    rows = list(csv.DictReader(io.StringIO(p.stdout)))
    return wall / len(ids), cpu / len(ids), [float(r["wall_s"]) for r in rows]


def load():
    return open("/proc/loadavg").read().split()[:3]


def timed_sweep(spec_path, out, options):
    """(wall s, CPU s of the whole process tree) of scripts/sweep, start-up included."""
    out.unlink(missing_ok=True)
    cpu, t = children_cpu_s(), time.perf_counter()
    subprocess.run([str(SWEEP), str(spec_path), "--out", str(out), "--no-progress",
                    *options], check=True)
    return time.perf_counter() - t, children_cpu_s() - cpu


def fmpy_run(theta1, theta2):
    csv_, psv = cases.start_values("proposed", 1)
    psv.update({"theta0[1]": float(theta1), "theta0[2]": float(theta2)})
    t = time.perf_counter()
    ctrl = cosim.FMUController(FMUS["controller"], csv_)
    plant = cosim.FMUPlant(FMUS["plant"], psv)
    try:
        r = cosim.simulate(ctrl, plant, h=cases.H_CANONICAL, t_end=SHAPE["t_end"] or cases.T_END,
                           circle=cases.circle_from(csv_))
    finally:
        ctrl.close()
        plant.close()
    return time.perf_counter() - t, cosim.rmse(r)


def arm_sweeps(arms, bench_dir, variants, cores, repeats=1):
    """Section 4: {name: the sweep of its 1000 runs with variants[0] (the median of its
    repeats), as the paper's entries}, and {name: every sweep, each variant side by side,
    interleaved as in section 2}."""
    out, every = {}, {}
    for name in arms:
        spec = write(bench_dir / f"sweep-1000-{name}.json", arm_spec(name))
        csv_out = bench_dir / f"sweep-1000-{name}.csv"
        sample = sample_ids()
        after, reference, entries = serial(spec, sample), None, []
        for repeat in range(repeats):
            for variant in variants[repeat % len(variants):] + variants[:repeat % len(variants)]:
                print(f"== {n_runs()} {name} runs through scripts/sweep ({variant} #{repeat})",
                      flush=True)
                before, load_before = after, load()
                wall, cpu = timed_sweep(spec, csv_out, VARIANTS[variant])
                load_after = load()
                after = serial(spec, sample)
                rows = list(csv.DictReader(csv_out.open()))
                assert len(rows) == n_runs() and len({r["run"] for r in rows}) == n_runs()
                by_run = {r["run"]: {k: v for k, v in r.items() if k != "wall_s"} for r in rows}
                reference = reference or by_run
                assert by_run == reference, f"{name}, {variant}: other results than the first"
                single = (before[0] + after[0]) / 2
                e = {"variant": variant, "repeat": repeat, "runs": len(rows), "wall_s": wall,
                     "cpu_s": cpu, "diverged": sum(1 for r in rows if r["diverged_at"]),
                     "single_before_s": before[0], "single_after_s": after[0],
                     "efficiency": len(rows) * single / (cores * wall),
                     "load_before": load_before, "load_after": load_after}
                entries.append(e)
                print(f"   {name} {variant} #{repeat}: {wall:.1f} s, "
                      f"{100 * e['efficiency']:.0f} % of {cores} x single run "
                      f"({single * 1e3:.0f} ms), {e['diverged']} diverged", flush=True)
        first = sorted((e for e in entries if e["variant"] == variants[0]),
                       key=lambda e: e["efficiency"])
        out[name] = first[(len(first) - 1) // 2]
        every[name] = entries
    return out, every


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default=str(REPO / "target" / "bench" / "sweep.json"))
    ap.add_argument("--rounds", type=int, default=10)
    ap.add_argument("--fmpy-runs", type=int, default=4)
    ap.add_argument("--variants", default="now,before",
                    help=f"comma-separated, the first is the one reported: {', '.join(VARIANTS)}")
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--fmu-dir", default=None,
                    help="the two FMUs from here (a copy, while a build rewrites target/fmu)")
    ap.add_argument("--arms", default="Puma3",
                    help="comma-separated generated pairs for section 4 ('' for none)")
    ap.add_argument("--arms-only", action="store_true", help="section 4 only")
    ap.add_argument("--grid", default="40x25",
                    help="AxB: the runs of sections 2 and 4 (default 40x25 = 1000)")
    ap.add_argument("--t-end", type=float, default=None,
                    help="length of those runs, s (default: 20 s)")
    ap.add_argument("--cost-repeats", type=int, default=3,
                    help="repeats of the sweep's own cost (1 ms runs), at least --repeats")
    a = ap.parse_args(argv)
    SHAPE["a"], SHAPE["b"] = (int(v) for v in a.grid.split("x"))
    SHAPE["t_end"] = a.t_end
    if a.fmu_dir:
        FMUS.update({k: Path(a.fmu_dir).resolve() / v.name for k, v in FMUS.items()})
    bench_dir = Path(a.out).parent
    bench_dir.mkdir(parents=True, exist_ok=True)
    cores = os.cpu_count() or 1
    result = {"cores": cores}
    variants = a.variants.split(",")
    arms = [n for n in a.arms.split(",") if n]
    if a.arms_only:
        result["arms"], result["arm_sweeps"] = arm_sweeps(arms, bench_dir, variants, cores,
                                                          a.repeats)
        Path(a.out).write_text(json.dumps(result, indent=1))
        print(f"wrote {a.out}")
        return

    print("== ajfmu-run --bench (case 1)", flush=True)
    one = write(bench_dir / "sweep-case1.json", case1_spec())
    p = subprocess.run([str(RUNNER), str(one), "--bench", str(a.rounds)],
                       capture_output=True, text=True, check=True)
    result["overhead"] = json.loads(p.stdout)

    print(f"== {n_runs()} runs through scripts/sweep (LocalCluster)", flush=True)
    theta1, theta2 = theta_grid()
    grid = {"plant.theta0[1]": [float(x) for x in theta1],
            "plant.theta0[2]": [float(x) for x in theta2]}
    big = write(bench_dir / "sweep-1000.json", case1_spec(grid))
    sample = sample_ids()
    out = bench_dir / "sweep-1000.csv"
    sweeps, reference = [], None
    after = serial(big, sample)
    for repeat in range(a.repeats):
        # rotated per repeat, so that no variant always follows the same one
        for name in variants[repeat % len(variants):] + variants[:repeat % len(variants)]:
            before, load_before = after, load()
            wall, cpu = timed_sweep(big, out, VARIANTS[name])
            load_after = load()
            after = serial(big, sample)
            rows = list(csv.DictReader(out.open()))
            assert len(rows) == n_runs() and len({r["run"] for r in rows}) == n_runs()
            by_run = {r["run"]: {k: v for k, v in r.items() if k != "wall_s"} for r in rows}
            reference = reference or by_run
            assert by_run == reference, f"{name}: other results than the first sweep's"
            single = (before[0] + after[0]) / 2
            entry = {
                "variant": name, "options": VARIANTS[name], "repeat": repeat,
                "runs": len(rows), "wall_s": wall, "cpu_s": cpu,
                "diverged": sum(1 for r in rows if r["diverged_at"]),
                "single_before_s": before[0], "single_after_s": after[0],
                "single_cpu_s": (before[1] + after[1]) / 2,
                "single_runs_wall_s": before[2] + after[2],
                "run_wall_s_in_sweep": [float(r["wall_s"]) for r in rows],
                "efficiency": len(rows) * single / (cores * wall),
                # the same against the serial runs' own wall_s (without the serial
                # runner's start and unzip, which `single` spreads over its 20 runs)
                "efficiency_runs_only":
                    len(rows) * statistics.median(before[2] + after[2]) / (cores * wall),
                "load_before": load_before, "load_after": load_after,
            }
            sweeps.append(entry)
            # kept as they come: a long run stopped midway still has its sweeps
            Path(a.out).write_text(json.dumps({**result, "sweeps": sweeps}, indent=1))
            print(f"   {name} #{repeat}: {wall:.1f} s, {100 * entry['efficiency']:.0f} % of "
                  f"{cores} x single run ({single * 1e3:.0f} ms), CPU {cpu:.1f} s, "
                  f"load {' '.join(load_after)}", flush=True)
    result["sweeps"] = sweeps
    main_runs = sorted((e for e in sweeps if e["variant"] == variants[0]),
                       key=lambda e: e["efficiency"])
    result["sweep"] = main_runs[(len(main_runs) - 1) // 2]  # the median (lower) of variant 1
    rows = list(csv.DictReader(out.open()))  # the last sweep's rows, for the fmpy check

    print("== the sweep's own cost: 1000 runs of 1 ms", flush=True)
    # 10 steps a run (about 0.1 ms): wall and CPU time are the sweep's overhead (Python,
    # Dask, runner starts and unzips, scheduling), which the load inflates less than runs.
    tiny = write(bench_dir / "sweep-1000-1ms.json", {**case1_spec(grid), "T": 1e-3})
    tiny_out = bench_dir / "sweep-1000-1ms.csv"
    costs = []
    for repeat in range(max(a.cost_repeats, a.repeats)):
        for name in variants:
            wall, cpu = timed_sweep(tiny, tiny_out, VARIANTS[name])
            costs.append({"variant": name, "repeat": repeat, "wall_s": wall, "cpu_s": cpu,
                          "load": load()})
            print(f"   {name} #{repeat}: {wall:.2f} s, CPU {cpu:.2f} s", flush=True)
    result["sweep_cost"] = costs
    Path(a.out).write_text(json.dumps({**result, "sweeps": sweeps}, indent=1))

    print("== fmpy subset", flush=True)
    times, ratios = [], []
    by_id = {int(r["run"]): r for r in rows}
    for i in np.linspace(0, n_runs() - 1, a.fmpy_runs).round().astype(int):
        i = int(i)
        th1, th2 = theta1[i // len(theta2)], theta2[i % len(theta2)]
        wall, rmse = fmpy_run(th1, th2)
        assert abs(rmse[0] - float(by_id[i]["rmse_x1"])) <= 1e-12 * rmse[0], (i, rmse)
        times.append(wall)
        _, _, native = serial(big, [i])
        ratios.append(wall / native[0])
    result["fmpy"] = {"runs": len(times), "run_s": times, "ratio_to_runner": ratios}
    result["arms"], result["arm_sweeps"] = arm_sweeps(arms, bench_dir, variants, cores,
                                                      a.repeats)
    result["load"] = load()
    Path(a.out).write_text(json.dumps(result, indent=1))
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
