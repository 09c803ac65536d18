"""Side experiment of the robustness study (issue 9, docs/robustness.md, "Target"): the
robust setting with the kinematic adaptation gain Γk multiplied by 1, 2, 4, 8, on every
16th pose of the study's grid (25 poses per law and case), through the native runner
(ajfmu.study_runs over scripts/sweep). Prints converged / diverged and the final error
per setting. It does not choose Γk: the step-size bounds do not limit Γk with the smooth
start (docs/design.md, "Step-size check"), so no rule from them picks a value.

    PYTHONPATH=python .venv/bin/python -m ajfmu.gamma_k_probe   (about 2 min on one core)
"""
import collections
import csv
import dataclasses
import pathlib

from ajfmu import study_runs

MULTIPLIERS = (1, 2, 4, 8)
EVERY = 16
OUT = pathlib.Path(__file__).resolve().parents[2] / "out" / "robustness"


def probe(fmu_dir=None, jobs=2):
    """Runs the probe; writes out/robustness/gamma_k_runs.csv and prints its table."""
    from ajfmu import cosim
    from ajfmu import robustness as R
    OUT.mkdir(parents=True, exist_ok=True)
    sel = [r for r in R.plan_rows()
           if r.id.startswith(("grid|robust|22|", "grid|robust|42|"))][::EVERY]
    plan = []
    for r in sel:
        case = r.id.split("|")[3]
        gk = 2.8 if case == "1" else 2.5  # the paper's Γk of the case (control-law.md)
        for m in MULTIPLIERS:
            c = {k: v for k, v in r.controller.items() if not k.startswith("Gamma_k")}
            c.update({f"Gamma_k[{i}]": gk * m for i in (1, 2, 3)})
            plan.append(dataclasses.replace(r, id=f"{r.id}|x{m}", controller=c))
    fmu_dir = pathlib.Path(fmu_dir) if fmu_dir else cosim.CONTROLLER_FMU.parent
    res = study_runs.run_study(plan, fmu_dir / "AdaptiveJacobianController.fmu",
                               fmu_dir / "PlanarArmPlant.fmu", OUT / "gamma_k_sweep", jobs)
    out = OUT / "gamma_k_runs.csv"
    study_runs.write_summaries([res[r.id] for r in plan], out)
    print(summary_table(out))


def summary_table(out=None):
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


def main(argv=None):
    import argparse
    ap = argparse.ArgumentParser(prog="python -m ajfmu.gamma_k_probe",
                                 description=__doc__.split("\n\n")[0])
    ap.add_argument("--fmu-dir", help="the paper's FMUs to run (default target/fmu)")
    ap.add_argument("--jobs", type=int, default=2, help="sweep workers (default 2)")
    a = ap.parse_args(argv)
    probe(a.fmu_dir, a.jobs)


if __name__ == "__main__":
    main()
