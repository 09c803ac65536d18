"""The two studies of issue #3, and docs/reproduction.md.

    ajfmu studies [--out out] [--doc docs/reproduction.md]
        [--driver sweep|fmpy] [--scheduler tcp://HOST:PORT] [--jobs N]

1. Communication step: every law in both cases at h in {1e-3, 5e-4, 2e-4, 1e-4, 5e-5} s:
   does it converge, and how much does the RMSE move.
2. The role of ϕ̂a(0) = [-19, -16]: the proposed law with Γa = 0, with ϕ̂a(0) = 0 and with
   ϕ̂a(0) = 1 - K/KT, and law (42) with Kr multiplied by (1 - ϕ̂a(0)), in both cases.

The runs at h = 1e-4 s of study 1 are the canonical runs of Table 1, so the document also
holds Table 1. Writes out/study_step.{json,md}, out/study_phi_a.{json,md} and regenerates
docs/reproduction.md, including the statements about the paper's claims, which are
derived from the numbers of this run.

Driver (issue 10, item 6): by default every run of both studies is one run of one sweep
spec, out/sweeps/studies.json, executed by `scripts/sweep` (the native runner
`ajfmu-run` on Dask; --scheduler sends it to a cluster); its rows, out/sweeps/studies.csv,
carry the metrics the studies need (runner/src/sim.rs: windowed RMSEs, the 1 ms-sampled
peak |u| and min |det Ĵ|, the estimates at T). `--driver fmpy` runs the same runs through
the fmpy driver (ajfmu.cosim) instead, and `--models python` the Python models (fmpy
driver only); both give the same numbers to about 1e-12 (tests/python/test_studies.py).
"""

import argparse
import csv
import json
import math
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from fmpy.fmi1 import FMICallException

from . import cases, cosim
from .reproduce import PAPER_REDUCTIONS

STEPS = (1e-3, 5e-4, 2e-4, 1e-4, 5e-5)
LAWS = ("proposed", "41", "42")
CASES = (1, 2)
CONVERGED_MM = 3.0  # |x - xd| at 20 s below this: "converged" (the criterion)

COMMAND = "scripts/studies"
SWEEP_DIR = cosim.REPO / "out" / "sweeps"
# RMSE windows of the studies (s): the "error shrinking" test and the 1-20 s RMSE
WINDOWS = ((1.0, 20.0), (5.0, 10.0), (15.0, 20.0))


def classify(result):
    """'diverged', 'converged' (|e(20 s)| < 3 mm and shrinking) or 'bounded'."""
    if result["diverged_at"] is not None:
        return "diverged"
    err = cosim.error_norm_at_end(result)
    shrinking = cosim.rmse_norm(result, 15, 20) < cosim.rmse_norm(result, 5, 10)
    return "converged" if err < CONVERGED_MM * 1e-3 and shrinking else "bounded"


def min_det_jhat(result):
    """Smallest |det Ĵ| = |ϕ̂k1 (ϕ̂k2 s2 + ϕ̂k3 c2)| over the samples (Remark 1 assumes > 0)."""
    pk, t2 = result["phi_k_hat"], result["theta"][:, 1]
    det = pk[:, 0] * (pk[:, 1] * np.sin(t2) + pk[:, 2] * np.cos(t2))
    return float(np.nanmin(np.abs(det)))


def _window(row, a, b):
    return [float(row[f"rmse_x{i}_{a:g}_{b:g}"]) for i in (1, 2)]


