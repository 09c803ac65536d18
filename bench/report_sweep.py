"""The sweep section of BENCHMARKS.md (issue 10), from target/bench/sweep.json
(bench/sweep_bench.py); called by bench/report.py."""

import json
import math
import statistics
from pathlib import Path

# issue 10
MAX_SWEEP_WALL_S = 60.0
MIN_SCALING = 0.85


def load(target):
    path = Path(target) / "bench" / "sweep.json"
    return json.loads(path.read_text()) if path.is_file() else None


def _numbers(s):
    o = s["overhead"]
    rounds = o["rounds"]
    ratio = statistics.median(r["run_s"] / (r["controller_s"] + r["plant_s"]) for r in rounds)
    run_s = statistics.median(r["run_s"] for r in rounds)
    ctrl_s = statistics.median(r["controller_s"] for r in rounds)
    plant_s = statistics.median(r["plant_s"] for r in rounds)
    sw = s["sweep"]
    single = (sw["single_before_s"] + sw["single_after_s"]) / 2
    ideal = s["cores"] / single  # runs per second
    achieved = sw["runs"] / sw["wall_s"]
    fm = s["fmpy"]
    fm_run = statistics.mean(fm["run_s"])
    busy = sum(sw["run_wall_s_in_sweep"]) / (s["cores"] * sw["wall_s"])
    slowdown = statistics.median(sw["run_wall_s_in_sweep"]) / statistics.median(
        sw["single_runs_wall_s"])
    return dict(busy=busy, slowdown=slowdown, ratio=ratio, run_s=run_s, ctrl_s=ctrl_s, plant_s=plant_s, steps=o["steps"],
                rounds=len(rounds), single=single, ideal=ideal, achieved=achieved,
                scaling=achieved / ideal, fm_run=fm_run,
                fm_1000=sw["runs"] * fm_run / s["cores"],
                fm_ratio=statistics.median(fm["ratio_to_runner"]))


def _verdict(ok):
    return "**met**" if ok else "**missed**"


def verdict_rows(s):
    n = _numbers(s)
    sw = s["sweep"]
    ok_wall = sw["wall_s"] <= MAX_SWEEP_WALL_S
    ok_scale = n["scaling"] >= MIN_SCALING
    return [
        f"| Issue 10: 1000 runs of 20 s (h = 1e-4 s) through `scripts/sweep` (LocalCluster, "
        f"{s['cores']} workers) ≤ {MAX_SWEEP_WALL_S:.0f} s wall | {sw['wall_s']:.1f} s | "
        f"{_verdict(ok_wall)}"
        + ("" if ok_wall else f" by {sw['wall_s'] / MAX_SWEEP_WALL_S:.2f}x (§6)") + " |",
        f"| Issue 10: the same sweep ≥ {100 * MIN_SCALING:.0f} % of cores x single-run "
        f"throughput | {100 * n['scaling']:.0f} % ({n['achieved']:.1f} runs/s against "
        f"{s['cores']} x {1 / n['single']:.1f}) | {_verdict(ok_scale)} |",
    ]


