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
from ajfmu import robustness as R
from ajfmu.step_modes import min_velocity_step_bound

MULTIPLIERS, EVERY = R.GAMMA_K_MULTIPLIERS, R.GAMMA_K_EVERY
summary_table = R.gamma_k_summary_table  # the table of a finished probe


def main(argv=None):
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
    out = R.run_gamma_k_probe(a.fmu_dir)
    print(R.gamma_k_summary_table(out))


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


if __name__ == "__main__":
    main()
