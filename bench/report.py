"""Writes BENCHMARKS.md from the results of one scripts/bench run (issue 5).

Inputs (all under target/, written by scripts/bench in the same run):
  criterion/step/<id>/new/sample.json   cargo bench --bench fmu_step (in process)
  bench/ab.json                         step_profile ab (in process, interleaved)
  bench/fmpy.json                       bench/fmpy_bench.py (fmpy loops, paper case)
  bench/callgrind.<fmu>.txt             callgrind_annotate --inclusive=yes of step_profile
  bench/machine.json                    machine, versions, load, command
  bench/sweep.json                      bench/sweep_bench.py (runner, Dask sweep; issue 10)

    .venv/bin/python bench/report.py > BENCHMARKS.md
"""

import json
import re
import statistics
import sys
from pathlib import Path

import report_sweep

REPO = Path(__file__).resolve().parents[1]
TARGET = REPO / "target"

# issue 5
MAX_RATIO_TO_FLOOR = 3.0
MAX_STEP_NS = 300.0
MIN_SPEEDUP_OVER_PYTHONFMU = 100.0
MAX_CASE_RATIO = 1.2

# (FMU name, label) of the generated robot controllers benchmarked (issue 12).
ROBOTS = {"Planar2R": "generated controller, paper's 2R (n = 2; set 8, step, get 2)",
          "Puma3": "generated controller, PUMA 560 3 joints (n = 3; set 12, step, get 3)",
          "Scara3": "generated controller, SCARA 3 axes (n = 3; set 12, step, get 3)"}
MAX_ROBOT3_STEP_NS = 1000.0  # issue 12: the 3-DOF controller step at most 1 µs
MAX_FMI3_RATIO = 1.1  # issue 21: the FMI 3 controller step at most 1.1x the FMI 2 one

LAWS = [("controller_proposed", "controller, proposed law (22)"),
        ("controller_41", "controller, law (41)"),
        ("controller_42", "controller, law (42)")]


def stats(values):
    v = sorted(values)
    if len(v) >= 2:
        q1, _, q3 = statistics.quantiles(v, n=4)
    else:
        q1 = q3 = v[0]
    return {"median": statistics.median(v), "q1": q1, "q3": q3, "min": v[0], "max": v[-1],
            "n": len(v)}


def criterion(name):
    path = TARGET / "criterion" / "step" / name / "new" / "sample.json"
    if not path.is_file():
        return None
    s = json.loads(path.read_text())
    return stats([t / i for t, i in zip(s["times"], s["iters"])])


def ns(x):
    if abs(x) >= 10_000:
        return f"{x / 1000:,.1f} µs"
    if abs(x) >= 1000:
        return f"{x / 1000:.2f} µs"
    return f"{x:.0f} ns"


def spread(s, fmt=ns):
    return f"{fmt(s['q1'])} – {fmt(s['q3'])}", f"{fmt(s['min'])} – {fmt(s['max'])}"


def ratio(x):
    return f"{x:.2f}x" if x < 10 else f"{x:.0f}x"


def verdict(ok):
    return "**met**" if ok else "**missed**"


def callgrind(which, steps):
    """[(function, Ir per step, % of the step)] from callgrind_annotate --inclusive."""
    path = TARGET / "bench" / f"callgrind.{which}.txt"
    if not path.is_file():
        return None, None
    rows, total = {}, None
    for line in path.read_text().splitlines():
        m = re.match(r"^\s*([\d,]+) \(\s*([\d.]+)%\)\s+(.*)$", line)
        if not m:
            continue
        ir = int(m.group(1).replace(",", ""))
        where = re.sub(r" \[[^\]]*\]$", "", m.group(3))
        if where == "PROGRAM TOTALS":
            total = ir
            continue
        fm = re.match(r"^(.*?):(?!:)(.*)$", where)
        function = fm.group(2) if fm else where
        function = re.sub(r" \([\d,]+x\)$", "", function)
        if (function.startswith("<counts for") or function == "events annotated"
                or "std::time::Instant" in function or " " in function.split("(")[0]):
            continue
        if float(m.group(2)) >= 99.99 or "step_profile" in function or function in (
                "main", "(below main)") or function.startswith("0x") or "lang_start" in function:
            continue
        if function.endswith("abi::guarded"):
            continue  # catch_unwind wrapper around each of the three calls
        function = (function.replace("adaptive_jacobian_fmu::", "")
                    .replace("<models::controller::Controller as fmi2::model::Model>",
                             "Controller as Model")
                    .replace("<models::plant::Plant as fmi2::model::Model>", "Plant as Model"))
        rows[function] = max(rows.get(function, 0), ir)
    if total is None:
        return None, None
    top = sorted(rows.items(), key=lambda kv: -kv[1])[:14]
    return total / steps, [(f, ir / steps, 100.0 * ir / total) for f, ir in top]