def section(s):
    n = _numbers(s)
    sw, fm = s["sweep"], s["fmpy"]
    per = lambda x: x / n["steps"] * 1e9  # noqa: E731 - ns per step
    w = []
    w.append("## 6. The native runner and Dask sweeps (issue 10, `bench/sweep_bench.py`)")
    w.append("")
    w.append("**The machine was shared** with other developers' builds and tests while this "
             f"ran (load average {' '.join(s['load'])} at the end, on {s['cores']} cores): "
             "absolute times are inflated by an unknown factor that changes during the "
             "run, so the verdicts are taken from quantities measured side by side. "
             "The 60 s target is an absolute time and is the most exposed to this.")
    w.append("")
    w.append("### The runner's own cost per step")
    w.append("")
    w.append(f"`ajfmu-run SPEC --bench {n['rounds']}` (runner/src/bench.rs): the paper's "
             "case 1 (20 s, h = 1e-4 s, Gauss-Seidel, the case-1 start values of "
             "python/ajfmu/cases.py), then per round, side by side in one process: the "
             "whole run as the runner does it; the controller alone replaying the plant "
             "outputs recorded from that run (set 8, fmi2DoStep, get u and ϕ̂k: the calls "
             "the runner makes); the plant alone replaying the recorded u (set 2, "
             "fmi2DoStep, get 8). Medians over the rounds:")
    w.append("")
    w.append("| | per run | per step |")
    w.append("|---|---|---|")
    w.append(f"| the runner, whole run | {n['run_s'] * 1e3:.1f} ms | {per(n['run_s']):.0f} ns |")
    w.append(f"| controller FMU alone | {n['ctrl_s'] * 1e3:.1f} ms | "
             f"{per(n['ctrl_s']):.0f} ns |")
    w.append(f"| plant FMU alone | {n['plant_s'] * 1e3:.1f} ms | {per(n['plant_s']):.0f} ns |")
    w.append(f"| **ratio run / (controller + plant)**, median per round | "
             f"**{n['ratio']:.2f}x** | master overhead "
             f"{per(n['run_s'] - n['ctrl_s'] - n['plant_s']):.0f} ns per step |")
    w.append("")
    w.append("The master's share is the coupling copies, the metrics, the extra get of e "
             "at the 1 ms samples and the `fmi` crate's call wrappers; a 20 s run costs "
             f"about {n['run_s'] * 1e3:.0f} ms here, against about 1.3 s through fmpy "
             "(issue 10) and the fmpy subset below.")
    w.append("")
    w.append("### 1000 runs on a LocalCluster")
    w.append("")
    w.append(f"`scripts/sweep target/bench/sweep-1000.json` (case 1 over a 40 x 25 grid of "
             f"θ(0): θ1 in [1.45, 1.70], θ2 in [0.40, 0.65] rad; {sw['diverged']} of the "
             f"{sw['runs']} runs diverged), timed from the command's start to its end "
             "(Python start, LocalCluster start-up and shut-down included). The single-run "
             "throughput is the runner's in one process on 20 runs of the same spec (every "
             "50th), measured just before and just after the sweep and averaged. "
             f"The sweep as `scripts/sweep` runs it by default (variant `{sw['variant']}`: "
             "LocalCluster workers on threads, a runner kept alive per worker, guided "
             "batches); where several repeats ran, the median one:")
    w.append("")
    w.append("| | value |")
    w.append("|---|---|")
    w.append(f"| sweep wall time, 1000 runs | {sw['wall_s']:.1f} s "
             f"({n['achieved']:.1f} runs/s) |")
    w.append(f"| single run, serial runner (before / after) | {sw['single_before_s'] * 1e3:.0f}"
             f" ms / {sw['single_after_s'] * 1e3:.0f} ms |")
    w.append(f"| cores x single-run throughput | {s['cores']} x {1 / n['single']:.2f} = "
             f"{n['ideal']:.1f} runs/s |")
    w.append(f"| **achieved / (cores x single run)** | **{100 * n['scaling']:.0f} %** |")
    w.append(f"| median wall_s of a run inside the sweep / of a serial run | "
             f"{statistics.median(sw['run_wall_s_in_sweep']) * 1e3:.0f} ms / "
             f"{statistics.median(sw['single_runs_wall_s']) * 1e3:.0f} ms "
             f"= {n['slowdown']:.2f}x |")
    w.append(f"| time the workers spent inside runs / ({s['cores']} x sweep wall) | "
             f"{100 * n['busy']:.0f} % |")
    w.append(f"| CPU time of the whole sweep (every process) / 1000 x a serial run's | "
             f"{sw['cpu_s']:.1f} s / {sw['runs'] * sw['single_cpu_s']:.1f} s = "
             f"{sw['cpu_s'] / (sw['runs'] * sw['single_cpu_s']):.2f}x |")
    w.append(f"| load average before / after the sweep | {' '.join(sw['load_before'])} / "
             f"{' '.join(sw['load_after'])} |")
    w.append("")
    w.append("The two rows after the verdict split a shortfall: the second is what Dask and "
             "the batching leave idle (scheduling, the start-up within the wall time, "
             "the end of the sweep); the first is how much slower each run went while both "
             "cores were in use than when one process ran alone, which on a machine shared "
             "with other processes (load average above) is mostly those processes "
             "competing for the cores: a run shares nothing with another run but the "
             "machine. The CPU row is the sweep's own overhead (Python, Dask, the runner's "
             "start-ups) against the runs alone; less exposed to the load than wall times, "
             "not immune to it (a run's CPU time also grows when the cores are shared).")
    w.append("")
    sweeps = s.get("sweeps", [sw])
    if len(sweeps) > 1:
        w.append("#### The variants side by side")
        w.append("")
        w.append("Each sweep between two serial measurements, in the order run "
                 "(bench/sweep_bench.py --variants, VARIANTS): `now` is the default; "
                 "`before` is the sweep as it was before (worker processes, batches of 50, "
                 "a runner process per batch).")
        w.append("")
        w.append("| # | variant | options of scripts/sweep | wall | single run | "
                 "achieved / (cores x single) | the same against the serial runs' own "
                 "wall_s | busy | CPU / serial CPU | load after |")
        w.append("|---|---|---|---|---|---|---|---|---|---|")
        for i, e in enumerate(sweeps):
            single = (e["single_before_s"] + e["single_after_s"]) / 2
            busy = sum(e["run_wall_s_in_sweep"]) / (s["cores"] * e["wall_s"])
            opts = " ".join(e["options"]) or "(none)"
            w.append(f"| {i + 1} | `{e['variant']}` | `{opts}` | {e['wall_s']:.1f} s | "
                     f"{single * 1e3:.0f} ms | {100 * e['efficiency']:.0f} % | "
                     f"{100 * e.get('efficiency_runs_only', math.nan):.0f} % | "
                     f"{100 * busy:.0f} % | {e['cpu_s'] / (e['runs'] * e['single_cpu_s']):.2f}x"
                     f" | {' '.join(e['load_after'])} |")
        w.append("")
        by = {}
        for e in sweeps:
            by.setdefault(e["variant"], []).append(e["efficiency"])
        w.append("Median per variant: " + "; ".join(
            f"`{v}` {100 * statistics.median(x):.0f} % ({len(x)} sweeps)"
            for v, x in by.items()) + ".")
        w.append("")
    costs = s.get("sweep_cost")
    if costs:
        w.append("#### The sweep's own cost")
        w.append("")
        w.append("The same 1000 runs with T = 1 ms (10 steps, about 0.1 ms a run), so that "
                 "the sweep's wall and CPU time are its overhead: Python and Dask start-up, "
                 "the runner's starts and unzips, scheduling. Medians over "
                 f"{len(costs) // len({c['variant'] for c in costs})} interleaved repeats:")
        w.append("")
        w.append("| variant | wall | CPU (every process) |")
        w.append("|---|---|---|")
        for v in dict.fromkeys(c["variant"] for c in costs):
            cs = [c for c in costs if c["variant"] == v]
            w.append(f"| `{v}` | {statistics.median(c['wall_s'] for c in cs):.2f} s | "
                     f"{statistics.median(c['cpu_s'] for c in cs):.2f} s |")
        w.append("")
    w.append("### The same through fmpy")
    w.append("")
    w.append(f"{fm['runs']} runs of the same grid through the fmpy driver "
             "(python/ajfmu/cosim.py: same FMUs, coupling and settings; its RMSE checked "
             "equal to the sweep's row to 1e-12), each timed next to the runner on the same "
             f"run: {n['fm_run']:.2f} s per run, **{n['fm_ratio']:.0f}x** the runner's time "
             "for the same run (median). Extrapolated, not measured: 1000 runs on "
             f"{s['cores']} cores with perfect scaling would take about "
             f"{n['fm_1000']:.0f} s, against {sw['wall_s']:.1f} s through the runner on Dask.")
    w.append("")
    arm_sweeps = s.get("arm_sweeps") or {}
    if arm_sweeps:
        # issue 18, item 5: the generated pairs, each variant side by side
        w.append("### Generated pairs")
        w.append("")
        w.append("1000 runs of each generated pair (bench/sweep_bench.py section 4: 20 s at "
                 "the controller's default step, a 40 x 25 grid of circle phase and radius), "
                 "each sweep between two serial measurements, the variants interleaved:")
        w.append("")
        w.append("| pair | # | variant | wall | single run | achieved / (cores x single) | "
                 "diverged | load after |")
        w.append("|---|---|---|---|---|---|---|---|")
        for name, entries in arm_sweeps.items():
            for i, e in enumerate(entries):
                single = (e["single_before_s"] + e["single_after_s"]) / 2
                w.append(f"| {name} | {i + 1} | `{e['variant']}` | {e['wall_s']:.1f} s | "
                         f"{single * 1e3:.0f} ms | {100 * e['efficiency']:.0f} % | "
                         f"{e['diverged']} | {' '.join(e['load_after'])} |")
        w.append("")
    return w