def summary_of_row(row):
    """summary() of a run from its CSV row of `ajfmu-run` (same definitions)."""
    ok = row["diverged_at"] == ""
    num = (lambda k: float(row[k])) if ok else (lambda k: None)
    rmse_5_10 = math.hypot(*_window(row, 5.0, 10.0)) if ok else None
    rmse_15_20 = math.hypot(*_window(row, 15.0, 20.0)) if ok else None
    err = num("err_T")
    if not ok:
        status = "diverged"
    else:
        shrinking = rmse_15_20 < rmse_5_10
        status = "converged" if err < CONVERGED_MM * 1e-3 and shrinking else "bounded"
    return {
        "min_abs_det_J_hat": float(row["min_abs_det_J_hat_sampled"]),
        "rmse_1_20": _window(row, 1.0, 20.0) if ok else None,
        "status": status,
        "diverged_at": None if ok else float(row["diverged_at"]),
        "rmse": [num("rmse_x1"), num("rmse_x2")] if ok else None,
        "rmse_5_10": rmse_5_10,
        "rmse_15_20": rmse_15_20,
        "error_at_20s": err,
        "max_abs_u": float(row["max_abs_u_sampled"]),
        "phi_a_hat_end": [num("phi_a_hat1_T"), num("phi_a_hat2_T")] if ok else None,
        "phi_k_hat_end": [num(f"phi_k_hat{i}_T") for i in (1, 2, 3)] if ok else None,
        "wall_time_s": float(row["wall_s"]),
    }


def sweep_spec(runs):
    """The sweep spec whose cases are `runs` (dicts law, case, h, controller_overrides),
    in order: base = the start values of the proposed law in case 1, each case the keys
    whose values differ from it, and its h."""
    csv0, psv0 = cases.start_values("proposed", 1)
    base = {f"controller.{k}": v for k, v in csv0.items()}
    base.update({f"plant.{k}": v for k, v in psv0.items()})
    case_list = []
    for r in runs:
        csv_, psv = cases.start_values(r["law"], r["case"])
        csv_.update(r.get("controller_overrides") or {})
        full = {f"controller.{k}": v for k, v in csv_.items()}
        full.update({f"plant.{k}": v for k, v in psv.items()})
        missing = set(base) - set(full)
        if missing:
            raise ValueError(f"{r}: no start value for {sorted(missing)}")
        case = {"h": r["h"]}
        case.update({k: v for k, v in full.items() if k not in base or base[k] != v})
        case_list.append(case)
    return {"controller": str(cosim.CONTROLLER_FMU.relative_to(cosim.REPO)),
            "plant": str(cosim.PLANT_FMU.relative_to(cosim.REPO)),
            "h": cases.H_CANONICAL, "T": cases.T_END, "coupling": "gauss-seidel",
            "windows": [list(w) for w in WINDOWS], "base": base, "cases": case_list}


def run_sweep(runs, scheduler=None, workers=None):
    """Runs `runs` through scripts/sweep; their summaries, in order."""
    SWEEP_DIR.mkdir(parents=True, exist_ok=True)
    spec_path, out = SWEEP_DIR / "studies.json", SWEEP_DIR / "studies.csv"
    spec_path.write_text(json.dumps(sweep_spec(runs), indent=1) + "\n")
    out.unlink(missing_ok=True)  # the FMUs may have changed since: never resume here
    cmd = [str(cosim.REPO / "scripts" / "sweep"), str(spec_path), "--out", str(out)]
    if scheduler:
        cmd += ["--scheduler", scheduler]
    if workers:
        cmd += ["--workers", str(workers)]
    subprocess.run(cmd, check=True, cwd=cosim.REPO)
    with out.open() as f:
        rows = {int(r["run"]): r for r in csv.DictReader(f)}
    if sorted(rows) != list(range(len(runs))):
        raise RuntimeError(f"{out}: expected runs 0..{len(runs) - 1}, got {sorted(rows)}")
    return [summary_of_row(rows[i]) for i in range(len(runs))]


def summaries(runs, driver, models, jobs, scheduler=None):
    """The summary of every run of `runs` (dicts law, case, h, controller_overrides)."""
    if driver == "sweep":
        return run_sweep(runs, scheduler, jobs)
    specs = [dict(law=r["law"], case=r["case"], h=r["h"], controller=models, plant=models,
                  controller_overrides=r.get("controller_overrides") or {}) for r in runs]
    return [summary(r) for r in cosim.run_many(specs, jobs, progress="studies")]


