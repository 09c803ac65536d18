"""The robustness study (issues 9 and 18): writes docs/robustness.md and its figures.

    scripts/robustness [--jobs N] [--report-only] [--arms-only]
    (= ajfmu robustness)

Every run is a closed loop of a packaged controller FMU and plant FMU run by the native
runner ajfmu-run through `scripts/sweep` (ajfmu.sweep on a local Dask cluster of --jobs
workers; python/ajfmu/study_runs.py writes the runner spec, one case per run, and turns
its rows into the study's metrics): the paper's AdaptiveJacobianController.fmu and
PlanarArmPlant.fmu on a 20 x 20 pose grid, a step sweep and the current limit, and every
robot of robots/robots.txt (<name>Controller.fmu, <name>Plant.fmu) on a grid of initial
poses over its joint space, those from which the nominal arm can follow the controller's
whole reference disc (`arm_poses`, the rule of ajfmu.pose_rule). Nothing here is tuned
to the outcome: the robust settings are fixed by the rules in ajfmu.robust_settings
(ROBUST_RULES) and ARM_RULES below before the grids are run.
"""
import argparse
import collections
import csv
import dataclasses
import math
import pathlib
import time

import numpy as np

from ajfmu import gamma_k_rule, study_runs
from ajfmu.robust_settings import (BLEND_TIME, GK_RULE, H_PAPER, H_ROBUST, KT_MAX, LAW_NAMES,
                                   ROBUST_RULES, U_MAX, case_params, paper_gain,
                                   robust_n, robust_params, step_bound)
from ajfmu.step_modes import T_TRANSIENT, along_run_boundary

ROOT = pathlib.Path(__file__).resolve().parents[2]
OUT = ROOT / "out" / "robustness"
DOC = ROOT / "docs" / "robustness.md"
FIG = ROOT / "docs" / "robustness"

GRID = 20  # 20 x 20 = 400 initial poses
T_END = 20.0


def poses():
    th1 = [-math.pi + 2 * math.pi * i / GRID for i in range(GRID)]
    th2 = [-math.pi + 2 * math.pi * (j + 0.5) / GRID for j in range(GRID)]
    return [(i, j, a, b) for i, a in enumerate(th1) for j, b in enumerate(th2)]


def plan_rows():
    """The paper arm's runs (ajfmu.study_runs.Run), ids `grid|setting|law|case|i|j`,
    `step|setting|law|case|h`, `limit|paper+u_max|22|case`."""
    rows = []

    def add(rid, h, c, p, noise=0.0, delay=0, seed=1, follow_kt=False):
        rows.append(study_runs.Run(rid, h, T_END, c, p, noise, delay, seed, follow_kt))

    variants = {"paper": (H_PAPER, 0.0, 0), "robust": (H_ROBUST, 0.0, 0),
                "robust_noise0.5mm": (H_ROBUST, 0.5e-3, 0),
                "robust_noise2mm": (H_ROBUST, 2e-3, 0),
                "robust_delay1": (H_ROBUST, 0.0, 1),
                "robust_gk": (H_ROBUST, 0.0, 0),
                "robust_gk_noise0.5mm": (H_ROBUST, 0.5e-3, 0),
                "robust_gk_noise2mm": (H_ROBUST, 2e-3, 0),
                "robust_gk_delay1": (H_ROBUST, 0.0, 1)}
    full = ("paper", "robust", "robust_gk")
    for law in ("22", "42"):
        for case in (1, 2):
            for name, (h, noise, delay) in variants.items():
                # noise and delay: case 1, on every other pose of the grid (10 x 10), to
                # keep the study within minutes on a shared machine
                if name not in full and case != 1:
                    continue
                for i, j, a, b in poses():
                    if name not in full and (i % 2 or j % 2):
                        continue
                    if name == "paper":
                        c, p = case_params(law, case)
                    else:
                        c, p = robust_params(law, case, name.startswith("robust_gk"))
                    p = {**p, "theta0[1]": a, "theta0[2]": b}
                    add(f"grid|{name}|{law}|{case}|{i}|{j}", h, c, p, noise, delay,
                        seed=1 + i * GRID + j)
    # the communication step at the paper's start pose; the master tells the controller's
    # online step-size check the KT in effect (its tunable step_check_KT, from the plant's
    # schedule: the runner's kt_from_plant), the init check keeps the case's largest KT
    for h in STEPS:
        for case in (1, 2):
            for law in ("22", "41", "42"):
                c, p = case_params(law, case)
                add(f"step|paper|{law}|{case}|{h!r}", h, c, p, follow_kt=True)
            for law in ("22", "42"):
                for name, rule in (("robust", False), ("robust_gk", True)):
                    c, p = robust_params(law, case, rule)
                    add(f"step|{name}|{law}|{case}|{h!r}", h, c, p, follow_kt=True)
    # the current limit alone, at the paper's start pose
    for case in (1, 2):
        c, p = case_params("22", case)
        add(f"limit|paper+u_max|22|{case}", H_PAPER, {**c, "u_max[1]": U_MAX, "u_max[2]": U_MAX}, p)
    return rows


STEPS = [1e-4, 1.5e-4, 2e-4, 2.5e-4, 3e-4, 4e-4, 5e-4, 6e-4, 7e-4, 8e-4, 9e-4, 1e-3,
         1.25e-3, 1.5e-3, 2e-3]


REUSED = OUT / "reused.txt"


def run(jobs, fmu_dir=None, reuse=None):
    """Runs the paper arm's plan through the sweep. `reuse`: a runs.csv of an earlier run
    whose paper-setting grid rows (the costly h = 0.1 ms runs, which no option touches)
    are copied instead of rerun; the report says so."""
    from ajfmu import cosim
    OUT.mkdir(parents=True, exist_ok=True)
    runs = plan_rows()
    old = []
    if reuse:
        old = [r for r in csv.DictReader(open(reuse)) if r["id"].startswith("grid|paper|")]
        keep = {r["id"] for r in old}
        runs = [r for r in runs if r.id not in keep]
    fmu_dir = pathlib.Path(fmu_dir) if fmu_dir else cosim.CONTROLLER_FMU.parent
    t = time.time()
    (OUT / "seconds.txt").unlink(missing_ok=True)
    result = study_runs.run_study(runs, fmu_dir / "AdaptiveJacobianController.fmu",
                                  fmu_dir / "PlanarArmPlant.fmu", OUT / "sweep", jobs)
    seconds = time.time() - t
    (OUT / "seconds.txt").write_text(f"{seconds:.0f}\n")
    out = OUT / "runs.csv"
    study_runs.write_summaries([result[r.id] for r in runs] + old, out)
    REUSED.unlink(missing_ok=True)
    if old:
        REUSED.write_text(f"{len(old)} {reuse}\n")
    return out, seconds


# --- report --------------------------------------------------------------------------

def load(path):
    rows = list(csv.DictReader(open(path)))
    for r in rows:
        for k in ("t_stop", "err_final_m", "rmse_x1_m", "rmse_x2_m", "rmse_late_m",
                  "peak_u_A", "min_det_m2", "min_step_bound_s", "min_step_bound_transient_s",
                  "t_step_bound_exceeded"):
            r[k] = float(r[k]) if r.get(k) not in ("", None) else math.nan
    return rows


def pct(n, d):
    return f"{100.0 * n / d:.1f} %" if d else "-"


