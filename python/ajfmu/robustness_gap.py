"""What the misses of law (22) case 2 with the remedies have in common (issue 18): the
robust_gk_norm setting of python/ajfmu/remedy_study.py on the 20 x 20 pose grid, its
misses and a few converged runs sampled again every 1 ms through the native runner
(`ajfmu-run --series`), and the numbers of docs/robustness.md, "The gap of (22) case 2".

    PYTHONPATH=python .venv/bin/python -m ajfmu.robustness_gap [--jobs 1]

Runs the grid through the sweep first (resumed from
out/robustness/remedies/robust_gk_norm-2-22/runs.csv when it is there: the same runs as
`ajfmu remedy-study --cases 2 --laws 22`), then the series of the misses and of the runs at
the 2nd, 25th, 50th and 75th percentile of |x - xd| at 20 s into
out/robustness/remedies/gap-series/. Prints:

- the spread of |x - xd| at 20 s, and where the misses' RMSE over 15-20 s (the runner's
  late window, about 2.4 revolutions of the circle, so nearly independent of where on the
  circle 20 s falls) ranks among all runs;
- per run: the RMS of |x - xd| over one revolution of the circle (2π/ω) before each KT
  change and at the end, the extremes of |x - xd| over 16-20 s, the amplitude of the part
  of e at the circle's frequency ω over 14-20 s and its share of the mean square of e
  there, ϕ̂k at 20 s, and the smallest |det Ĵ| and σmin(Ĵ) along the run.
"""
import argparse
import csv
import math
import subprocess

import numpy as np

from ajfmu import remedy_study, robustness, study_runs
from ajfmu import robust_settings as rs
from ajfmu.gamma_k_rule import CIRCLE

SETTING = "robust_gk_norm"
LAW = "22"
CASE = 2
OUT = robustness.OUT / "remedies" / f"{SETTING}-{CASE}-{LAW}"
SERIES = robustness.OUT / "remedies" / "gap-series"
GAIN_OUT = robustness.OUT / "remedies" / "gap-gain"
H_DEFAULT = 1e-4  # the paper controller's default step (its DefaultExperiment)
PERIOD = 2 * math.pi / CIRCLE["rate"]  # one revolution of the paper's circle (s)
# The windows of the per-revolution RMS: one revolution ending just before each KT change,
# in the middle of the last two constant-KT stretches
# of case 2 (t_KT1 = 5 s, t_KT2 = 13 s, python/ajfmu/cases.py) and ending at 20 s.
WINDOW_ENDS = (5.0, 9.0, 13.0, 16.5, 20.0)
PERCENTILES = (2, 25, 50, 75)


def grid(jobs):
    runs = remedy_study.runs_of(SETTING, [CASE], (LAW,))
    fmu = robustness.ROOT / "target" / "fmu"
    res = study_runs.run_study(runs, fmu / "AdaptiveJacobianController.fmu",
                               fmu / "PlanarArmPlant.fmu", OUT, jobs)
    return runs, [res[r.id] for r in runs]


def series(indices):
    SERIES.mkdir(parents=True, exist_ok=True)
    missing = [i for i in indices if not (SERIES / f"run-{i}.csv").exists()]
    if missing:
        subprocess.run([str(study_runs.RUNNER), str(OUT / "spec.json"), "--runs",
                        ",".join(map(str, missing)), "--out", str(SERIES / "rows.csv"),
                        "--series", str(SERIES)], check=True, stdout=subprocess.DEVNULL)
    return {i: np.genfromtxt(SERIES / f"run-{i}.csv", delimiter=",", names=True)
            for i in indices}


def revolution_rms(t, e, end):
    m = (t > end - PERIOD) & (t <= end)
    return float(np.sqrt(np.mean(e[m] ** 2)))


def circle_component(t, e, start=14.0, end=20.0):
    """Amplitude of the part of e (n, m) at the circle's frequency ω over [start, end]
    (least squares on [1, sin ωt, cos ωt] per coordinate), and the share of the mean
    square of e there that it accounts for."""
    m = (t >= start) & (t <= end)
    w = CIRCLE["rate"] * t[m]
    basis = np.column_stack([np.ones_like(w), np.sin(w), np.cos(w)])
    coef, *_ = np.linalg.lstsq(basis, e[m], rcond=None)
    fit = basis[:, 1:] @ coef[1:]
    amp = float(np.sqrt(2 * np.mean(np.sum(fit ** 2, axis=1))))
    share = float(np.mean(np.sum(fit ** 2, axis=1)) / np.mean(np.sum(e[m] ** 2, axis=1)))
    return amp, share


def gain_probe(runs, picks, h):
    """The runs `picks` again at the step h with G = n Kr from the same rule at h (the
    loop gain the step-size check allows there): {index: summary}."""
    n = remedy_study.gain_n(CASE, h)
    probe = []
    for i in picks:
        r = runs[i]
        c = {**r.controller, "phi_a_hat0[1]": 1.0 - n, "phi_a_hat0[2]": 1.0 - n}
        probe.append(study_runs.Run(r.id + f"|h{h:g}", h, r.t_end, c, dict(r.plant)))
    fmu = robustness.ROOT / "target" / "fmu"
    res = study_runs.run_study(probe, fmu / "AdaptiveJacobianController.fmu",
                               fmu / "PlanarArmPlant.fmu", GAIN_OUT, use_sweep=False)
    return n, {i: res[p.id] for i, p in zip(picks, probe)}