def summary(result):
    ok = result["diverged_at"] is None
    return {
        "min_abs_det_J_hat": min_det_jhat(result),
        "rmse_1_20": [float(v) for v in cosim.rmse(result, 1.0, 20.0)] if ok else None,
        "status": classify(result),
        "diverged_at": result["diverged_at"],
        "rmse": [float(v) for v in cosim.rmse(result)] if ok else None,
        "rmse_5_10": cosim.rmse_norm(result, 5, 10) if ok else None,
        "rmse_15_20": cosim.rmse_norm(result, 15, 20) if ok else None,
        "error_at_20s": cosim.error_norm_at_end(result) if ok else None,
        "max_abs_u": float(np.nanmax(np.abs(result["u"]))),
        "phi_a_hat_end": [float(v) for v in result["phi_a_hat"][-1]] if ok else None,
        "phi_k_hat_end": [float(v) for v in result["phi_k_hat"][-1]] if ok else None,
        "wall_time_s": result.get("wall_time"),
    }


# ---------------------------------------------------------------------------------------
# Study 1: communication step
# ---------------------------------------------------------------------------------------

def step_runs():
    return [dict(law=law, case=case, h=h) for law in LAWS for case in CASES for h in STEPS]


def step_study(runs, sums):
    rows = []
    for spec, r in zip(runs, sums):
        rows.append({"name": cases.run_name(spec["law"], spec["case"]), "law": spec["law"],
                     "case": spec["case"], "h": spec["h"], **r})
    finest = {(r["law"], r["case"]): r for r in rows if r["h"] == min(STEPS)}
    for r in rows:
        ref = finest[(r["law"], r["case"])]
        if r["rmse"] and ref["rmse"]:
            r["rmse_change_vs_finest_pct"] = [100.0 * (a / b - 1.0)
                                              for a, b in zip(r["rmse"], ref["rmse"])]
        else:
            r["rmse_change_vs_finest_pct"] = None
    return rows


def _f(v, spec=".4f"):
    return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else format(v, spec)


def _status(r):
    if r["status"] == "diverged":
        return f"diverged at {r['diverged_at']:.3f} s"
    return f"{r['status']}, {1e3 * r['error_at_20s']:.2f} mm"


