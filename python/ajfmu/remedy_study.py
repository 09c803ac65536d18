"""The remedies of the kinematic adaptation (issue 18) on the paper arm's pose grid: the
robust_gk setting of the robustness study (python/ajfmu/robust_settings.py) with either
remedy, each set by its rule (robust_settings.REMEDY_RULES), on the 20 x 20 grid of
python/ajfmu/robustness.py, through the native runner (docs/robustness.md, "Remedies").

    PYTHONPATH=python .venv/bin/python -m ajfmu.remedy_study [--cases 1,2] [--laws 22,42]
        [--settings ...]

Settings:
- robust_gk_det: robust_gk with det_J_hat_min from its rule;
- robust_gk_norm: robust_gk with the normalised (24), kinematic_normalisation from its
  rule and Γk from the Γk rule applied to the normalised law;
- robust_gk_norm_det: both;
- robust_gk_norm_h0.1ms: robust_gk_norm at the paper controller's default step 0.1 ms
  (its DefaultExperiment) instead of the robust setting's 1 ms, with the feedback gain
  G = n Kr from the robust setting's own rule at that step (`gain_n`: the largest n whose
  step-size bound is at least 2 h): n = 78 in case 1, 25 in case 2 (7 and 2 at 1 ms).
Prints one markdown row per setting, law and case; the runs go to
out/robustness/remedies/<setting>-<cases>/runs.csv (a rerun resumes through the sweep).
"""
import argparse
import collections
import functools
import time

from ajfmu import robust_settings as rs
from ajfmu import robustness, study_runs
from ajfmu.study_runs import Run

SETTINGS = {
    "robust_gk_det": dict(det=True, norm=False),
    "robust_gk_norm": dict(det=False, norm=True),
    "robust_gk_norm_det": dict(det=True, norm=True),
    "robust_gk_norm_h0.1ms": dict(det=False, norm=True, h=1e-4),
}


@functools.lru_cache(maxsize=None)
def gain_n(case, h):
    """The robust setting's rule for n (robust_settings.robust_n) at the step h: the largest
    n whose step-size bound with KT at the case's largest value is at least MARGIN h."""
    n = 1
    while rs.step_bound([3.5 * (n + 1)] * 2, rs.KT_MAX[case]) >= rs.MARGIN * h:
        n += 1
    return n


def runs_of(setting, cases, laws=("22", "42")):
    o = SETTINGS[setting]
    runs = []
    for law in laws:
        for case in cases:
            c, p = rs.robust_params(law, case, True, normalised=o["norm"])
            if o["det"]:
                c["det_J_hat_min"] = rs.rule_det_floor()
            h = o.get("h", rs.H_ROBUST)
            if h != rs.H_ROBUST:
                n = gain_n(case, h)
                if law == "42":
                    c.update({"Kr[1]": 3.5 * n, "Kr[2]": 3.5 * n})
                else:
                    c.update({"phi_a_hat0[1]": 1.0 - n, "phi_a_hat0[2]": 1.0 - n})
            for i, j, a, b in robustness.poses():
                runs.append(Run(f"grid|{setting}|{law}|{case}|{i}|{j}", h,
                                robustness.T_END, c, {**p, "theta0[1]": a, "theta0[2]": b}))
    return runs


def table_rows(runs, res):
    tot, conv, bad = collections.Counter(), collections.Counter(), collections.defaultdict(list)
    for r in runs:
        _, setting, law, case, _, _ = r.id.split("|")
        s = res[r.id]
        key = (setting, law, case)
        tot[key] += 1
        if s["outcome"] == "converged":
            conv[key] += 1
        else:
            bad[key].append(s)
    out = []
    for key in tot:
        setting, law, case = key
        misses = bad[key]
        slow = sum(1 for s in misses if s["outcome"] == "bounded" and s["err_final_m"] < 5e-3)
        away = sum(1 for s in misses if s["outcome"] == "bounded" and s["err_final_m"] >= 5e-3)
        div = sum(1 for s in misses if s["outcome"] == "diverged")
        pct = 100 * conv[key] / tot[key]
        out.append(f"| {setting} | ({law}) | {case} | {pct:.1f} % ({conv[key]}/{tot[key]}) | "
                   f"{'met' if pct >= 99 else 'not met'} | {slow} | {away} | {div} |")
    return out


HEADER = ["| setting | law | case | converged | target (≥ 99 %) | bounded, \\|x - xd\\| at 20 s "
          "in 3-5 mm | bounded, ≥ 5 mm (run away) | diverged |",
          "|---|---|---|---|---|---|---|---|"]


def main(argv=None):
    ap = argparse.ArgumentParser(prog="ajfmu remedy-study", description=__doc__.split("\n\n")[0])
    ap.add_argument("--cases", default="1,2")
    ap.add_argument("--settings", default="robust_gk_norm")
    ap.add_argument("--laws", default="22,42")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--fmu-dir", default="target/fmu")
    a = ap.parse_args(argv)
    cases = [int(c) for c in a.cases.split(",")]
    rows = []
    t = time.time()
    for setting in a.settings.split(","):
        runs = runs_of(setting, cases, tuple(a.laws.split(",")))
        res = study_runs.run_study(
            runs, f"{a.fmu_dir}/AdaptiveJacobianController.fmu", f"{a.fmu_dir}/PlanarArmPlant.fmu",
            robustness.OUT / "remedies" / f"{setting}-{a.cases.replace(',', '')}"
            f"{'' if a.laws == '22,42' else '-' + a.laws.replace(',', '')}", a.jobs)
        rows += table_rows(runs, res)
    print(f"det_J_hat_min = {rs.rule_det_floor():.4g} m2, kinematic_normalisation = "
          f"{rs.rule_normalisation():.4g} s2/rad2, Gamma_k (normalised rule) = "
          + ", ".join(f"{rs.rule_gamma_k_normalised(c):.4g} (case {c})" for c in cases))
    seconds = time.time() - t
    table = "\n".join(HEADER + rows)
    print(table)
    print(f"({seconds:.0f} s)")
    robustness.OUT.mkdir(parents=True, exist_ok=True)
    TABLE.write_text(f"{table}\n\n(`PYTHONPATH=python .venv/bin/python -m ajfmu.remedy_study "
                     f"--cases {a.cases} --settings {a.settings}"
                     f"{'' if a.laws == '22,42' else ' --laws ' + a.laws}`: {len(rows) * 400} runs in "
                     f"{seconds:.0f} s)\n")


TABLE = robustness.REMEDIES_TABLE


if __name__ == "__main__":
    main()