def perf_pythonfmu():
    """(kernel share %, page faults under CPython's frame-stack allocator?) or None."""
    path = TARGET / "bench" / "perf.pythonfmu.txt"
    if not path.is_file():
        return None
    text = path.read_text()
    m = re.search(r"^\s+([\d.]+)%\s+\[kernel\.kallsyms\]", text, re.M)
    if not m:
        return None
    return float(m.group(1)), "_PyThreadState_BumpFramePointerSlow" in text


def main():
    machine = json.loads((TARGET / "bench" / "machine.json").read_text())
    ab_path = TARGET / "bench" / "ab.json"
    ab = json.loads(ab_path.read_text()) if ab_path.is_file() else None
    fm_path = TARGET / "bench" / "fmpy.json"
    fm = json.loads(fm_path.read_text()) if fm_path.is_file() else None
    crit = {name: criterion(name) for name in
            ["controller_proposed", "controller_41", "controller_42", "floor_null", "plant",
             "plant_canonical", "floor_null_plant_shape", "pythonfmu_proposed",
             "controller_proposed_fmi3"]}
    # Issue 12: the controllers generated from robots/ (benches/fmu_step/robots.rs), when
    # scripts/build-fmus has built them.
    for name in ROBOTS:
        crit[f"robot_controller_{name}"] = criterion(f"robot_controller_{name}")
    missing = [k for k, v in crit.items()
               if v is None and k not in ("pythonfmu_proposed", "controller_proposed_fmi3")
               and not k.startswith("robot_")]
    if missing:
        sys.exit(f"criterion results missing: {missing} (run scripts/bench)")

    out = []
    w = out.append
    w("# Benchmarks")
    w("")
    w(f"Generated by `{machine['command']}` on {machine['date']} — do not edit by hand; "
      "rerun the command to regenerate. Issue 5: what one communication step of our FMUs "
      "costs, against the cost of the FMI call itself (the NullController floor: same "
      "inputs and outputs, no math, same FMI layer) and against the same controller "
      "written in Python with pythonfmu.")
    w("")
    w("## Machine")
    w("")
    w(f"- CPU: {machine['cpu']}, `nproc` = {machine['nproc']}")
    w(f"- {machine['rustc']}; {machine['python']}; fmpy {machine['fmpy']}, "
      f"pythonfmu {machine['pythonfmu']}")
    w(f"- Kernel: {machine['kernel']}")
    w(f"- Load average (1, 5, 15 min) before the run: {machine['load_before']}; after: "
      f"{machine['load_after']}. This is a shared 2-core VM: other processes inflate "
      "absolute times by up to about 2x, which is why every ratio below is measured side "
      "by side, in one run, and the interleaved measurement (§2) alternates the FMUs every "
      "2000 steps.")
    w("")

    # ----------------------------------------------------------------- verdicts
    c1, floor = crit["controller_proposed"], crit["floor_null"]
    worst_law = max((crit[k]["median"], k) for k, _ in LAWS)
    ratios = {k: crit[k]["median"] / floor["median"] for k, _ in LAWS}
    ab_ratio = None
    if ab:
        d = ab["ns_per_step"]
        ab_ratio = {k: stats([a / b for a, b in zip(d[k], d["floor_null"])]) for k, _ in LAWS}
    py = crit["pythonfmu_proposed"]
    w("## Verdicts")
    w("")
    w("| Target (issue 5, medians) | Measured | Verdict |")
    w("|---|---|---|")
    worst_ratio = max(ratios.values())
    line = (f"criterion: {', '.join(ratio(ratios[k]) for k, _ in LAWS)} "
            f"(laws (22), (41), (42))")
    ok_ratio = worst_ratio <= MAX_RATIO_TO_FLOOR
    if ab_ratio:
        worst_ab = max(s["median"] for s in ab_ratio.values())
        line += (f"; interleaved: {', '.join(ratio(ab_ratio[k]['median']) for k, _ in LAWS)}")
        ok_ratio = ok_ratio and worst_ab <= MAX_RATIO_TO_FLOOR
    else:
        worst_ab = worst_ratio
    w(f"| Controller step ≤ {MAX_RATIO_TO_FLOOR:.0f}x the floor loop | {line} | "
      f"{verdict(ok_ratio)}"
      + ("" if ok_ratio else f" by {max(worst_ratio, worst_ab) / MAX_RATIO_TO_FLOOR:.2f}x "
         "(see §5)") + " |")
    ok_ns = worst_law[0] <= MAX_STEP_NS
    w(f"| Controller step ≤ {MAX_STEP_NS:.0f} ns | criterion: "
      f"{', '.join(ns(crit[k]['median']) for k, _ in LAWS)}"
      + (f"; interleaved: {', '.join(ns(stats(ab['ns_per_step'][k])['median']) for k, _ in LAWS)}"
         if ab else "")
      + f" | {verdict(ok_ns)}"
      + ("" if ok_ns else f" by {worst_law[0] / MAX_STEP_NS:.2f}x") + " |")
    py_net = None
    if fm and "pythonfmu" in fm["per_step_ctypes"]:
        pc = fm["per_step_ctypes"]
        py_net = pc["pythonfmu"]["median"] - pc["floor"]["median"]
    if py:
        speedup = py["median"] / c1["median"]
        ok_py = speedup >= MIN_SPEEDUP_OVER_PYTHONFMU
        w(f"| ≥ {MIN_SPEEDUP_OVER_PYTHONFMU:.0f}x faster per step than pythonfmu (same loop, "
          f"in process) | {ratio(speedup)} ({ns(py['median'])} vs {ns(c1['median'])}) | "
          f"{verdict(ok_py)}"
          + ("" if ok_py else f" by {MIN_SPEEDUP_OVER_PYTHONFMU / speedup:.2f}x") + " |")
    if py_net:
        s_net = py_net / c1["median"]
        ok_net = s_net >= MIN_SPEEDUP_OVER_PYTHONFMU
        w(f"| the same, against pythonfmu's own cost in a Python host (fmpy ctypes loop minus "
          f"its floor, §3) | {ratio(s_net)} ({ns(py_net)} vs {ns(c1['median'])}) | "
          f"{verdict(ok_net)}"
          + ("" if ok_net else f" by {MIN_SPEEDUP_OVER_PYTHONFMU / s_net:.2f}x (see §3)")
          + " |")
    if fm:
        for loop, label in (("fmpy", "fmpy's FMU2Slave API"),
                            ("ctypes", "fmpy, direct ctypes calls")):
            r = fm[f"case_{loop}"]["ratio"]
            ok = r["median"] <= MAX_CASE_RATIO
            w(f"| Paper case (20 s, h = 1e-4 s) through fmpy ≤ {MAX_CASE_RATIO}x fmpy's floor "
              f"({label}) | {ratio(r['median'])} | {verdict(ok)}"
              + ("" if ok else f" by {r['median'] / MAX_CASE_RATIO:.2f}x (see §4)") + " |")
    fmi3 = crit["controller_proposed_fmi3"]
    if fmi3:
        r3 = fmi3["median"] / c1["median"]
        ok3 = r3 <= MAX_FMI3_RATIO
        w(f"| Issue 21: the controller step through FMI 3 ≤ {MAX_FMI3_RATIO}x the FMI 2 one "
          f"(proposed law, criterion) | {ratio(r3)} ({ns(fmi3['median'])} vs "
          f"{ns(c1['median'])}) | {verdict(ok3)}"
          + ("" if ok3 else f" by {r3 / MAX_FMI3_RATIO:.2f}x") + " |")
    sweep = report_sweep.load(TARGET)
    if sweep:
        out.extend(report_sweep.verdict_rows(sweep))
    w("")

    # ----------------------------------------------------------------- criterion
    w("## 1. One communication step, in process (`cargo bench --bench fmu_step`)")
    w("")
    w("criterion 0.5, 50 samples of 3 s after 1 s of warm-up per benchmark; per sample the "
      "mean time of one step; the table gives the median over the samples, the "
      "interquartile range and the range. The packaged `.fmu` files are unzipped and "
      "their `.so` loaded with libloading, as a master does; the inputs are replayed from "
      "a recorded closed-loop run (2 s of case 1, both native FMUs), instances re-created "
      "every 20000 steps outside the timing. Controller step = `fmi2SetReal` of the 8 "
      "measured inputs + `fmi2DoStep` + `fmi2GetReal` of u (2); plant step = set u (2) + "
      "step + get the 8 measurements, with the plant's default max_substep and with the "
      "1e-4 s of the project's canonical runs (python/ajfmu/cases.py). (41) and (42) run "
      "with the case-2 gains (with the "
      "case-1 gains (42) destabilizes the arm at t = 0.6 s).")
    w("")
    w("| Step | Median | IQR | Range | Ratio to its floor |")
    w("|---|---|---|---|---|")
    rows = [(k, label, "floor_null") for k, label in LAWS] + [
        ("floor_null", "NullController (floor: set 8, step, get 2)", None),
        ("plant", "plant, default max_substep (4 RK4 sub-steps of 25 µs)",
         "floor_null_plant_shape"),
        ("plant_canonical", "plant, max_substep = 1e-4 s (1 RK4 step; the paper case of §4)",
         "floor_null_plant_shape"),
        ("floor_null_plant_shape", "NullController in the plant's shape (set 2, step, get 8)",
         None)]
    if py:
        rows.append(("pythonfmu_proposed", "pythonfmu controller, proposed law (22)",
                     "floor_null"))
    if crit["controller_proposed_fmi3"]:
        rows.append(("controller_proposed_fmi3", "controller through FMI 3, proposed law "
                     "(fmi3SetFloat64 of the 4 arrays, fmi3DoStep, fmi3GetFloat64 of u)",
                     "floor_null"))
    for name, label in ROBOTS.items():
        if crit[f"robot_controller_{name}"] is not None:
            rows.append((f"robot_controller_{name}", label, "floor_null"))
    for key, label, ref in rows:
        s = crit[key]
        iqr, rng = spread(s)
        r = ratio(s["median"] / crit[ref]["median"]) if ref else "—"
        w(f"| {label} | {ns(s['median'])} | {iqr} | {rng} | {r} |")
    w("")
    robots3 = [crit[f"robot_controller_{n}"] for n in ("Puma3", "Scara3")
               if crit[f"robot_controller_{n}"] is not None]
    if robots3:
        worst = max(r["median"] for r in robots3)
        w(f"Issue 12 target, the 3-DOF controller step at most {ns(MAX_ROBOT3_STEP_NS)}: "
          f"{ns(worst)} (the slower of PUMA and SCARA, this run's load), "
          f"{ratio(worst / floor['median'])} the floor: {verdict(worst <= MAX_ROBOT3_STEP_NS)}.")
        w("")
    w(f"What our math adds to the FMI boundary: {ns(c1['median'] - floor['median'])} per "
      f"controller step (proposed law), "
      f"{ns(crit['plant']['median'] - crit['floor_null_plant_shape']['median'])} per plant "
      "step.")
    w("")

    # ----------------------------------------------------------------- interleaved
    if ab:
        d = ab["ns_per_step"]
        w("## 2. Side by side, interleaved (`step_profile ab`)")
        w("")
        w(f"{ab['rounds']} rounds; in each round every FMU replays the first {ab['chunk']} "
          "steps of the same recording on a fresh instance (created outside the timing), "
          "in alternating order. A round takes about a millisecond, so the FMUs share the "
          "machine's conditions; the ratio is taken per round.")
        w("")
        w("| Step | Median | IQR | Ratio to the floor, per round: median (IQR) |")
        w("|---|---|---|---|")
        for key, label, ref in rows:
            if key not in d:
                continue
            s = stats(d[key])
            iqr, _ = spread(s)
            if ref and ref in d:
                rs = stats([a / b for a, b in zip(d[key], d[ref])])
                r = f"{ratio(rs['median'])} ({ratio(rs['q1'])} – {ratio(rs['q3'])})"
            else:
                r = "—"
            w(f"| {label} | {ns(s['median'])} | {iqr} | {r} |")
        w("")

    # ----------------------------------------------------------------- pythonfmu
    w("## 3. Against pythonfmu")
    w("")
    w("The alternative: the same law in Python (`ajfmu.controller`, the project's "
      "independent implementation), wrapped in a pythonfmu 0.7 `Fmi2Slave` "
      "(bench/pythonfmu/PyAdaptiveJacobianController.py, built into target/pythonfmu/). "
      "tests/python/test_pythonfmu.py checks that it gives our u to 1e-9 (same inputs, "
      "each law; and in its own closed loop)"
      + (f"; in this run its u differed from ours by at most "
         f"{fm['pythonfmu_max_rel_du']:.1e} (relative) along the fmpy replay"
         if fm and "pythonfmu_max_rel_du" in fm else "") + ".")
    w("")
    if py:
        w(f"In process (§1, same criterion loop; libpython preloaded, pythonfmu embeds the "
          f"interpreter): {ns(py['median'])} per step against {ns(c1['median'])}: "
          f"**{ratio(py['median'] / c1['median'])}**.")
        w("")
        prof = perf_pythonfmu()
        if prof:
            kernel, frames = prof
            w(f"A `perf record` of that benchmark (target/bench/perf.pythonfmu.txt) puts "
              f"{kernel:.0f}% of its samples in the kernel"
              + (": page faults and mmap/munmap entered from CPython's "
                 "`_PyThreadState_BumpFramePointerSlow`, apparently the embedded "
                 "interpreter mapping and unmapping a frame-stack chunk for the Python "
                 "calls of each FMI call, which a Python host's thread, its frame stack "
                 "already allocated, does not do" if frames else "")
              + "."
              + (f" In this run pythonfmu costs {py['median'] / py_net:.1f}x as much in "
                 "process as under fmpy (below): in a non-Python host (this benchmark, or "
                 "a C++ master such as libcosim) it is slower than in Python."
                 if py_net else ""))
            w("")
    if py_net:
        w(f"Its own cost in a Python host is lower: in the fmpy loop with direct ctypes "
          f"calls below, pythonfmu takes {ns(py_net)} more per step than the NullController "
          f"floor of the same loop, which is **{ratio(py_net / c1['median'])}** our "
          f"in-process step ({ns(c1['median'])}; our controller adds "
          f"{ns(fm['per_step_ctypes']['controller']['median'] - fm['per_step_ctypes']['floor']['median'])}"
          " to the same loop). That is the conservative comparison, the second verdict line.")
        w("")
    if fm:
        w("Through fmpy (the loop a Python user writes; all three FMUs in one loop, one run, "
          f"{fm['rounds']} interleaved rounds of {fm['chunk']} steps each, fresh instances):")
        w("")
        w("| Loop | Our controller | pythonfmu | NullController | pythonfmu / ours | "
          "ours / floor |")
        w("|---|---|---|---|---|---|")
        for loop, label in (("fmpy", "fmpy FMU2Slave API"), ("ctypes", "direct ctypes calls")):
            p = fm[f"per_step_{loop}"]
            cells = [ns(p["controller"]["median"]),
                     ns(p["pythonfmu"]["median"]) if "pythonfmu" in p else "—",
                     ns(p["floor"]["median"]),
                     ratio(p["ratio_pythonfmu_over_controller"]["median"])
                     if "ratio_pythonfmu_over_controller" in p else "—",
                     ratio(p["ratio_controller_over_floor"]["median"])]
            w(f"| {label} | " + " | ".join(cells) + " |")
        w("")
        w("In an fmpy loop the Python side of the master (several µs per step) dominates both "
          "our FMU and the floor, so the loop-inclusive ratio says more about fmpy than about "
          "the FMUs; the in-process figure compares the FMUs.")
        w("")

    # ----------------------------------------------------------------- paper case
    if fm:
        w("## 4. The whole paper case through fmpy")
        w("")
        w(f"Case 1, 20 s at h = 1e-4 s = {fm['case_steps']} Gauss-Seidel steps (set 8, "
          "controller step, get u; set u, plant step, get 8), our two FMUs with the "
          "project's start values of case 1 (ajfmu.cases, as scripts/reproduce runs it; "
          "plant max_substep = 1e-4 s), against the same "
          "loop with NullController standing in for both sides (same calls, same number of "
          f"steps). {fm['case_runs']} runs of each; in each run ours and the floor advance "
          f"side by side, alternating blocks of {fm['case_block']} steps (garbage collector "
          "off while timing).")
        w("")
        w("| Loop | Our FMUs | Floor | Ratio of the run times: median (range) | Per block: "
          "median (IQR) | Ours − floor per step |")
        w("|---|---|---|---|---|---|")
        for loop, label in (("fmpy", "fmpy FMU2Slave API"), ("ctypes", "direct ctypes calls")):
            cse = fm[f"case_{loop}"]
            o, f, r = cse["ours_s"], cse["floor_s"], cse["ratio"]
            b = cse["block_ratio"]
            extra = (o["median"] - f["median"]) / fm["case_steps"] * 1e9
            w(f"| {label} | {o['median']:.2f} s | {f['median']:.2f} s | {ratio(r['median'])} "
              f"({ratio(r['min'])} – {ratio(r['max'])}) | {ratio(b['median'])} "
              f"({ratio(b['q1'])} – {ratio(b['q3'])}) | {ns(extra)} |")
        w("")
        native = (c1["median"] - floor["median"] + crit["plant_canonical"]["median"]
                  - crit["floor_null_plant_shape"]["median"])
        w(f"Our share of the run is the controller's and the plant's math: in process (§1) "
          f"they add {ns(native)} per step to the floor, which the last column "
          "approximates (at several µs per step for fmpy's side, its noise is some hundred "
          "ns); the rest of the run time is fmpy's (ctypes argument conversion, Python). "
          f"Of our part, the plant's step (one RK4 step of 1e-4 s) "
          f"costs {ns(crit['plant_canonical']['median'])} and the controller's "
          f"{ns(c1['median'])}, each including its floor.")
        w("")

    # ----------------------------------------------------------------- profile
    w("## 5. Where the time goes (callgrind)")
    w("")
    w("`valgrind --tool=callgrind` over 20000 replayed steps of `step_profile` (the "
      "benchmark's loop), counting only the replay (`--toggle-collect=*Replay*run*`). "
      "Instructions (Ir) per step, inclusive of callees; callgrind_annotate lists each "
      "function once.")
    w("")
    profiles = {}
    for which in ("controller", "null", "plant"):
        per_step, top = callgrind(which, 20000)
        if top is None:
            continue
        profiles[which] = (per_step, dict((f, (ir, p)) for f, ir, p in top))
        w(f"**{which}** ({per_step:,.0f} Ir per step):")
        w("")
        w("| Function | Ir / step | % |")
        w("|---|---|---|")
        for f, ir, p in top:
            w(f"| `{f}` | {ir:,.0f} | {p:.1f} |")
        w("")
    if "controller" in profiles and "null" in profiles:
        cps, ctop = profiles["controller"]
        nps, ntop = profiles["null"]
        time_ratio = c1["median"] / floor["median"]
        w(f"Instruction ratio controller / floor: {cps / nps:.2f}x; time ratio (§1): "
          f"{time_ratio:.2f}x"
          + (" — higher, since the math runs at fewer instructions per cycle than the "
             "layer's bookkeeping (`sincos` and the divisions have long latencies)."
             if time_ratio > cps / nps else "."))
        w("")

        def ir(top, name):
            return top.get(name, (0.0, 0.0))[0]

        floor_parts = ", ".join(f"`{k}` {ir(ntop, k):,.0f}" for k in
                                ("fmi2SetReal", "fmi2GetReal", "fmi2DoStep") if ir(ntop, k))
        w(f"The floor's {nps:,.0f} Ir per step are the FMI layer alone ({floor_parts}; in "
          f"`fmi2SetReal`, `Instance::check_set` takes "
          f"{ir(ntop, 'fmi2::instance::Instance<M>::check_set'):,.0f} for 8 values). The "
          f"controller makes the same calls and adds {cps - nps:,.0f} Ir.")
        w("")
        laws = [(v[0], k) for k, v in ctop.items()
                if "Controller::evaluate" in k or "Controller as Model::do_step" in k]
        sincos = ir(ctop, "__sincos_fma")
        scan = ir(ctop, "fmi2::instance::Instance<M>::non_finite_input")
        law = max(laws) if laws else (0.0, "")
        if laws:
            w(f"The controller's step: the law (`{law[1]}`) {law[0]:,.0f} Ir "
              f"({100 * law[0] / cps:.0f}%, `sincos` {sincos:,.0f} of it); `fmi2SetReal` "
              f"{ir(ctop, 'fmi2SetReal'):,.0f} ({100 * ir(ctop, 'fmi2SetReal') / cps:.0f}%); "
              f"`fmi2GetReal` {ir(ctop, 'fmi2GetReal'):,.0f}; the inputs' finiteness check "
              f"`Instance::non_finite_input` {scan:,.0f} ({100 * scan / cps:.0f}%); the rest "
              "is the layer's state and time checks and the update of the estimates.")
            w("")
        if time_ratio > MAX_RATIO_TO_FLOOR:
            target = MAX_RATIO_TO_FLOOR * floor["median"]
            w(f"To be within {MAX_RATIO_TO_FLOOR:.0f}x of the floor, the controller's step "
              f"would have to take {ns(target)} instead of {ns(c1['median'])} "
              f"({100 * (1 - target / c1['median']):.0f}% less). Only the controller's own "
              "work moves this ratio: making the layer that both FMUs share cheaper lowers "
              "the floor by as much and raises the ratio."
              + (f" The law would have to get about "
                 f"{100 * (c1['median'] - target) / (law[0] / cps * c1['median']):.0f}% "
                 "cheaper (if its share of the time is its share of the instructions, "
                 f"{100 * law[0] / cps:.0f}%)." if laws else ""))
            w("")
        if scan > 0.2 * cps:
            w(f"The largest single cost is the shared layer's `Instance::non_finite_input` "
              f"(src/fmi2/instance.rs), {100 * scan / cps:.0f}% of the step: it walks every "
              "Real value reference of the model to find the inputs. Checking a precomputed "
              "list of the input value references would scale it with the inputs.")
            w("")
    if sweep:
        out.extend(report_sweep.section(sweep))
    math_cost = REPO / "target" / "bench" / "math_cost.txt"
    if math_cost.exists():
        w("## 7. The pure-Rust math (`math_cost`)")
        w("")
        w("The step path takes sin, cos, atan2, hypot and exp from the pure-Rust `libm` crate "
          "(src/math.rs) so that linux64 and win64 give the same numbers bit for bit. "
          "`cargo run --release --example math_cost` times the calls of one step through "
          "libm and through the platform's C library (glibc here), interleaved in one run "
          "(medians of R rounds of 20,000 steps, default R = 200):")
        w("")
        w("```")
        w(math_cost.read_text().rstrip())
        w("```")
        w("")
    robot_plants = REPO / "target" / "bench" / "robot_plant.json"
    if robot_plants.exists():
        rp = json.loads(robot_plants.read_text())["ns_per_step"]
        med = {k: statistics.median(v) for k, v in rp.items()}
        floor = med["floor_null_plant_shape"]
        w("## 8. The plants of any arm (issue 12, `robot_plant_cost`)")
        w("")
        w("`cargo run --release --example robot_plant_cost -- --json target/bench/robot_plant.json`: "
          "one communication step (h = 1e-4 s) of the generated plant FMUs for n = 2 (the "
          "paper's arm from robots/planar_2r_paper.urdf) and n = 3 (PUMA 560, SCARA), of "
          "today's paper plant, and of the floor (NullController in the plant's shape), "
          "interleaved in one run; medians over the rounds. The general plant evaluates M by "
          "CRBA and C θ̇ + g by RNEA at each of the 4 RK4 stages; the paper plant its closed "
          "forms.")
        w("")
        w("| plant | sub-step | median ns/step | x floor | x paper plant |")
        w("|---|---|---|---|---|")
        for key, label in [("paper_plant", "PlanarArmPlant (closed forms)"),
                           ("planar2r_plant", "Planar2RPlant (n = 2)"),
                           ("puma3_plant", "Puma3Plant (n = 3)"),
                           ("scara3_plant", "Scara3Plant (n = 3)")]:
            for suffix, sub in [("", "25 µs (default, 4 RK4 steps)"),
                                ("_canonical", "100 µs (canonical runs, 1 RK4 step)")]:
                v = med[key + suffix]
                w(f"| {label} | {sub} | {v:.0f} | {v / floor:.1f} | "
                  f"{v / med['paper_plant' + suffix]:.1f} |")
        w(f"| floor (NullController, plant shape) | - | {floor:.0f} | 1.0 | - |")
        w("")
    instructions = REPO / "target" / "bench" / "instructions.json"
    if instructions.exists():
        ir = json.loads(instructions.read_text())["ir_per_step"]
        w("## 9. Instruction counts per step (issue 17, `scripts/instruction-counts`)")
        w("")
        w("Instructions (Ir), not time: `valgrind --tool=callgrind` of each FMU alone, fresh "
          "instance, counting the replay loop only (`--toggle-collect=*Replay*run*`: set the "
          "inputs, fmi2DoStep, get the outputs), over 2000 steps; Ir per step. Repeatable on "
          "a loaded machine, unlike the times above; the time ratios of §1 and §8 are the "
          "targets' measure, these say where a change moved them. Controllers: "
          "`step_profile robots --only NAME`; plants: `robot_plant_cost --only "
          "NAME_canonical` (max_substep = 1e-4 s: one RK4 sub-step per step).")
        w("")
        w("| FMU | Ir per step | x paper FMU |")
        w("|---|---|---|")
        for key in ["AdaptiveJacobianController", "AdaptiveJacobianController_fmi3",
                    "NullController", "Planar2RController", "Puma3Controller",
                    "Scara3Controller"]:
            if key in ir:
                w(f"| {key} | {ir[key]:,} | {ir[key] / ir['AdaptiveJacobianController']:.2f} |")
        for key, label in [("paper_plant_canonical", "PlanarArmPlant"),
                           ("planar2r_plant_canonical", "Planar2RPlant"),
                           ("puma3_plant_canonical", "Puma3Plant"),
                           ("scara3_plant_canonical", "Scara3Plant"),
                           ("floor_null_plant_shape", "NullController (plant shape)")]:
            if key in ir:
                w(f"| {label}{'' if 'Null' in label else ', 1 RK4 sub-step'} | {ir[key]:,} | "
                  f"{ir[key] / ir['paper_plant_canonical']:.2f} |")
        w("")
    w("## How to rerun")
    w("")
    w("```")
    w(machine["command"])
    w("```")
    w("")
    w("It installs what is missing (scripts/setup), builds the FMUs (scripts/build-fmus) and "
      "the pythonfmu FMU, runs `cargo bench --bench fmu_step` (criterion; results in "
      "target/criterion/step/), `step_profile ab`, bench/fmpy_bench.py, bench/sweep_bench.py "
      "(§6) and the callgrind profiles (raw results in target/bench/), then writes this file "
      "with bench/report.py. About 5 minutes once everything is built (the 1000-run sweep "
      "takes about a minute of it on 2 idle cores).")
    print("\n".join(out))


if __name__ == "__main__":
    main()
