"""Side experiment of the robustness study (issue 9, docs/robustness.md, "Target"): the
robust setting with the kinematic adaptation gain Γk multiplied by 1, 2, 4, 8, on every
16th pose of the study's grid (25 poses per law and case), through the native runner
(ajfmu.study_runs over scripts/sweep). Prints converged / diverged and the final error
per setting. It does not choose Γk: the step-size bounds do not limit Γk with the smooth
start (docs/design.md, "Step-size check"), so no rule from them picks a value.

    ajfmu gamma-k-probe   (about 2 min on one core)
"""
from ajfmu import robustness as R

MULTIPLIERS, EVERY = R.GAMMA_K_MULTIPLIERS, R.GAMMA_K_EVERY
OUT = R.OUT
probe = R.run_gamma_k_probe  # the runs live in robustness (no import cycle)
summary_table = R.gamma_k_summary_table


def main(argv=None):
    import argparse
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--fmu-dir", help="the paper's FMUs to run (default target/fmu)")
    ap.add_argument("--jobs", type=int, default=2, help="sweep workers (default 2)")
    a = ap.parse_args(argv)
    probe(a.fmu_dir, a.jobs)


if __name__ == "__main__":
    main()