def grid_table(rows):
    lines = ["| setting | law | case | poses | converged | bounded | diverged | converged, \\|sin θ2(0)\\| ≥ 0.1 | \\|x - xd\\| at 20 s, median / 95th percentile (mm) | median RMSE x1, x2 (mm) | median / max peak \\|u\\| (A) | min \\|det Ĵ\\| (m²) |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    verdicts = {}
    by = {}
    for r in rows:
        parts = r["id"].split("|")
        if parts[0] == "grid":
            _, name, law, case, i, j = parts
            by.setdefault((name, law, case), []).append((int(i), int(j), r))
    for (name, law, case), items in by.items():
        n = len(items)
        oc = [r["outcome"] for _, _, r in items]
        th2 = {j: -math.pi + 2 * math.pi * (j + 0.5) / GRID for j in range(GRID)}
        sub = [r for _, j, r in items if abs(math.sin(th2[j])) >= 0.1]
        sub_conv = sum(r["outcome"] == "converged" for r in sub)
        verdicts[(name, law, case)] = (sub_conv, len(sub))
        ok = [r for _, _, r in items if r["outcome"] != "diverged"]
        med = lambda k: np.median([r[k] for r in ok]) if ok else math.nan
        peaks = [r["peak_u_A"] for _, _, r in items]
        dets = [r["min_det_m2"] for _, _, r in items]
        errs = [r["err_final_m"] * 1e3 for r in ok]
        err_txt = (f"{np.median(errs):.2f} / {np.percentile(errs, 95):.2f}"
                   + (" (reached 20 s)" if len(ok) < n else "")) if ok else "-"
        lines.append(
            f"| {name} | ({law}) | {case} | {n} | {pct(oc.count('converged'), n)} | "
            f"{pct(oc.count('bounded'), n)} | {pct(oc.count('diverged'), n)} | "
            f"{pct(sub_conv, len(sub))} ({sub_conv}/{len(sub)}) | {err_txt} | "
            f"{med('rmse_x1_m') * 1e3:.1f}, {med('rmse_x2_m') * 1e3:.1f} | "
            f"{np.median(peaks):.3g} / {np.max(peaks):.3g} | {np.min(dets):.2g} |")
    return "\n".join(lines), by, verdicts


def maps(by):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap
    FIG.mkdir(parents=True, exist_ok=True)
    names = ["paper", "robust", "robust_delay1", "robust_gk", "robust_gk_noise2mm",
             "robust_gk_delay1"]
    keys = [(law, case) for law in ("22", "42") for case in ("1", "2")]
    fig, axes = plt.subplots(len(keys), len(names), figsize=(3.0 * len(names), 2.9 * len(keys)),
                             sharex=True, sharey=True)
    cmap = ListedColormap(["#2a9d3f", "#e9c46a", "#c1121f"])
    for a, (law, case) in enumerate(keys):
        for b, name in enumerate(names):
            img = np.full((GRID, GRID), np.nan)
            for i, j, r in by.get((name, law, case), []):
                img[j, i] = {"converged": 0, "bounded": 1}.get(r["outcome"], 2)
            ax = axes[a, b]
            ax.imshow(img, origin="lower", cmap=cmap, vmin=0, vmax=2,
                      extent=[-math.pi, math.pi, -math.pi, math.pi])
            ax.set_title(f"{name}\n({law}) case {case}", fontsize=8)
            if b == 0:
                ax.set_ylabel("θ2(0) (rad)")
            if a == len(keys) - 1:
                ax.set_xlabel("θ1(0) (rad)")
    fig.suptitle("outcome per initial pose: green converged (|x - xd| < 3 mm at 20 s), "
                 "yellow bounded, red diverged", fontsize=10)
    fig.tight_layout()
    fig.savefig(FIG / "outcome_maps.png", dpi=80)
    plt.close(fig)
    # final error of the robust settings, log scale
    fig, axes = plt.subplots(2, len(keys), figsize=(3.2 * len(keys), 5.8), sharex=True,
                             sharey=True)
    for row, name in enumerate(("robust", "robust_gk")):
        for a, (law, case) in enumerate(keys):
            img = np.full((GRID, GRID), np.nan)
            for i, j, r in by.get((name, law, case), []):
                img[j, i] = r["err_final_m"] * 1e3
            im = axes[row, a].imshow(np.log10(img), origin="lower", vmin=-1, vmax=2,
                                     extent=[-math.pi, math.pi, -math.pi, math.pi])
            axes[row, a].set_title(f"{name} ({law}) case {case}", fontsize=9)
            if row == 1:
                axes[row, a].set_xlabel("θ1(0) (rad)")
        axes[row, 0].set_ylabel("θ2(0) (rad)")
    fig.colorbar(im, ax=axes, label="log10 |x - xd| at 20 s (mm)")
    fig.savefig(FIG / "robust_final_error.png", dpi=80)
    plt.close(fig)


def step_section(rows):
    by = {}
    for r in rows:
        parts = r["id"].split("|")
        if parts[0] == "step":
            _, name, law, case, h = parts
            by.setdefault((name, law, case), []).append((float(h), r))
    lines = ["| setting | law | case | " + " | ".join(f"{h * 1e3:g}" for h in STEPS) + " |",
             "|---|---|---|" + "---|" * len(STEPS)]
    sym = {"converged": "c", "bounded": "b", "diverged": "**d**", "refused": "r"}
    pred = ["| law | case | h* at init (ms) | along-run bound b (ms) | predicted min(h*, b) (ms) "
            "| measured: largest h reaching 20 s, smallest h diverging (ms) "
            f"| measured, divergence before {T_TRANSIENT:g} s only (ms) | within a factor 2? |",
            "|---|---|---|---|---|---|---|---|"]
    online = ["| law | case | run it is read from: h (ms) | online bound b along that run (ms) "
              "| measured boundary (ms) | within a factor 2? | smallest diverging h: first h > b at "
              "t (s), refused at t (s) | warnings at h = 0.1 ms |",
              "|---|---|---|---|---|---|---|---|"]
    robust_1ms = []

    def interval(items, diverged):
        ok = [h for h, r in items if not diverged(r)]
        div = [h for h, r in items if diverged(r)]
        below = max([h for h in ok if all(h2 > h for h2 in div)], default=None)
        return below, min(div, default=None)

    def ms(h):
        return f"{h * 1e3:g}" if h else "-"

    for (name, law, case), items in sorted(by.items()):
        items.sort()
        lines.append(f"| {name} | ({law}) | {case} | " +
                     " | ".join(sym.get(r["outcome"], "?") for _, r in items) + " |")
        if name == "paper":
            g = paper_gain(law)
            hstar = step_bound(g, KT_MAX[int(case)])
            _, b, _ = along_run_boundary(LAW_NAMES[law], int(case), STEPS)
            hpred = min(hstar, b if b is not None else 0.0)
            below, first = interval(items, lambda r: r["outcome"] == "diverged")
            below_t, first_t = interval(
                items, lambda r: r["outcome"] == "diverged" and r["t_stop"] < T_TRANSIENT)

            def within(lo, hi):
                # the boundary c lies in (lo, hi]: hpred/c in [1/2, 2] for every such c
                # iff hpred >= hi/2 and hpred <= 2 lo
                return lo is not None and hi is not None and hi / 2 <= hpred <= 2 * lo

            if first is None:
                verdict = f"no divergence up to {STEPS[-1] * 1e3:g} ms; " + (
                    "yes" if hpred >= STEPS[-1] / 2 else "no")
            elif below is None:
                verdict = ("diverges at every h (the collapse of ϕ̂k, not sampling): no "
                           "sampling boundary; against the start-transient divergence: " +
                           ("yes" if within(below_t, first_t) else "no"))
            else:
                verdict = "yes" if within(below, first) else "no"
            pred.append(f"| ({law}) | {case} | {hstar * 1e3:.3g} | "
                        f"{b * 1e3 if b else 0:.3g} | {hpred * 1e3:.3g} | "
                        f"{ms(below)}, {ms(first)} | {ms(below_t)}, {ms(first_t)} | {verdict} |")
            online.append(online_row(law, case, items, interval, ms))
        elif name == "robust":
            r1 = [r for h, r in items if abs(h - 1e-3) < 1e-12][0]
            robust_1ms.append((law, case, r1))
    return "\n".join(lines), "\n".join(pred), "\n".join(online), robust_1ms


def online_row(law, case, items, interval, ms):
    """The FMU's online step-size check against the measured boundary: the bound is read
    along the largest h whose run reaches 20 s below every diverging h (a run that does
    not diverge, so the divergence itself never enters it); for a law and case that
    diverges at every h, along the largest h that does not diverge within the start
    transient, against the start-transient boundary."""
    below, first = interval(items, lambda r: r["outcome"] == "diverged")
    key, basis = "min_step_bound_s", "whole run"
    if below is None and first is not None:
        below, first = interval(
            items, lambda r: r["outcome"] == "diverged" and r["t_stop"] < T_TRANSIENT)
        key, basis = "min_step_bound_transient_s", f"first {T_TRANSIENT:g} s"
    by_h = dict(items)
    if below is None:
        return f"| ({law}) | {case} | - | - | -, {ms(first)} | no stable run | - | - |"
    b = by_h[below][key]
    ok = first is not None and first / 2 <= b <= 2 * below
    verdict = "yes" if ok else "no"
    if first is None:
        verdict = f"no divergence up to {STEPS[-1] * 1e3:g} ms"
    d = by_h.get(first)
    warn = (f"{d['t_step_bound_exceeded']:.4g}, {d['t_stop']:.4g}" if d is not None else "-")
    w01 = by_h[min(by_h)]
    return (f"| ({law}) | {case} | {ms(below)} ({basis}) | {b * 1e3:.3g} | "
            f"({ms(below)}, {ms(first)}] | {verdict} | {warn} | "
            f"{'none' if math.isnan(w01['t_step_bound_exceeded']) else 'from t = %.3g s' % w01['t_step_bound_exceeded']} |")


def verdict_text(rows, name):
    """What the numbers say about the target for one setting, from the data."""
    out = []
    for law in ("22", "42"):
        for case in ("1", "2"):
            sel = [r for r in rows if r["id"].startswith(f"grid|{name}|{law}|{case}|")]
            div = sum(r["outcome"] == "diverged" for r in sel)
            bnd = [r for r in sel if r["outcome"] == "bounded"]
            errs = [r["err_final_m"] * 1e3 for r in bnd]
            q = np.percentile(errs, [50, 90]) if errs else (math.nan, math.nan)
            txt = f"({law}) case {case}: {div} of {len(sel)} diverged, {len(bnd)} not converged"
            if bnd:
                th2 = sorted({int(r["id"].split("|")[5]) for r in bnd})
                th2_txt = (", ".join(f"{-180 + 360 * (j + 0.5) / GRID:.0f}°" for j in th2)
                           if len(th2) <= 8 else f"{len(th2)} of the {GRID} rows of the grid")
                txt += (f" (|x - xd| at 20 s: median {q[0]:.2f} mm, 90th percentile "
                        f"{q[1]:.2f} mm; θ2(0) of these poses: {th2_txt})")
            out.append(txt)
    return "; ".join(out)


def gk_verdict(rows, verdicts):
    """Why robust_gk misses where it misses, from the data: the poses that end far off
    (|x - xd| > 10 mm at 20 s) against those just above 3 mm."""
    far, near, lines = {}, {}, []
    for r in rows:
        p = r["id"].split("|")
        if p[0] == "grid" and p[1] == "robust_gk" and r["outcome"] == "bounded":
            d = far if r["err_final_m"] > 0.01 else near
            d.setdefault((p[2], p[3]), []).append(r)
    for law in ("22", "42"):
        for case in ("1", "2"):
            c, n = verdicts[("robust_gk", law, case)]
            f, m = far.get((law, case), []), near.get((law, case), [])
            floor = sum(float(r["phi_k_hat2"]) <= 0.06 for r in f)
            warned = sum(not math.isnan(r["t_step_bound_exceeded"]) for r in f)
            t_w = sorted(r["t_step_bound_exceeded"] for r in f)
            lines.append(
                f"({law}) case {case}: {c}/{n} converged"
                + (f"; {len(m)} end between 3 and "
                   f"{max(r['err_final_m'] * 1e3 for r in m):.1f} mm" if m else "")
                + (f"; {len(f)} run away (|x - xd| at 20 s of "
                   f"{min(r['err_final_m'] for r in f) * 1e3:.0f}-{max(r['err_final_m'] for r in f) * 1e3:.0f} mm), "
                   f"{floor} of them with ϕ̂k2 at the box's floor 0.05 m, {warned} flagged by the "
                   f"online step-size check (first from t = {t_w[0]:.2f} to {t_w[-1]:.2f} s)"
                   if f else ""))
    return "**What limits robust_gk.** " + "; ".join(lines) + "."


# The reading of gk_verdict's numbers (written after the study was run; the numbers are
# generated above it from out/robustness/runs.csv).
GK_WHY = """The rule closes most of the gap of the slow kinematic adaptation: in case
1 the target is met for both laws (on the 100-pose subgrid with noise or delay: 98 % for
(22), 100 % for (42); table below), and the 3-6 mm left by the paper's Γk in case 2 are
gone from all but a handful of poses. What is left in case 2 is mostly of another kind: a few poses, most of them
with the arm folded (θ2(0) = 153° or 171°), run away early, in the first 0.3-4 s (the
smooth start): the estimate ϕ̂k is driven into the corner ϕ̂k2 = 0.05, ϕ̂k3 ≈ 0 of the
box, where det Ĵ = ϕ̂k1 (ϕ̂k2 sin θ2 + ϕ̂k3 cos θ2) passes near 0 for a folded arm, Ĵ⁻¹
grows, and the online step-size bound falls to 0.01-0.4 ms, far below h = 1 ms (the check
flags these runs when it happens). The rule's averaging argument assumes s ≈ 0, i.e. a
sliding loop much faster than the adaptation; in case 2 the step-size check allows only
n = 2 (against 7 in case 1), and near a folded pose the transient's |θ̇r| makes Yk, and so
the adaptation rate γ σ², many times larger than the circle's average. Neither the box
(which must contain ϕ̂k(0) = [0.26, 0.08, 0.07], so ϕ̂k2 ≥ 0.05 at best) nor the rule
excludes that. The standard remedies, a normalized adaptation law,
Γk Ykᵀ(...)/(1 + c |Yk|²), which bounds the adaptation rate whatever the regressor
(Ioannou & Sun 1996, ch. 4), and a bound on |det Ĵ| rather than a box on ϕ̂k, are
controller options since issue 18: see "Remedies" below."""


def misses_by_row(rows, name):
    """{(law, case): {j: count}} of the poses that do not converge, by θ2(0) row j."""
    out = {}
    for r in rows:
        p = r["id"].split("|")
        if p[0] == "grid" and p[1] == name and r["outcome"] != "converged":
            out.setdefault((p[2], p[3]), {}).setdefault(int(p[5]), 0)
            out[(p[2], p[3])][int(p[5])] += 1
    return out


# The side experiment of ajfmu.gamma_k_probe: Γk x 1, 2, 4, 8 on every 16th robust pose.
GAMMA_K_MULTIPLIERS = (1, 2, 4, 8)
GAMMA_K_EVERY = 16


def run_gamma_k_probe(fmu_dir=None, jobs=2):
    """The side experiment of ajfmu.gamma_k_probe (see its docstring): writes
    out/robustness/gamma_k_runs.csv and prints its table."""
    from ajfmu import cosim
    OUT.mkdir(parents=True, exist_ok=True)
    sel = [r for r in plan_rows()
           if r.id.startswith(("grid|robust|22|", "grid|robust|42|"))][::GAMMA_K_EVERY]
    plan = []
    for r in sel:
        case = r.id.split("|")[3]
        gk = 2.8 if case == "1" else 2.5  # the paper's Γk of the case (control-law.md)
        for m in GAMMA_K_MULTIPLIERS:
            c = {k: v for k, v in r.controller.items() if not k.startswith("Gamma_k")}
            c.update({f"Gamma_k[{i}]": gk * m for i in (1, 2, 3)})
            plan.append(dataclasses.replace(r, id=f"{r.id}|x{m}", controller=c))
    fmu_dir = pathlib.Path(fmu_dir) if fmu_dir else cosim.CONTROLLER_FMU.parent
    res = study_runs.run_study(plan, fmu_dir / "AdaptiveJacobianController.fmu",
                               fmu_dir / "PlanarArmPlant.fmu", OUT / "gamma_k_sweep", jobs)
    out = OUT / "gamma_k_runs.csv"
    study_runs.write_summaries([res[r.id] for r in plan], out)
    print(gamma_k_summary_table(out))


def gamma_k_summary_table(out=None):
    """The markdown table of a finished probe (out/robustness/gamma_k_runs.csv)."""
    out = out or OUT / "gamma_k_runs.csv"
    lines = []
    by = collections.defaultdict(list)
    for r in csv.DictReader(out.open()):
        p = r["id"].split("|")
        by[(p[2], p[3], p[-1])].append(r)
    lines.append("| law | case | Γk | converged | diverged | \\|x - xd\\| at 20 s, median / max (mm) |")
    lines.append("|---|---|---|---|---|---|")
    for (law, case, m), rs in sorted(by.items(), key=lambda kv: (kv[0][0], kv[0][1],
                                                                  int(kv[0][2][1:]))):
        errs = sorted(float(r["err_final_m"]) * 1e3 for r in rs
                      if r["err_final_m"] not in ("", "nan"))
        conv = sum(r["outcome"] == "converged" for r in rs)
        div = sum(r["outcome"] == "diverged" for r in rs)
        lines.append(f"| ({law}) | {case} | {m[1:]} x paper | {conv}/{len(rs)} | {div} | "
                     f"{errs[len(errs) // 2]:.2f} / {errs[-1]:.2f} |")
    return "\n".join(lines)


def gamma_k_section():
    """The side experiment of ajfmu.gamma_k_probe, if it has been run."""
    if not (OUT / "gamma_k_runs.csv").exists():
        return ("*Faster kinematic adaptation: run `ajfmu gamma-k-probe` and regenerate this report (`scripts/robustness "
                "--report-only`) for the table.*")
    return f"""**Faster kinematic adaptation (side experiment).**
`ajfmu gamma-k-probe`: the robust setting with Γk
multiplied by 1, 2, 4, 8, on every {GAMMA_K_EVERY}th pose of the grid (25 poses per law and case),
native runner, h = 1 ms, 20 A:

{gamma_k_summary_table()}

This probe was run before the rule existed, to see whether the kinematic adaptation is
what leaves the error: it is (every pose below 3 mm from 2-8 times the paper's Γk in case 1
and 8 times in case 2). The study does not pick Γk from this table: the setting
robust_gk takes it from the rule of docs/design.md ("A rule for Γk"), which does not look
at any outcome."""


def reused_note():
    if not REUSED.exists():
        return ""
    n, src = REUSED.read_text().split(maxsplit=1)
    return (f" The {n} runs of the paper setting on the pose grid were not rerun: they were "
            f"copied from an earlier run of this study (`--reuse-paper-grid`, {src.strip()}); "
            "no option and no change since touches them (the defaults give u bit for bit).")


# --- every robot of robots/robots.txt (issue 18) ----------------------------------------

# Points per joint of the candidate pose grid (over each joint's URDF position range,
# [-π, π) for a revolute joint without limits), before the pose rule (ajfmu.pose_rule)
# keeps those whose whole reference disc the nominal arm can follow. Odd for the 3-joint
# arms so that the middle of every range is a candidate: with 4 points no candidate of
# Scara3's quill (stroke [-0.2, 0] m) lies in [-0.12, -0.08] m, the only starts from which
# its vertical circle (radius 0.08 m) stays in the stroke.
ARM_POINTS = {2: 8, 3: 5}
ARM_POINTS_DEFAULT = dict(ARM_POINTS)


def arms_dir():
    """The robots' sweep data: out/robustness/arms-<N:G,...>/ (the grid in the name, so that
    a resumed sweep never mixes two grids)."""
    rule = "" if ARM_POSE_RULE["rule"] == "nominal" else "-" + ARM_POSE_RULE["rule"]
    return OUT / f"arms-{arm_grid_name()}{rule}"


ARM_BOX = 0.5
ARM_RULES = (f"blend_time = {BLEND_TIME:g} s (the smooth start); the ϕ̂k box "
             f"[ϕ̂k(0) - {ARM_BOX:g} |ϕ̂k(0)|, ϕ̂k(0) + {ARM_BOX:g} |ϕ̂k(0)|] per entry "
             "(it contains the true offsets whenever the nominal description is within "
             f"{ARM_BOX * 100:.0f} % of them; the true arms of robots/true/ are 1/1.2 of it); "
             "the FMUs' own default step and current limit u_max; every other value as in "
             "the default setting")


def _urdf_joints(urdf):
    import xml.etree.ElementTree as ET
    out = {}
    # the robot's own joints only: a <transmission> names them too (without type or limits)
    for j in ET.parse(urdf).getroot().findall("joint"):
        lim = j.find("limit")
        lo = hi = None
        if lim is not None and lim.get("lower") is not None and lim.get("upper") is not None:
            lo, hi = float(lim.get("lower")), float(lim.get("upper"))
        out[j.get("name")] = (j.get("type"), lo, hi)
    return out


def chain_eval(urdf, tip, task, qs, options=()):
    """chain-eval on the chain of `urdf` (with the packer's sub-chain `options`)."""
    import json
    import subprocess
    states = [{"q": list(q), "qd": [0.0] * len(q), "qdd": [0.0] * len(q),
               "tau": [0.0] * len(q)} for q in qs]
    exe = ROOT / "target" / "release" / "chain-eval"
    out = subprocess.run([str(exe), "--urdf", str(urdf), "--tip", tip, "--task", task,
                          *options],
                         input=json.dumps(states), capture_output=True, text=True, check=True)
    return json.loads(out.stdout)


def arm_candidates(name):
    """[(pose index, θ(0))]: the grid over the true arm's joint ranges (ARM_POINTS per
    joint, θ_i = lo + (hi - lo)(k + 1/2)/points), before the pose rule."""
    import itertools
    from ajfmu.robots import ROBOTS
    robot = ROBOTS[name]
    probe = chain_eval(robot.plant_urdf, robot.tip, robot.task, [[0.0] * robot.n],
                       robot.options)
    joints = _urdf_joints(robot.plant_urdf)
    axes = []
    g = ARM_POINTS[robot.n]
    for jn in probe["joints"]:
        kind, lo, hi = joints[jn]
        if lo is None:
            if kind != "revolute" and kind != "continuous":
                raise ValueError(f"{robot.plant_urdf}: prismatic joint {jn} has no limits")
            lo, hi = -math.pi, math.pi
        axes.append([lo + (hi - lo) * (k + 0.5) / g for k in range(g)])
    return list(enumerate(list(q) for q in itertools.product(*axes)))


_VERDICTS = {}


def arm_pose_verdicts(name):
    """[(pose index, θ(0), true x(0), verdict on the nominal arm, verdict on the true
    arm)] for every candidate: ajfmu.pose_rule on the controller's circle, decided from the
    nominal URDF (the verdict on the true arm, the plant's URDF with the circle centred on
    its own x(0), is a diagnostic only, taken for the kept poses of the arms whose plant is
    not the nominal arm; else None). x(0) from chain-eval on the plant's URDF."""
    from ajfmu import pose_rule
    from ajfmu.robots import ROBOTS
    key = (name, tuple(sorted(ARM_POINTS.items())))
    if key in _VERDICTS:
        return _VERDICTS[key]
    robot = ROBOTS[name]
    cands = arm_candidates(name)
    states = chain_eval(robot.plant_urdf, robot.tip, robot.task, [q for _, q in cands],
                        robot.options)["states"]
    radius, a, b = pose_rule.controller_circle(robot.controller_fmu)
    nominal = pose_rule.NominalKinematics(robot)
    true = (pose_rule.NominalKinematics(robot, robot.plant_urdf)
            if robot.plant_urdf != robot.urdf else None)
    out = []
    for (k, q), st in zip(cands, states):
        v = pose_rule.check(nominal, q, radius, a, b)
        vt = pose_rule.check(true, q, radius, a, b) if true and v.kept else None
        out.append((k, q, st["x"], v, vt))
    _VERDICTS[key] = out
    return out


def phi_k_uncertainty(controller_fmu):
    """U of a generated controller (resources/robot.json: the packer's
    --phi-k-uncertainty)."""
    import json
    import zipfile
    with zipfile.ZipFile(controller_fmu) as z:
        return float(json.loads(z.read("resources/robot.json"))["phi_k_uncertainty"])


_SCALED = {}


def arm_pose_scaled_verdicts(name):
    """{pose index: (verdict on the arm scaled 1 - U, on the arm scaled 1 + U)} for the
    poses the rule keeps: the packer's default-circle rule checks these two arms beside
    the nominal one (docs/robot-controller.md); a diagnostic of how far the kept poses
    are from the rule's edges under the model's own stated uncertainty U."""
    from ajfmu import pose_rule
    from ajfmu.robots import ROBOTS
    key = (name, tuple(sorted(ARM_POINTS.items())))
    if key in _SCALED:
        return _SCALED[key]
    robot = ROBOTS[name]
    u = phi_k_uncertainty(robot.controller_fmu)
    radius, a, b = pose_rule.controller_circle(robot.controller_fmu)
    arms = [pose_rule.NominalKinematics(robot, scale=s) for s in (1 - u, 1 + u)]
    _SCALED[key] = {k: tuple(pose_rule.check(arm, q, radius, a, b) for arm in arms)
                    for k, q, _, v, _ in arm_pose_verdicts(name) if v.kept}
    return _SCALED[key]


def first_arm_pose(name):
    """The first candidate the pose rule keeps, (pose index, θ(0), x(0)), without
    judging the rest of the grid."""
    from ajfmu import pose_rule
    from ajfmu.robots import ROBOTS
    robot = ROBOTS[name]
    radius, a, b = pose_rule.controller_circle(robot.controller_fmu)
    nominal = pose_rule.NominalKinematics(robot)
    for k, q in arm_candidates(name):
        if pose_rule.check(nominal, q, radius, a, b).kept:
            x = chain_eval(robot.plant_urdf, robot.tip, robot.task, [q],
                           robot.options)["states"][0]["x"]
            return k, q, x
    raise ValueError(f"{name}: the pose rule keeps no candidate")


# The pose rule of the robots' grid (--pose-rule): "nominal", the rule of ajfmu.pose_rule on
# the nominal arm; "three-arms", the same on the arms with offsets x (1 - U) and x (1 + U)
# too (the packer's default-circle rule; proposed after the nominal rule's runs were seen,
# docs/robustness.md).
ARM_POSE_RULES = ("nominal", "three-arms")
ARM_POSE_RULE = {"rule": "nominal"}


def arm_poses(name):
    """[(pose index, θ(0), x(0))]: the candidates the pose rule keeps (arm_pose_verdicts;
    with ARM_POSE_RULE three-arms, those the scaled arms pass too), x(0) the true tip
    position."""
    kept = [(k, q, x) for k, q, x, v, _ in arm_pose_verdicts(name) if v.kept]
    if ARM_POSE_RULE["rule"] == "three-arms":
        scaled = arm_pose_scaled_verdicts(name)
        kept = [p for p in kept if all(v.kept for v in scaled[p[0]])]
    return kept


def arm_start_values(name):
    """The default setting of robot `name`: every parameter at its default (issue 22: the
    circle centred on the measured start) and the KT change 1 -> 1.6 -> 2.5 of
    robot_loops, without a start pose."""
    from ajfmu import robot_loops
    from ajfmu.robots import ROBOTS
    return {}, robot_loops.kt_change(ROBOTS[name].n)


def arm_box(controller_fmu):
    from ajfmu.cosim import load_fmu
    md = load_fmu(controller_fmu)[1]
    box = {}
    for v in md.modelVariables:
        if v.name.startswith("phi_k_hat0["):
            i = v.name[len("phi_k_hat0"):]
            x = float(v.start)
            box[f"phi_k_min{i}"] = x - ARM_BOX * abs(x)
            box[f"phi_k_max{i}"] = x + ARM_BOX * abs(x)
    return box


def arm_runs(name):
    from ajfmu import robot_loops
    from ajfmu.robots import ROBOTS, vector_names
    robot = ROBOTS[name]
    h = float(robot_loops.default_experiment(robot.controller_fmu)[2])
    c0, p0 = arm_start_values(name)
    box = arm_box(robot.controller_fmu)
    runs = []
    for k, q, x in arm_poses(name):
        p = {**p0, **dict(zip(vector_names("theta0", robot.n), q))}
        c = {**c0, **dict(zip(vector_names("circle_center", len(x)), x))}
        runs.append(study_runs.Run(f"arm|{name}|default|{k}", h, T_END, c, p))
        runs.append(study_runs.Run(f"arm|{name}|robust|{k}", h, T_END,
                                   {**c, "blend_time": BLEND_TIME, **box}, p))
    return runs


def study_robots():
    """The robots of robots/robots.txt the arm study covers: all of them, the sub-chains of
    real arms (UR5, Panda3: the packer's --joints options, passed to chain-eval) too."""
    from ajfmu.robots import ROBOTS
    return dict(ROBOTS)


def run_arms(jobs):
    """Runs every robot's pose grid; writes out/robustness/arms.csv (with the start pose
    and position of each run)."""
    t = time.time()
    rows = []
    for name, robot in study_robots().items():
        runs = arm_runs(name)
        res = study_runs.run_study(runs, robot.controller_fmu, robot.plant_fmu,
                                   arms_dir() / name, jobs)
        for r in runs:
            s = res[r.id]
            s["theta0"] = " ".join(repr(v) for k, v in r.plant.items() if k.startswith("theta0["))
            s["x0"] = " ".join(repr(v) for k, v in r.controller.items()
                               if k.startswith("circle_center["))
            s["h"] = r.h
            rows.append(s)
    study_runs.write_summaries(rows, OUT / "arms.csv")
    ARMS_RUN.write_text(f"{time.time() - t:.0f} {arm_grid_name()} {jobs} "
                        f"{ARM_POSE_RULE['rule']}\n")
    return OUT / "arms.csv"


ARMS_RUN = OUT / "arms_run.txt"  # wall seconds, grid and jobs of the last run_arms


def arm_grid_name():
    return ",".join(f"{n}:{g}" for n, g in sorted(ARM_POINTS.items()))


def write_arm_pose_table(names, path=OUT / "arm_poses.csv"):
    """Every candidate of every arm with the pose rule's verdict (raw data of the report's
    pose table)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["arm", "pose", "theta0", "kept", "reason", "start_ratio", "min_ratio",
                    "limit_joints", "true_arm_kept", "true_arm_reason"])
        for name in names:
            for k, q, _, v, vt in arm_pose_verdicts(name):
                w.writerow([name, k, " ".join(repr(x) for x in q), v.kept, v.reason,
                            f"{v.start_ratio:.4g}", f"{v.min_ratio:.4g}",
                            " ".join(v.limit_joints), "" if vt is None else vt.kept,
                            "" if vt is None else vt.reason])


def arms_section(path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    rows = list(csv.DictReader(open(path)))
    by = {}
    for r in rows:
        _, name, setting, _ = r["id"].split("|")
        by.setdefault(name, {}).setdefault(setting, []).append(r)
    lines = ["| arm | setting | h (ms) | poses | converged | bounded | diverged | target (≥ 99 % converged) "
             "| \\|x - xd\\| at 20 s, median / max of the runs reaching 20 s (mm) "
             "| median / max peak \\|u\\| | min σmin(Ĵ) |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    names = sorted(by)
    fig, axes = plt.subplots(len(names), 2, figsize=(7.0, 3.0 * len(names)), squeeze=False)
    colors = {"converged": "#2a9d3f", "bounded": "#e9c46a", "diverged": "#c1121f"}
    for a, name in enumerate(names):
        for b, setting in enumerate(("default", "robust")):
            items = by[name].get(setting, [])
            n = len(items)
            oc = [r["outcome"] for r in items]
            ok = [r for r in items if r["outcome"] != "diverged"]
            errs = [float(r["err_final_m"]) * 1e3 for r in ok]
            peaks = [float(r["peak_u_A"]) for r in items]
            sig = [float(r["min_sigma"]) for r in items if r["min_sigma"] not in ("", "nan")]
            conv = oc.count("converged")
            target = "met" if n and conv >= 0.99 * n else "not met"
            err_txt = f"{np.median(errs):.2f} / {np.max(errs):.2f}" if errs else "-"
            lines.append(
                f"| {name} | {setting} | {float(items[0]['h']) * 1e3:g} | {n} | {pct(conv, n)} | "
                f"{pct(oc.count('bounded'), n)} | {pct(oc.count('diverged'), n)} | "
                f"{target if setting == 'robust' else '-'} | {err_txt} | "
                f"{np.median(peaks):.3g} / {np.max(peaks):.3g} A | "
                f"{min(sig):.2g} |" if sig else "- |")
            ax = axes[a, b]
            # the misses drawn last: poses of an axisymmetric arm share (radius, height)
            shown = sorted(items, key=lambda r: r["outcome"] != "converged")
            xs = np.array([[float(v) for v in r["x0"].split()] for r in shown])
            col = [colors[r["outcome"]] for r in shown]
            # planar arms: x1, x2; spatial: the distance from the z axis against z
            if xs.shape[1] == 2:
                ax.scatter(xs[:, 0], xs[:, 1], c=col, s=18)
                ax.set_xlabel("x1(0) (m)")
                ax.set_ylabel("x2(0) (m)")
            else:
                ax.scatter(np.hypot(xs[:, 0], xs[:, 1]), xs[:, 2], c=col, s=18)
                ax.set_xlabel("√(x1² + x2²) at t = 0 (m)")
                ax.set_ylabel("x3(0) (m)")
            ax.set_title(f"{name}, {setting}", fontsize=9)
    fig.suptitle("outcome per start position: green converged (|x - xd| < 3 mm at 20 s), "
                 "yellow bounded, red diverged", fontsize=8)
    fig.tight_layout()
    FIG.mkdir(parents=True, exist_ok=True)
    fig.savefig(FIG / "arm_outcome_maps.png", dpi=80)
    plt.close(fig)
    notes = []
    for name in names:
        for setting in ("default", "robust"):
            items = by[name].get(setting, [])
            div = [r for r in items if r["outcome"] == "diverged"]
            if not div:
                continue
            sd = [float(r["min_sigma"]) for r in div]
            sc = [float(r["min_sigma"]) for r in items if r["outcome"] == "converged"]
            notes.append(f"{name} {setting}: {len(div)} of {len(items)} diverge (t = "
                         f"{min(float(r['t_stop']) for r in div):.2f}-"
                         f"{max(float(r['t_stop']) for r in div):.2f} s); min σmin(Ĵ) along "
                         f"these runs median {np.median(sd):.2g}, against {np.median(sc):.2g} "
                         "along the converged ones" if sc else "")
    planar = planar_margins(by)
    run_txt = "run time not recorded"
    if ARMS_RUN.exists():
        sec, grid, jobs, *rule = ARMS_RUN.read_text().split()
        rule = rule[0] if rule else "nominal"
        run_txt = (f"`scripts/robustness --arms-only --jobs {jobs}"
                   + (f" --pose-rule {rule}" if rule != "nominal" else "")
                   + (f" --arm-points {grid}" if grid != ",".join(
                       f"{n}:{g}" for n, g in sorted(ARM_POINTS_DEFAULT.items())) else "")
                   + f"`: {len(rows)} runs of {T_END:g} s in {float(sec):.0f} s wall on 2 cores "
                   "shared with other work")
    write_arm_pose_table(names)
    from ajfmu import pose_rule
    return f"""{ARMS_HEADING}

The generated pairs (`<Name>Controller.fmu` from the nominal URDF, `<Name>Plant.fmu` from
the true arm of robots/true/; UR5 and Panda3, the 3-joint sub-chains of the real arms, have
no true arm there: their plant is the nominal arm), through the same runner and sweep
({run_txt}; python/ajfmu/robustness.py `run_arms`). Raw data: out/robustness/arms.csv (one
row per run), out/robustness/arm_poses.csv (the pose rule's verdict on every candidate).

**Initial poses.** Candidates: a grid of {", ".join(f"{g} points per joint for {n} joints" for n, g in sorted(ARM_POINTS.items()))}
over each joint's range in the URDF (θ_i = lo + (hi - lo)(k + 1/2)/points), θ̇(0) = 0
(odd for 3 joints, so that the middle of each range is a candidate: with 4 points no
candidate of Scara3's quill lies in the band from which its vertical circle stays in the
stroke). A candidate is in the grid only if the nominal arm (the controller's URDF: the
model a user has before any run) can follow the whole reference from it, decided by the
rule of python/ajfmu/pose_rule.py before any run: the controller's circle is centred on
the start position, and the reference (with the smooth start's blend, or with the jump
without it) never leaves the disc of radius r about it (r = circle_radius of the FMU, the
plane of circle_axis_a, circle_axis_b); inverse kinematics continued from θ(0) along
{pose_rule.ANGLES} rays of that disc at {pose_rule.LEVELS} radii each (every point to
{pose_rule.IK_TOL:g} m) must converge everywhere, stay inside every joint's URDF range, and keep
σmin(J) ≥ {pose_rule.SINGULAR_RATIO:g} σmax(J) along the whole path, the start included (Pinocchio's J
of the nominal chain). For a planar 2R arm this is the annulus |l1 - l2| + m_in ≤ d - r,
d + r ≤ l1 + l2 - m_out (d the circle centre's distance from the base; m_in, m_out where
σmin/σmax falls to {pose_rule.SINGULAR_RATIO:g}: 12 mm and 26 mm for the paper's arm), checked in
tests/python/test_pose_rule.py against that closed form.

{arm_pose_table(names)}

{ARM_POSE_WHY}

- **default**: every parameter at the FMUs' defaults (issue 22: the circle centred on the
  measured start, the current limit u_max from the URDF's `<limit effort>`) at their
  default step, with robot_loops' KT change 1 -> 1.6 -> 2.5 at 5 s and 13 s (above the
  controller's K = 1).
- **robust**: {ARM_RULES}.

{chr(10).join(lines)}

![outcome maps of the robots](robustness/arm_outcome_maps.png)

**What the numbers say.** {"; ".join(n for n in notes if n) or "no run diverges"}.
{planar}
Both settings on the kept poses that the arms with offsets x (1 - U) and x (1 + U) pass
too (the packer's default-circle rule checks those two arms beside the nominal one):
{scaled_subset_text(by)}.

{ARM_RESULT_WHY if ARM_POSE_RULE["rule"] == "nominal" else ""}
"""


def arm_pose_table(names):
    """The pose rule's verdicts per arm (markdown)."""
    from ajfmu import pose_rule
    from ajfmu.robots import ROBOTS
    lines = ["| arm | candidates | kept | left out: " + " | left out: ".join(pose_rule.REASONS)
             + " | kept poses the true arm passes too | kept poses the arms with offsets "
             "x (1 - U) and x (1 + U) pass too |",
             "|---|---|---|" + "---|" * len(pose_rule.REASONS) + "---|---|"]
    for name in names:
        vs = arm_pose_verdicts(name)
        kept = [vt for *_, v, vt in vs if v.kept]
        cells = []
        for reason in pose_rule.REASONS:
            sel = [v for *_, v, _ in vs if v.reason == reason]
            joints = collections.Counter(j for v in sel for j in v.limit_joints)
            cells.append(f"{len(sel)}" + (" (" + ", ".join(f"{j}: {c}" for j, c in
                                                            sorted(joints.items())) + ")"
                                          if reason == pose_rule.LIMIT and joints else ""))
        true_txt = ("- (the plant is the nominal arm)" if all(vt is None for vt in kept)
                    else f"{sum(vt.kept for vt in kept)} of {len(kept)}")
        scaled = arm_pose_scaled_verdicts(name)
        u = phi_k_uncertainty(ROBOTS[name].controller_fmu)
        both = sum(lo.kept and hi.kept for lo, hi in scaled.values())
        lines.append(f"| {name} | {len(vs)} | {len(kept)} | " + " | ".join(cells)
                     + f" | {true_txt} | {both} of {len(kept)} (U = {u:g}) |")
    return "\n".join(lines)


def scaled_subset_text(by):
    """Both settings' convergence on the kept poses that the arms scaled 1 -/+ U pass too
    (arm_pose_scaled_verdicts), per arm, from the runs already made."""
    out = []
    for name in sorted(by):
        scaled = arm_pose_scaled_verdicts(name)
        txt = []
        for setting in ("default", "robust"):
            sub = [r for r in by[name].get(setting, [])
                   if all(v.kept for v in scaled[int(r["id"].split("|")[3])])]
            conv = sum(r["outcome"] == "converged" for r in sub)
            txt.append(f"{setting} {conv}/{len(sub)} ({pct(conv, len(sub))})")
        out.append(f"{name} " + ", ".join(txt))
    return "; ".join(out)


# The reading of arm_pose_table's numbers (written after the rule was run; the numbers in
# the table are generated from the rule).
ARM_POSE_WHY = """What the rule leaves out is the arms' workspace geometry (each candidate's θ(0) and
reason: out/robustness/arm_poses.csv; the singular joint angles below are the zeros of
σmin/σmax of pose_rule.NominalKinematics over one joint, the others fixed):

- Planar2R: the tip reaches an annulus of 0.117-0.737 m, its edges the singular elbow
  angles θ2 = -9.5° (stretched; the tool's offset of 9.5°) and 170.5° (folded); the circle's
  radius is 0.074 m. θ2(0) = -22.5° starts 13° from the stretched elbow (8 poses);
  θ2(0) = 22.5° and 157.5° put the disc across the outer and the inner edge (16);
  θ2(0) = -67.5° brings it within the 26 mm margin of the outer edge (8); the folded
  θ2(0) = -157.5° with θ1(0) = ±157.5° swings θ1 past the URDF's ±π (2).
- Scara3: the circle is vertical (circle_axis_a = z, radius 0.08 m) and the quill's stroke
  is [-0.2, 0] m, so only the quill start -0.1 m of the five candidates keeps it in the
  stroke (the 76 joint-limit poses, all on the quill); θ2(0) = 0 is the stretched arm
  (25); at θ1(0) = -1.16, θ2(0) = 1.04 rad the circle's horizontal axis points outward
  and the disc leaves the reach (5).
- Puma3: the elbow is singular at q3 = -1.52 rad (stretched; q1 = 0, q2 = 0.3 rad); the
  starts q3(0) = -1.885 and -0.942 rad lie 0.36 and 0.58 rad from it (all 25 of the first
  start too close, all 25 of the second reach it along the disc); the other 28 of those two
  reasons start at q3(0) = 1.885 (18), 0 (5) or 0.942 rad (5), near the arm's other
  singular sets (σmin/σmax = 0 also at q3 = 1.01 and 1.62 rad for q1 = 0, q2 = 0.3 rad).
  Every kept pose starts at q3(0) = 0 or 0.942 rad.
- UR5: the elbow is singular at q3 = 0 (stretched; the 25 starts there) and nearly so
  folded (σmin/σmax down to 0.035 near q3 = ±2.84 rad: 12 of the starts at ±2.513 rad).
- Panda3: its elbow (panda_joint4) is singular near -0.47 rad (stretched, with the link
  offsets); the candidates -0.37 and -0.97 rad are 0.1 and 0.5 rad from it (50 of the 55
  starts too close); 5 more start at -2.772 rad, the folded end of the range."""

# The reading of the robots' results (written after the runs; the numbers are generated).
ARM_RESULT_WHY = """**The misses, and a margin.** On the grid of the rule (the nominal arm), the target is
met for Planar2R, Scara3 and UR5 (100 %) and missed for Panda3 (3 of 65 poses diverge,
at t = 0.78-2.39 s, in both settings) and Puma3 (1 of 37 stays bounded, 3.15 and 3.80 mm
at 20 s). All four start near a joint limit that the nominal disc just stays clear of
(out/robustness/arm_poses.csv and `arm_pose_scaled_verdicts`): Panda3's three start with
panda_joint4 at -2.77 rad, the folded end of its range [-3.07, -0.07] rad (with
panda_joint2 at -1.41 rad), where the disc's path keeps σmin/σmax at only 0.10-0.12,
and they diverge in the start transient, while the arm is not yet on the reference: the
plant discards a step (`plant: fmi2DoStep(0.779, 0.001): Discard` from ajfmu-run for the
first; the plant discards on a joint rate beyond max_joint_rate, the URDF's velocity
limit, or a non-finite state, and which of the two it was is not examined); Puma3's starts at q = [0, -1.536, 0.942] rad, where the true arm
(robots/true/, offsets 1/1.2 of the nominal) would take the shoulder out of its range
along the disc, which the nominal model cannot see. The arm with offsets x (1 - U)
leaves a joint range on all four (panda_joint4, shoulder): the rule with the packer's
three arms (nominal, x (1 - U), x (1 + U), U = 0.3 from the FMUs' resources/robot.json;
the packer's own test that an arm follows its default circle, docs/robot-controller.md,
"default circle", written for issue 22) leaves every one of them out, and on the poses it
keeps every arm converges in both settings (the line above). That rule was applied here
after the runs of the nominal rule had been seen: its 100 % is a result on the same runs,
not a prediction made before them; it costs 24 of Panda3's 65 kept poses, 7 of
Planar2R's 30, 10 of Puma3's 37, 2 of Scara3's 12 and 23 of UR5's 88 (all of which but
the four converge). `scripts/robustness --arms-only --pose-rule three-arms` runs the grid
of that rule alone (data in out/robustness/arms-2:8,3:5-three-arms/)."""


def planar_margins(by):
    """For the planar arms (two joints, task xy): the reach r(θ2) = |x| of the true arm
    (chain-eval, 3600 values of θ2) and, per pose, the margin min(r_max - r0, r0 - r_min)
    against the controller's circle radius: the runs whose circle leaves the annulus."""
    from ajfmu.cosim import load_fmu
    from ajfmu.robots import ROBOTS
    out = []
    for name, settings in sorted(by.items()):
        robot = ROBOTS[name]
        if robot.n != 2 or robot.task != "xy":
            continue
        th2 = np.linspace(-math.pi, math.pi, 3600, endpoint=False)
        st = chain_eval(robot.plant_urdf, robot.tip, robot.task, [[0.0, t] for t in th2])
        reach = np.array([np.hypot(*s["x"]) for s in st["states"]])
        radius = next(float(v.start) for v in load_fmu(robot.controller_fmu)[1].modelVariables
                      if v.name == "circle_radius")
        for setting in ("default", "robust"):
            items = settings.get(setting, [])
            leave = div_leave = div = conv_inside = 0
            for r in items:
                x0 = [float(v) for v in r["x0"].split()]
                r0 = math.hypot(*x0)
                if min(reach.max() - r0, r0 - reach.min()) < radius:
                    leave += 1
                    div_leave += r["outcome"] == "diverged"
                else:
                    conv_inside += r["outcome"] == "converged"
                div += r["outcome"] == "diverged"
            out.append(f"{name} {setting}: the true arm reaches {reach.min():.3f}-"
                       f"{reach.max():.3f} m from its base, the default circle's radius is "
                       f"{radius:.3g} m; on {leave} of the {len(items)} poses the circle "
                       f"leaves that annulus, and {div_leave} of the {div} diverging runs are "
                       f"among them; of the other {len(items) - leave} poses {conv_inside} "
                       "converge.")
    return " ".join(out)


REMEDIES_TABLE = OUT / "remedies.md"  # written by ajfmu.remedy_study


def remedies_section():
    """The report's section (docs/robustness.md, "Remedies"), with the last table of main
    (out/robustness/remedies.md) if there is one."""
    from ajfmu import robust_settings as rs
    table = REMEDIES_TABLE.read_text() if REMEDIES_TABLE.exists() else (
        "(not run: `PYTHONPATH=python .venv/bin/python -m ajfmu.remedy_study`)\n")
    return f"""**Remedies of the kinematic adaptation (issue 18).** Two controller options, both
off by default (0: the paper's results stay bit for bit), one implementation for the
paper's controller and every generated one (src/robust.rs, generic over the size of ϕ̂k):

- `kinematic_normalisation` c: the normalised gradient law of Ioannou & Sun (Robust
  Adaptive Control, 1996, ch. 4), dϕ̂k/dt = Γk Ykᵀ(φΔẋ + Δx) / (1 + c |Yk|²). Why: the
  runaways above start in the first seconds, while |θ̇r| (so Yk, so the adaptation rate
  γ |Yk|²) is many times the circle's; the normalisation bounds the rate by
  |Γk| |e| / (2 √c) whatever the regressor, and leaves (24) nearly as it is while
  |Yk|² ≪ 1/c. Rule: c such that the rate stays within {100 * rs.NORMALISATION_LOSS:g} % of (24) along the
  circle, 1/(1 + c max|Yk(θd, θ̇d)|²) = {1 - rs.NORMALISATION_LOSS:g} (nominal arm, θd by inverse kinematics
  of the circle): c = {rs.rule_normalisation():.4g} s²/rad²; and Γk from the Γk rule applied to the
  normalised law (σ̄² the smallest eigenvalue of mean(YkᵀYk/(1 + c|Yk|²)) in place of
  mean(YkᵀYk)): Γk = {rs.rule_gamma_k_normalised(1):.4g} I (case 1), {rs.rule_gamma_k_normalised(2):.4g} I (case 2).
- `det_J_hat_min` δ: a gradient projection (Ioannou & Sun, Sec. 4.4) onto
  {{ϕ̂k : |det Ĵ(θ, ϕ̂k)| ≥ δ}} at the current θ: while |det Ĵ| ≤ δ, the part of dϕ̂k/dt
  along Γk ∇|det Ĵ| that would decrease |det Ĵ| is removed (after the box; entries the
  box stopped stay 0). Why: adaptive Jacobian control assumes Ĵ invertible along the run
  (Cheah, Liu & Slotine, IEEE TAC 51(6), 2006, keep it so by a projection); near
  det Ĵ = 0, Ĵ⁻¹ in (16), (17) grows without bound. Rule: δ = {rs.DET_FLOOR_SHARE:g} x the smallest
  |det J| of the nominal arm along the circle: δ = {rs.rule_det_floor():.4g} m². It cannot stop θ itself
  from taking det Ĵ through 0: the estimate's singular set, θ2 = atan2(-ϕ̂k3, ϕ̂k2), is not
  the arm's (with ϕ̂k(0) at θ2 = -41°, the true arm's at -9.5°), and a start between the
  two (θ2(0) = -27° on the grid) begins with det Ĵ and det J of opposite signs.

Neither rule looks at a run. The robust_gk setting with them, on the 400-pose grid:

{table}"""


def report(path, seconds):
    rows = load(path)
    table, by, verdicts = grid_table(rows)
    maps(by)
    steps, pred, online, robust_1ms = step_section(rows)
    robust_bounds = [(p[2], p[3], p[1], r) for r in rows for p in [r["id"].split("|")]
                     if p[0] == "step" and p[1].startswith("robust") and p[4] == repr(1e-3)]
    limit = [r for r in rows if r["id"].startswith("limit|")]
    n1, n2 = robust_n(1), robust_n(2)
    target = []
    for law in ("22", "42"):
        for case in ("1", "2"):
            c, n = verdicts[("robust", law, case)]
            cg, ng = verdicts[("robust_gk", law, case)]
            target.append(f"| ({law}) | {case} | {pct(c, n)} ({c}/{n}) | "
                          f"{'met' if c >= 0.99 * n else 'not met'} | "
                          f"{pct(cg, ng)} ({cg}/{ng}) | {'met' if cg >= 0.99 * ng else 'not met'} | "
                          f"{pct(*verdicts[('paper', law, case)])} |")
    g1, g2 = gamma_k_rule.gamma_k(3.2, 0.11), gamma_k_rule.gamma_k(3.5, 0.11)
    text = f"""# Robustness study

Generated by `scripts/robustness` (python/ajfmu/robustness.py through `scripts/sweep`
and the native runner ajfmu-run: the packaged AdaptiveJacobianController.fmu and
PlanarArmPlant.fmu, Gauss-Seidel over the `fmi` crate, {len(rows)} runs of {T_END:g} s,
{"run time not recorded" if math.isnan(seconds) else f"in {seconds:.0f} s"} on 2 cores shared with other work). Raw data: out/robustness/runs.csv (one row per run).{reused_note()}

Outcome of a run: **diverged** when a component refused a step (non-finite values, or a
joint rate beyond the plant's max_joint_rate); **converged** when |x - xd| < 3 mm at
20 s (true x of the plant against the controller's reference, the paper's circle);
**bounded** otherwise. RMSE per coordinate of x - xd over 0-20 s sampled every 1 ms,
with the controller's own xd (the runner's e; with the smooth start that is the blend
into the circle over the first {BLEND_TIME:g} s, so the distance from a start pose to the
circle does not enter it: until issue 18 the study's own driver measured it against the
circle itself, hence RMSEs of 75-95 mm for the robust settings then against 6-15 mm now;
the outcomes and the final errors do not depend on this). Peak |u| over all steps, min
|det Ĵ(θ(t_k), ϕ̂k(t_k))| over the 1 ms samples (python/ajfmu/study_runs.py).

## Settings

- **paper**: the paper's gains and initial estimates (control-law.md), h = 0.1 ms, no
  option.
- **robust**: {ROBUST_RULES}. This gives n = {n1} in case 1 (ϕ̂a(0) = [{1 - n1}, {1 - n1}],
  or Kr = {3.5 * n1:g} for (42)) and n = {n2} in case 2 (ϕ̂a(0) = [{1 - n2}, {1 - n2}], or
  Kr = {3.5 * n2:g}); the paper's gain is n ≈ [20, 17] for (22) and n = 1 for (42).
- **robust_gk**: {GK_RULE}: Γk = {g1["gamma"]:.2f} I in case 1 ({g1["gamma"] / 2.8:.2f} times the
  paper's 2.8) and {g2["gamma"]:.2f} I in case 2 ({g2["gamma"] / 2.5:.2f} times the paper's 2.5), from
  α, φ, the circle and the nominal kinematics only (smallest eigenvalue of the averaged
  regressor Gram matrix σ̄² = {g1["sigma2_min"]:.4f} (rad/s)², critical κ* = {g1["kappa"]:.3f} / {g2["kappa"]:.3f},
  double root {g1["double_root"]:.2f} / {g2["double_root"]:.2f} s⁻¹; `ajfmu gamma-k-rule`).
- **robust_noise0.5mm / robust_noise2mm**: robust, with Gaussian noise of standard
  deviation 0.5 mm / 2 mm on each coordinate of the measured x (seeded per run); θ, θ̇, ẋ
  exact.
- **robust_delay1**: robust, with every measurement one communication step (1 ms) old.
- **robust_gk_noise0.5mm, robust_gk_noise2mm, robust_gk_delay1**: the same on robust_gk.
- The noise and delay variants are run in case 1 on every other pose of the grid
  (10 x 10 = 100 poses), to keep the study within minutes on a shared machine.

Initial poses: a {GRID} x {GRID} grid, θ1(0) = -π + 2π i/{GRID}, θ2(0) = -π + 2π (j + 1/2)/{GRID},
θ̇(0) = 0 (the arm's true ϕk; the controller starts from ϕ̂k(0) = [0.26, 0.08, 0.07]).
On this grid |sin θ2(0)| ≥ sin(π/{GRID}) = {math.sin(math.pi / GRID):.3f}, so every pose counts
for the target.

## Targets

With the robust options at h = 1 ms and |u| ≤ 20 A, at least 99 % of the poses with
|sin θ2(0)| ≥ 0.1 converge:

| law | case | converged (robust) | target | converged (robust_gk) | target | paper setting, same poses |
|---|---|---|---|---|---|---|
{chr(10).join(target)}

**robust** (the paper's Γk): {verdict_text(rows, "robust")}.

**robust_gk** (Γk from the rule): {verdict_text(rows, "robust_gk")}.

{gk_verdict(rows, verdicts)} {GK_WHY}

{gamma_k_section()}

{remedies_section()}
## Pose grid

{table}

![outcome maps](robustness/outcome_maps.png)

![final error, robust setting](robustness/robust_final_error.png)

## Communication step

At the paper's start pose θ(0) = [π/2, π/6], h in ms; c converged, b bounded, d diverged.

{steps}

The step-size bounds (docs/design.md, "Step-size check") against the measured boundary of
the paper setting. **h\\* at init** is the controller's check (the sliding loop at
initialization, KT at the case's largest value: case 1 diag(1.2, 1), case 2 diag(4, 3)),
recomputed here in numpy from the same formula. **b** is the along-run bound of the start
transient (python/ajfmu/step_modes.py on the Python twins of both FMUs): the minimum over
the first {T_TRANSIENT:g} s of a run at step h of 2 Re λ/|λ|² for the eigenvalues λ of
(I - ∂θ̇(t+h)/∂θ̇(t))/h of the one-step map, taken at the largest h of the sweep with
b(h) ≥ h (self-consistent: the transient itself depends on h). The prediction is
min(h\\*, b); the last column checks it against the measured boundary, given as the interval
(largest h reaching 20 s below every diverging h, smallest diverging h]:

{pred}

**The FMU's online step-size check** (docs/design.md, "Online step-size check"; option
`step_check = online`, which the study turns on for every run): the
controller's output `step_bound`, the bound from the current estimates and state at every
step, recorded by the runner along the same runs (its minimum over the run, and the first
time it fell below h, which is when the FMU logs its one logStepSize warning), with
step_check_KT set by the runner (its option kt_from_plant) to the KT in effect at every step (the parameter is
tunable; without it the check takes the case's largest KT and is conservative by up to
KT_max / KT(t) = 3.3 while KT is small). The bound
is read along the largest h whose run reaches 20 s below every diverging h, so the
divergence itself never enters it; for (42) case 1, which diverges at every h by the
collapse of ϕ̂k, along the largest h that does not diverge within the first {T_TRANSIENT:g} s, against
that start-transient boundary:

{online}

The robust setting at h = 1 ms: {"; ".join(f"({law}) case {case}: {r['outcome']}, |x - xd| at 20 s = {r['err_final_m'] * 1e3:.2f} mm, peak |u| = {r['peak_u_A']:.3g} A, step-size warnings: {r['warning_steps']}" for law, case, r in robust_1ms)}; its smallest online bound along these runs: {", ".join(f"({law}) case {case} {name}: {r['min_step_bound_s'] * 1e3:.3g} ms" for law, case, name, r in robust_bounds)}.

## Current limit alone

The paper setting at its start pose with only u_max = {U_MAX:g} A added:
{"; ".join(f"case {r['id'].split('|')[3]}: {r['outcome']}, |x - xd| at 20 s = {r['err_final_m'] * 1e3:.2f} mm, peak |u| = {r['peak_u_A']:.3g} A" for r in limit)}
(paper setting without the limit: peak |u| of about 1.6e3 A, docs/reproduction.md).
"""
    if (OUT / "arms.csv").exists():
        text += "\n" + arms_section(OUT / "arms.csv")
    DOC.write_text(text)
    print(f"wrote {DOC}")


ARMS_HEADING = "## Every robot of robots/robots.txt"


def report_or_arms_section(seconds_file):
    """The whole report from out/robustness/runs.csv (and arms.csv); without runs.csv (the
    paper arm's study not run here), the robots' section alone, in place of the one in
    docs/robustness.md (everything above it kept as it is)."""
    if (OUT / "runs.csv").exists():
        report(OUT / "runs.csv",
               float(seconds_file.read_text()) if seconds_file.exists() else math.nan)
        return
    section = arms_section(OUT / "arms.csv")
    text = DOC.read_text() if DOC.exists() else ""
    head = text.split(ARMS_HEADING)[0].rstrip("\n")
    DOC.write_text((head + "\n\n" if head else "") + section)
    print(f"wrote the robots' section of {DOC}")


def main(argv=None):
    ap = argparse.ArgumentParser(prog="scripts/robustness", description=__doc__.split("\n\n")[0])
    ap.add_argument("--jobs", type=int, default=2, help="sweep workers (default 2)")
    ap.add_argument("--fmu-dir", help="the paper's FMUs to run (default target/fmu)")
    ap.add_argument("--reuse-paper-grid", metavar="RUNS_CSV",
                    help="copy the paper setting's grid rows from an earlier runs.csv")
    ap.add_argument("--report-only", action="store_true",
                    help="rebuild docs/robustness.md from out/robustness/runs.csv (and arms.csv)")
    ap.add_argument("--arms-only", action="store_true",
                    help="run only the robots' study (out/robustness/arms.csv), then the report")
    ap.add_argument("--arm-points", metavar="N:G,...",
                    help="points per joint of the robots' pose grid for N-joint arms (default "
                         + ",".join(f"{n}:{g}" for n, g in sorted(ARM_POINTS.items()))
                         + "): a reduced grid on a busy machine; its data go to "
                         "out/robustness/arms-<N:G,...>/ and the report says so")
    ap.add_argument("--pose-rule", choices=ARM_POSE_RULES, default="nominal",
                    help="the robots' pose rule: the nominal arm (default), or also the arms "
                         "with offsets x (1 -/+ U) (docs/robustness.md); its data go to "
                         "out/robustness/arms-<grid>-three-arms/")
    ap.add_argument("--paper-only", action="store_true",
                    help="run only the paper arm's study (and the side experiment), then the "
                         "report (with the robots' section if out/robustness/arms.csv exists)")
    a = ap.parse_args(argv)
    ARM_POSE_RULE["rule"] = a.pose_rule
    if a.arm_points:
        ARM_POINTS.update({int(n): int(g) for n, g in
                           (item.split(":") for item in a.arm_points.split(","))})
    t = OUT / "seconds.txt"
    if a.report_only:
        report_or_arms_section(t)
    elif a.arms_only:
        run_arms(a.jobs)
        report_or_arms_section(t)
    else:
        path, seconds = run(a.jobs, a.fmu_dir, a.reuse_paper_grid)
        if not a.paper_only:
            run_arms(a.jobs)
        run_gamma_k_probe(a.fmu_dir, a.jobs)  # the side experiment of the report's "Targets"
        report(path, seconds)


if __name__ == "__main__":
    main()