def step_table(rows):
    lines = ["| run | h (s) | outcome, \\|x - xd\\| at 20 s | RMSE x1 (m) | RMSE x2 (m) "
             "| change vs h = 5e-5 (x1, x2) | max \\|u\\| (A) | min \\|det Ĵ\\| (m²) |",
             "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        rm = r["rmse"] or [None, None]
        ch = r["rmse_change_vs_finest_pct"]
        ch = f"{ch[0]:+.3f} %, {ch[1]:+.3f} %" if ch else "-"
        lines.append(f"| {r['name']} | {r['h']:g} | {_status(r)} | {_f(rm[0])} | {_f(rm[1])} "
                     f"| {ch} | {r['max_abs_u']:.3g} | {r['min_abs_det_J_hat']:.2g} |")
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------------------------------
# Study 2: ϕ̂a(0)
# ---------------------------------------------------------------------------------------

K = (0.8, 0.9)
PHI_A0 = (-19.0, -16.0)


def phi_a_variants(case, gamma_a_zero):
    """(label, law, controller overrides) of study 2 for `case`."""
    kt0 = cases.kt_segments(case)[0]
    matched = tuple(1.0 - k / kt for k, kt in zip(K, kt0))
    kr = 3.5
    return [
        ("proposed, paper: ϕ̂a(0) = [-19, -16]", "proposed", {}),
        (f"proposed, Γa = {gamma_a_zero:g} (ϕ̂a frozen at ϕ̂a(0))", "proposed",
         {"Gamma_a[1]": gamma_a_zero, "Gamma_a[2]": gamma_a_zero}),
        ("proposed, ϕ̂a(0) = 0", "proposed", {"phi_a_hat0[1]": 0.0, "phi_a_hat0[2]": 0.0}),
        (f"proposed, ϕ̂a(0) = 1 - K/KT(0) = [{matched[0]:.4f}, {matched[1]:.4f}]", "proposed",
         {"phi_a_hat0[1]": matched[0], "phi_a_hat0[2]": matched[1]}),
        ("(42), paper: Kr = 3.5 I", "42", {}),
        (f"(42), Kr = 3.5 (1 - ϕ̂a(0)) = [{kr * (1 - PHI_A0[0]):g}, {kr * (1 - PHI_A0[1]):g}]",
         "42", {"Kr[1]": kr * (1 - PHI_A0[0]), "Kr[2]": kr * (1 - PHI_A0[1])}),
    ]


def gamma_a_zero_accepted(models):
    """Γa = 0 breaks the design rule 'Γa positive diagonal': does the controller accept it?"""
    csv, _ = cases.start_values("proposed", 1)
    csv.update({"Gamma_a[1]": 0.0, "Gamma_a[2]": 0.0})
    try:
        c = cosim.make_controller(models, csv)
        try:
            c.set_plant_outputs([0.0] * 8)
            c.initialize(0.0)
        finally:
            c.close()
    except (ValueError, cosim.FMIError, FMICallException):  # refused by the rule check
        return False
    return True


def phi_a_runs(g0):
    runs, meta = [], []
    for case in CASES:
        for label, law, over in phi_a_variants(case, g0):
            runs.append(dict(law=law, case=case, h=cases.H_CANONICAL,
                             controller_overrides=over))
            meta.append((label, law, case, over))
    return runs, meta


def phi_a_study(meta, sums):
    return [{"variant": label, "law": law, "case": case, "overrides": over, **r}
            for (label, law, case, over), r in zip(meta, sums)]


def phi_a_table(rows):
    lines = ["| case | variant | outcome, \\|x - xd\\| at 20 s | RMSE x1 (m) | RMSE x2 (m) "
             "| RMSE \\|e\\| 15-20 s (mm) | ϕ̂a(20 s) | max \\|u\\| (A) | min \\|det Ĵ\\| (m²) |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        rm = r["rmse"] or [None, None]
        pa = r["phi_a_hat_end"]
        pa = f"[{pa[0]:.4f}, {pa[1]:.4f}]" if pa else "-"
        late = _f(1e3 * r["rmse_15_20"], ".2f") if r["rmse_15_20"] is not None else "-"
        lines.append(f"| {r['case']} | {r['variant']} | {_status(r)} | {_f(rm[0])} "
                     f"| {_f(rm[1])} | {late} | {pa} | {r['max_abs_u']:.3g} "
                     f"| {r['min_abs_det_J_hat']:.2g} |")
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------------------------------
# docs/reproduction.md
# ---------------------------------------------------------------------------------------

def _pct(a, b):
    return 100.0 * (1.0 - a / b)


def table1_section(step_rows):
    canon = {(r["law"], r["case"]): r for r in step_rows if r["h"] == cases.H_CANONICAL}
    lines = ["| run | RMSE x1 (m) | RMSE x2 (m) | paper x1 | paper x2 "
             "| outcome, \\|x - xd\\| at 20 s |",
             "|---|---|---|---|---|---|"]
    for law in LAWS:
        for case in CASES:
            r = canon[(law, case)]
            p = cases.PAPER_TABLE1.get((law, case)) or (None, None)
            rm = r["rmse"] or [None, None]
            lines.append(f"| {r['name']} | {_f(rm[0])} | {_f(rm[1])} | {_f(p[0])} | {_f(p[1])} "
                         f"| {_status(r)} |")
    return canon, "\n".join(lines) + "\n"


def _rel_change(a, b):
    """Largest relative difference of two RMSE pairs (None if either run diverged)."""
    if not a or not b:
        return None
    return max(abs(x / y - 1.0) for x, y in zip(a, b))


def _rel_change_both(*pairs):
    """Largest relative RMSE difference over (run, reference) pairs; inf if one diverged."""
    changes = [_rel_change(a["rmse"], b["rmse"]) for a, b in pairs]
    return math.inf if None in changes else max(changes)


def _mm(r):
    return f"{1e3 * r['error_at_20s']:.2f} mm" if r["error_at_20s"] is not None else _status(r)


def claims(canon, step_rows, phi_rows, g0):
    """Statements about the paper's claims, each with the numbers it rests on."""
    out = []
    p1, p2 = canon[("proposed", 1)], canon[("proposed", 2)]
    c41, t41 = canon[("41", 1)], canon[("41", 2)]
    c42, t42 = canon[("42", 1)], canon[("42", 2)]

    # 1. convergence of the proposed law
    if p1["status"] == p2["status"] == "converged":
        out.append(
            "**Supported: the proposed law (22) makes the tracking error converge, with and "
            f"without the KT perturbation.** |x - xd| at 20 s is {_mm(p1)} (case 1) and "
            f"{_mm(p2)} (case 2); the RMSE of |x - xd| falls from {1e3 * p1['rmse_5_10']:.1f} "
            f"mm over 5-10 s to {1e3 * p1['rmse_15_20']:.1f} mm over 15-20 s in case 1 "
            f"({1e3 * p2['rmse_5_10']:.1f} to {1e3 * p2['rmse_15_20']:.1f} mm in case 2). "
            "The error decays slowly, oscillating at the circle's frequency (Figures 1 and 3 "
            "of `scripts/reproduce`). The price is the current: it peaks at "
            f"{p1['max_abs_u']:.0f} A (case 1) in the first milliseconds, the feedback gain "
            "times 1 - ϕ̂a(0) ≈ [20, 17] acting on the initial 0.67 m error.")
    else:
        out.append("**Not supported: the proposed law does not converge in both cases** "
                   f"(case 1: {_status(p1)}; case 2: {_status(p2)}).")

    # 2. Table 1 values of the proposed law, case 1 against case 2
    if p1["rmse"] and p2["rmse"]:
        paper = cases.PAPER_TABLE1[("proposed", 1)]
        d = [100.0 * (a / b - 1.0) for a, b in zip(p1["rmse"], paper)]
        late = p1["rmse_1_20"]
        out.append(
            "**Partly supported: the values of Table 1 for the proposed law.** Case 1 gives "
            f"[{p1['rmse'][0]:.4f}, {p1['rmse'][1]:.4f}] m against the paper's "
            f"[{paper[0]}, {paper[1]}] m ({d[0]:+.0f} %, {d[1]:+.0f} %): the same order, not "
            "the same numbers. The 20 s RMSE is dominated by the first second, in which the arm "
            "travels from x(0), 0.67 m away, to the circle: over 1-20 s it is only "
            f"[{late[0]:.4f}, {late[1]:.4f}] m. So it depends mostly on θ(0), which the paper "
            "does not give (we use [π/2, π/6]), and on the geometry (control-law.md, note 1).")
        dd = [abs(a - b) for a, b in zip(p1["rmse"], p2["rmse"])]
        verdict = "Supported" if max(dd) < 1e-3 else "Not supported"
        out.append(
            f"**{verdict}: cases 1 and 2 give similar RMSE** (paper: within 0.0001 m). Ours "
            f"differ by {dd[0]:.4f} m (x1) and {dd[1]:.4f} m (x2). The KT switches at 5 s and "
            "13 s hardly show because the gain multiplier 1 - ϕ̂a ≈ [20, 17] dwarfs a change "
            "of KT by a factor of 3; ϕ̂a itself does not react (it moves by about 10⁻³).")

    # 3. (41) against the proposed law
    if t41["rmse"] and p2["rmse"]:
        red = [_pct(a, b) for a, b in zip(p2["rmse"], t41["rmse"])]
        supported = min(red) > 0.5 * min(PAPER_REDUCTIONS["41"])
        out.append(
            f"**{'Supported' if supported else 'Not supported'}: the transpose-Jacobian law "
            "(41) tracks worse than the proposed law.** The paper reports that the proposed "
            f"law reduces the RMSE by {PAPER_REDUCTIONS['41'][0]} % (x1) and "
            f"{PAPER_REDUCTIONS['41'][1]} % (x2) against (41) in case 2; we get "
            f"{red[0]:.1f} % and {red[1]:.1f} % ((41): [{t41['rmse'][0]:.4f}, "
            f"{t41['rmse'][1]:.4f}] m, |x - xd| at 20 s {_mm(t41)}; case 1: {_mm(c41)}). Both "
            "laws contain the term diag(δo) ϕ̂a with ϕ̂a ≈ [-19, -16], i.e. about -19 Kr s; "
            "what differs, -Kr s in (22) against -Ĵᵀ (Kv Δẋ + Kp Δx) in (41), is a "
            "twentieth of it, so with the paper's ϕ̂a(0) the two are nearly the same "
            "controller.")

    # 4. (42) against the proposed law
    if t42["rmse"] and p2["rmse"]:
        red = [_pct(a, b) for a, b in zip(p2["rmse"], t42["rmse"])]
        text = (
            "**Partly supported: law (42), without the actuator term, tracks worse.** In case "
            f"2 the proposed law reduces the RMSE by {red[0]:.1f} % (x1) and {red[1]:.1f} % "
            f"(x2) (paper: {PAPER_REDUCTIONS['42'][0]} % and {PAPER_REDUCTIONS['42'][1]} %); "
            f"(42) ends {_mm(t42)} from the circle, against {_mm(p2)}. ")
        if c42["status"] == "diverged":
            text += (
                f"In case 1, (42) diverges at {c42['diverged_at']:.2f} s, at every h we tried: "
                "with a feedback gain 20 times lower than (22), the kinematic estimate ϕ̂k "
                "drifts until Ĵ(θ; ϕ̂k) is nearly singular "
                f"(min |det Ĵ| = {c42['min_abs_det_J_hat']:.1e} m², against "
                f"{p1['min_abs_det_J_hat']:.1e} m² for (22)), and θ̇r = Ĵ⁻¹ ẋr runs away. "
                "The paper's Figure 2 shows (42) tracking, inexactly, in case 1.")
        else:
            text += f"In case 1, (42) ends {_mm(c42)} from the circle."
        out.append(text)

    # 5. the role of ϕ̂a(0)
    per_case = {case: [r for r in phi_rows if r["case"] == case] for case in CASES}
    b1, f1, z1, m1, r42_1, k1 = per_case[1]
    b2, f2, z2, m2, r42_2, k2 = per_case[2]
    frozen = _rel_change_both((f1, b1), (f2, b2))
    boosted = _rel_change_both((k1, b1), (k2, b2))
    out.append(
        "**Not supported: that the actuator adaptation (26) is what copes with the actuator "
        "uncertainty.** The advantage of (22) over (42) comes from the initial value "
        "ϕ̂a(0) = [-19, -16], which multiplies the feedback by 1 - ϕ̂a(0) = [20, 17], not from "
        f"adapting ϕ̂a. With Γa = {g0:g} (ϕ̂a frozen) the RMSE changes by at most "
        f"{100 * frozen:.2g} %. With ϕ̂a(0) = 0 the proposed law ends {_mm(z1)} (case 1) and "
        f"{_mm(z2)} (case 2) from the circle, and with the 'matched' ϕ̂a(0) = 1 - K KT(0)⁻¹ "
        f"{_mm(m1)} and {_mm(m2)}, against {_mm(b1)} and {_mm(b2)} with [-19, -16]. "
        f"Conversely, (42) with Kr multiplied by [20, 17] ends {_mm(k1)} and {_mm(k2)} from "
        f"the circle, its RMSE within {100 * boosted:.2g} % of the proposed law's. Over 20 s "
        "ϕ̂a moves by about 10⁻³: it approaches neither the value 1 - K KT⁻¹ that cancels "
        "Δϕa nor the paper's 'actual' [-19.02, -16.01].")

    # 6. sampling
    runs = {h: all(r["status"] != "diverged" for r in step_rows
                   if r["h"] == h and r["law"] in ("proposed", "41"))
            for h in STEPS}
    good = [h for h in STEPS if runs[h]]
    bad = [h for h in STEPS if not runs[h]]
    drift = max(max(abs(v) for v in r["rmse_change_vs_finest_pct"])
                for r in step_rows
                if r["rmse_change_vs_finest_pct"] and r["h"] == cases.H_CANONICAL)
    out.append(
        "**Not in the paper: the communication step.** The proposed law and (41) reach 20 s "
        f"in both cases for h in {{{', '.join(f'{h:g}' for h in good)}}} s"
        + (f" and diverge for h in {{{', '.join(f'{h:g}' for h in bad)}}} s in at least one "
           "case" if bad else "")
        + "; the gain KT K⁻¹ diag(1 - ϕ̂a) Kr makes the sampled loop stiff, and more so after "
        "KT grows at 13 s in case 2 (control-law.md, last section). At h = 1e-4 s every run "
        f"that reaches 20 s has an RMSE within {drift:.2g} % of its value at h = 5e-5 s, so "
        "Table 1 above is converged in h; the paper's continuous-time stability proof says "
        "nothing about the step a digital implementation needs.")
    return out


def write_doc(path, step_rows, phi_rows, g0, models, wall, driver="sweep"):
    canon, t1 = table1_section(step_rows)
    claim_lines = claims(canon, step_rows, phi_rows, g0)
    if models != "fmu":
        models_txt = "the Python controller and arm models (ajfmu.controller, ajfmu.arm)"
    elif driver == "fmpy":
        models_txt = "AdaptiveJacobianController.fmu driving PlanarArmPlant.fmu through fmpy"
    else:
        models_txt = ("AdaptiveJacobianController.fmu driving PlanarArmPlant.fmu through the\n"
                      "native runner `ajfmu-run`: every run of this document is a run of one\n"
                      "sweep, out/sweeps/studies.json, executed by `scripts/sweep` (rows:\n"
                      "out/sweeps/studies.csv; `scripts/studies --driver fmpy` makes the same\n"
                      "runs through fmpy, with the same numbers to about 1e-12)")
    how = "" if (models, driver) == ("fmu", "sweep") else (
        f" with `--models {models}" + (" --driver fmpy`" if driver == "fmpy" else "`"))
    g0_txt = ("The controller accepts Γa = 0, which freezes ϕ̂a." if g0 == 0 else
              f"The controller refuses Γa = 0, so Γa = {g0:g} is used; it freezes ϕ̂a to "
              "within about 10⁻¹² over 20 s.")
    steps = ", ".join(f"{h:g}" for h in STEPS)
    text = f"""# Reproduction of Zhou et al. (2020) and two studies

Generated by `{COMMAND}`{how} (that is, `PYTHONPATH=python .venv/bin/python -m
ajfmu.studies`); do not edit by hand. Wall time of the run: {wall:.0f} s.

Setup: {models_txt};
Gauss-Seidel master, controller first; fixed communication step h; plant RK4 with
sub-steps of at most {cases.PLANT_MAX_SUBSTEP:g} s; samples every 1 ms over 0-20 s. Cases, and
where we had to repair or complete the paper: `control-law.md` (`../shared/docs/` of the
project workspace): ϕk from the stated geometry, θ(0) = [π/2, π/6], θ̇(0) = 0, ẋ measured,
Kv = 3.5 I and Kp = α Kv for (41), total dĴ/dt. The analogues of the paper's Figures 1-4 and
out/table1.json come from `scripts/reproduce`, which runs the same six canonical runs and
repeats them with the independent Python models.

## Table 1 (h = 1e-4 s)

The paper's columns for (41) and (42) are case 2 (control-law.md, note 6).

{t1}
## What our numbers say about the paper's claims

""" + "\n".join(f"{i + 1}. {c}\n" for i, c in enumerate(claim_lines)) + f"""
## Study 1: the communication step

Every law in both cases for h in {{{steps}}} s. "converged": |x - xd| < {CONVERGED_MM:g} mm
at 20 s and the RMSE of |x - xd| over 15-20 s below that over 5-10 s; "bounded": reached
20 s otherwise; "diverged": a component refused a step (non-finite values, or the plant's
joint rate above its max_joint_rate). The RMSE change is relative to h = 5e-5 s. min |det Ĵ|
is over the 1 ms samples.

{step_table(step_rows)}
## Study 2: the role of ϕ̂a(0) = [-19, -16]

h = 1e-4 s. By (28), ϕa,i = kt,i/ki - 1, and the estimate that cancels
Δϕa = KT K⁻¹ ϕ̂a - ϕa is ϕ̂a,i = 1 - ki/kt,i, [1/3, 0.1] for KT(0) = diag(1.2, 1)
(control-law.md, note 2); in case 2 KT changes at 5 s and 13 s and the "matched" value is
that of KT(0). {g0_txt} For (42), ϕ̂a does not enter u (the FMU also leaves it at
ϕ̂a(0); the Python model integrates (26) anyway, as control-law.md says).

{phi_a_table(phi_rows)}
The tables as data: out/study_step.json, out/study_phi_a.json.
"""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=cosim.REPO / "out")
    ap.add_argument("--doc", type=Path, default=cosim.REPO / "docs" / "reproduction.md")
    ap.add_argument("--jobs", type=int, default=None)
    ap.add_argument("--models", choices=("fmu", "python"), default="fmu",
                    help="run the FMUs (default) or the Python models (implies --driver fmpy)")
    ap.add_argument("--driver", choices=("sweep", "fmpy"), default="sweep",
                    help="scripts/sweep with the native runner (default) or the fmpy driver")
    ap.add_argument("--scheduler", default=None,
                    help="Dask scheduler for scripts/sweep (default: a LocalCluster)")
    args = ap.parse_args(argv)
    if args.models == "python":
        args.driver = "fmpy"
    if args.models == "fmu":
        for p in (cosim.CONTROLLER_FMU, cosim.PLANT_FMU):
            if not p.is_file():
                sys.exit(f"{p} is missing: build the FMUs with scripts/build-fmus")
    args.out.mkdir(parents=True, exist_ok=True)
    wall = time.perf_counter()
    g0 = 0.0 if gamma_a_zero_accepted(args.models) else 1e-12
    s_runs = step_runs()
    p_runs, p_meta = phi_a_runs(g0)
    # both studies in one sweep (one cluster, one progress bar)
    sums = summaries(s_runs + p_runs, args.driver, args.models, args.jobs, args.scheduler)
    step_rows = step_study(s_runs, sums[:len(s_runs)])
    (args.out / "study_step.json").write_text(json.dumps(step_rows, indent=2) + "\n")
    (args.out / "study_step.md").write_text(step_table(step_rows))
    print(step_table(step_rows))
    phi_rows = phi_a_study(p_meta, sums[len(s_runs):])
    (args.out / "study_phi_a.json").write_text(
        json.dumps({"gamma_a_zero": g0, "runs": phi_rows}, indent=2) + "\n")
    (args.out / "study_phi_a.md").write_text(phi_a_table(phi_rows))
    print(phi_a_table(phi_rows))
    wall = time.perf_counter() - wall
    write_doc(args.doc, step_rows, phi_rows, g0, args.models, wall, args.driver)
    print(f"wrote {args.out}/study_step.*, {args.out}/study_phi_a.*, {args.doc} "
          f"({wall:.0f} s)")


if __name__ == "__main__":
    main()