def main(argv=None):
    ap = argparse.ArgumentParser(prog="ajfmu robustness-gap", description=__doc__.split("\n\n")[0])
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--gain-probe", action="store_true",
                    help="also rerun the sampled runs at the FMU's default step 0.1 ms with the "
                         "gain the same rule allows there (about 4 s of CPU per run)")
    a = ap.parse_args(argv)
    runs, res = grid(a.jobs)
    err = np.array([s["err_final_m"] for s in res]) * 1e3
    late = np.array([s["rmse_late_m"] for s in res]) * 1e3
    conv = np.array([s["outcome"] == "converged" for s in res])
    n = len(res)
    print(f"{SETTING}, law ({LAW}), case {CASE}: {conv.sum()}/{n} converged "
          f"(|x - xd| at 20 s < {study_runs.CONVERGED_M * 1e3:g} mm)")
    print("|x - xd| at 20 s (mm), percentiles 0/10/50/90/95/100: "
          + " / ".join(f"{v:.2f}" for v in np.percentile(err, [0, 10, 50, 90, 95, 100])))
    print("RMSE of |x - xd| over 15-20 s (mm): converged runs min/median/max "
          + " / ".join(f"{v:.2f}" for v in np.percentile(late[conv], [0, 50, 100]))
          + "; misses " + ", ".join(f"{v:.2f}" for v in np.sort(late[~conv])))
    print("percentile rank of each miss's 15-20 s RMSE among all runs: "
          + ", ".join(f"{100 * np.mean(late < v):.0f}" for v in np.sort(late[~conv])))
    print(f"RMSE over 15-20 s < 3 mm: {(late < 3).sum()}/{n}; of the converged "
          f"{(conv & (late >= 3)).sum()} have it >= 3 mm, of the misses {(~conv & (late < 3)).sum()} "
          "have it < 3 mm")
    th = np.array([[math.degrees(r.plant["theta0[1]"]), math.degrees(r.plant["theta0[2]"])]
                   for r in runs])
    slow = ~conv & (err < 5.0)
    region = (np.abs(th[:, 0]) >= 108 - 1e-6) & (th[:, 1] >= 45 - 1e-6) & (th[:, 1] <= 135 + 1e-6)
    print(f"|x - xd| at 20 s in 2.35-2.55 mm: {np.sum((err >= 2.35) & (err <= 2.55))}/{n}; "
          f"slow misses (3-5 mm) with |θ1(0)| >= 108° and θ2(0) in 45°-135°: "
          f"{np.sum(slow & region)}/{np.sum(slow)}; |x - xd| at 20 s there: "
          + " / ".join(f"{v:.2f}" for v in np.percentile(err[region], [0, 50, 100]))
          + f" mm over its {np.sum(region)} poses")
    order = np.argsort(err)
    picks = sorted(set([int(order[round(p / 100 * (n - 1))]) for p in PERCENTILES]
                       + [i for i in range(n) if not conv[i]]), key=lambda i: err[i])
    data = series(picks)
    print(f"\none revolution = {PERIOD:.3f} s; RMS of |x - xd| over the revolution ending at "
          + ", ".join(f"{e:g} s" for e in WINDOW_ENDS) + " (KT changes at 5 s and 13 s)")
    print("| run | θ(0) (°) | outcome | \\|x - xd\\| at 20 s (mm) | RMS over the revolution "
          "ending at 5 / 9 / 13 / 16.5 / 20 s (mm) | min / max \\|x - xd\\| over 16-20 s (mm) "
          "| e at ω over 14-20 s: amplitude (mm), share of the mean square | ϕ̂k at 20 s (m) "
          "| min \\|det Ĵ\\| (m²) | min σmin(Ĵ) |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for i in picks:
        d = data[i]
        t = d["t"]
        e = np.hypot(d["e1"], d["e2"]) * 1e3
        rms = [revolution_rms(t, e, end) for end in WINDOW_ENDS]
        late_m = t >= 16.0
        amp, share = circle_component(t, np.column_stack([d["e1"], d["e2"]]))
        phi = ", ".join(f"{d[f'phi_k_hat{k}'][-1]:.3f}" for k in (1, 2, 3))
        th = (math.degrees(runs[i].plant["theta0[1]"]), math.degrees(runs[i].plant["theta0[2]"]))
        print(f"| {i} | {th[0]:.0f}, {th[1]:.0f} | {res[i]['outcome']} | {err[i]:.2f} | "
              + " / ".join(f"{v:.2f}" for v in rms)
              + f" | {e[late_m].min():.2f} / {e[late_m].max():.2f} | {1e3 * amp:.2f}, "
              f"{100 * share:.0f} % | {phi} | "
              f"{np.min(np.abs(d['det_J_hat'])):.2g} | {np.min(d['sigma_min_J_hat']):.2g} |")

    if a.gain_probe:
        n, res_h = gain_probe(runs, picks, H_DEFAULT)
        print(f"\nthe same runs at h = {H_DEFAULT * 1e3:g} ms with n = {n} (the rule at that step; "
              f"n = {rs.robust_n(CASE)} at {rs.H_ROBUST * 1e3:g} ms):")
        print("| run | θ(0) (°) | at 1 ms: \\|x - xd\\| at 20 s, RMSE 15-20 s (mm) | at 0.1 ms: outcome, "
              "\\|x - xd\\| at 20 s, RMSE 15-20 s (mm), peak \\|u\\| (A) |")
        print("|---|---|---|---|")
        for i in picks:
            s = res_h[i]
            th = (math.degrees(runs[i].plant["theta0[1]"]), math.degrees(runs[i].plant["theta0[2]"]))
            print(f"| {i} | {th[0]:.0f}, {th[1]:.0f} | {err[i]:.2f}, {late[i]:.2f} | {s['outcome']}, "
                  f"{1e3 * s['err_final_m']:.2f}, {1e3 * s['rmse_late_m']:.2f}, {s['peak_u_A']:.3g} |")


if __name__ == "__main__":
    main()