"""Side experiment of the robustness study (issue 9, docs/robustness.md, "Target"): the
robust setting with the kinematic adaptation gain Γk multiplied by 1, 2, 4, 8, on every
16th pose of the study's grid (25 poses per law and case), through the native driver
examples/robustness_study. Prints converged / diverged and the final error per setting.
It does not choose Γk: the step-size bounds do not limit Γk with the smooth start
(docs/design.md, "Step-size check"), so no rule from them picks a value.

    ajfmu gamma-k-probe   (about 2 min on one core)

`ajfmu gamma-k-probe --bounds [LAW CASE]` prints instead the along-run step-size bound
(ajfmu.step_modes) of the robust setting with Γk x 1 ... 32 (default law (22), case 2).
"""
import collections
import csv
import subprocess

from ajfmu import robustness as R
from ajfmu.step_modes import min_velocity_step_bound

MULTIPLIERS = (1, 2, 4, 8)
EVERY = 16


def main(argv=None, fmu_dir=None):
    import argparse

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fmu-dir", help="the FMUs to run (default target/fmu)")
    ap.add_argument("--bounds", nargs="*", metavar="LAW CASE",
                    help="print the along-run step-size bounds of the robust setting instead")
    a = ap.parse_args(argv or [])
    if a.bounds is not None:
        law, case = (a.bounds[0], int(a.bounds[1])) if len(a.bounds) > 1 else ("22", 2)
        for m, b in robust_gamma_k(law, case):
            print(f"robust setting, law ({law}) case {case}, Γk x {m}: along-run bound over "
                  f"the first 4 s at h = 1 ms: {b * 1e3:.2f} ms")
        return
    fmu_dir = a.fmu_dir or fmu_dir
    R.OUT.mkdir(parents=True, exist_ok=True)
    rows = [r.split("\t") for r in R.plan_rows()]
    sel = [r for r in rows if r[0].startswith(("grid|robust|22|", "grid|robust|42|"))][::EVERY]
    plan = []
    for r in sel:
        case = r[0].split("|")[3]
        gk = 2.8 if case == "1" else 2.5  # the paper's Γk of the case (control-law.md)
        for m in MULTIPLIERS:
            c = [x for x in r[6].split(" ") if not x.startswith("Gamma_k")]
            c += [f"Gamma_k[{i}]={gk * m}" for i in (1, 2, 3)]
            plan.append("\t".join([f"{r[0]}|x{m}"] + r[1:6] + [" ".join(c)] + r[7:]))
    path, out = R.OUT / "gamma_k_plan.tsv", R.OUT / "gamma_k_runs.csv"
    path.write_text("\n".join(plan) + "\n")
    extra = ["--fmu-dir", str(fmu_dir)] if fmu_dir else []
    subprocess.run([R.study_binary(), "--jobs", "2", *extra, str(path), str(out)],
                   cwd=R.ROOT, check=True)
    print(summary_table(out))


def robust_gamma_k(law="22", case=2, multipliers=(1, 4, 8, 16, 32), t_end=4.0):
    """The along-run bound of the study's robust setting (h = 1 ms, smooth start) at the
    paper's start pose with Γk multiplied by each of `multipliers`: [(multiplier, b)]."""
    c, p = R.robust_params(law, case)
    gk = 2.8 if case == 1 else 2.5  # the paper's Γk of the case (control-law.md)
    out = []
    for m in multipliers:
        cc = {**c, **{f"Gamma_k[{i}]": gk * m for i in (1, 2, 3)}}
        b = min_velocity_step_bound(R.LAW_NAMES[law], case, R.H_ROBUST,
                                    t_end, every=10, controller=cc, plant=p)[0]
        out.append((m, b))
    return out


def summary_table(out=None):
    """The markdown table of a finished probe (out/robustness/gamma_k_runs.csv)."""
    out = out or R.OUT / "gamma_k_runs.csv"
    lines = []
    by = collections.defaultdict(list)
    for r in csv.DictReader(out.open()):
        p = r["id"].split("|")
        by[(p[2], p[3], p[-1])].append(r)
    lines.append("| law | case | Γk | converged | diverged | \\|x - xd\\| at 20 s, median / max (mm) |")
    lines.append("|---|---|---|---|---|---|")
    for (law, case, m), rs in sorted(by.items(), key=lambda kv: (kv[0][0], kv[0][1],
                                                                  int(kv[0][2][1:]))):
        errs = sorted(float(r["err_final_m"]) * 1e3 for r in rs if r["err_final_m"])
        conv = sum(r["outcome"] == "converged" for r in rs)
        div = sum(r["outcome"] == "diverged" for r in rs)
        lines.append(f"| ({law}) | {case} | {m[1:]} x paper | {conv}/{len(rs)} | {div} | "
                     f"{errs[len(errs) // 2]:.2f} / {errs[-1]:.2f} |")
    return "\n".join(lines)


if __name__ == "__main__":
    main()
