"""The `ajfmu` command: one subcommand per tool of the package (installed by scripts/setup
into .venv/bin/ajfmu; `python -m ajfmu` is the same). Each subcommand is the `main(argv)`
of its module, which parses its own arguments: `ajfmu COMMAND --help` tells them.
"""

import argparse
import importlib
import sys

# name -> (module, what it does); the modules are imported only when their command runs,
# so that `ajfmu --help` needs none of the optional packages (dask, libcosimpy, pin).
COMMANDS = {
    "reproduce": ("reproduce", "the paper's Table 1 and Figures 1-4 with the two FMUs "
                  "(scripts/reproduce)"),
    "run": ("cosim", "one closed loop of the paper's cases (FMUs or Python models)"),
    "sweep": ("sweep", "a parameter sweep over the native runner, Dask (scripts/sweep)"),
    "robustness": ("robustness", "the robustness study (scripts/robustness)"),
    "robot-loops": ("robot_loops", "the closed loops of the robots in robots/robots.txt "
                    "(scripts/robot-loops)"),
    "cross-check": ("crosscheck", "the fmi-standard cross-check files (scripts/cross-check)"),
    "fmusim-replay": ("fmusim_replay", "the cross-check files through Reference-FMUs' fmusim, "
                      "FMI 2 and 3 (scripts/fmusim-replay)"),
    "studies": ("studies", "the step-size and the other studies of docs/ (scripts/studies)"),
    "pose-map": ("pose_map", "the map of initial poses (scripts/pose-map)"),
    "ssp": ("ssp", "the closed loop as an SSP in libcosim and ecos"),
    "gamma-k-rule": ("gamma_k_rule", "the rule for the kinematic adaptation gain"),
    "gamma-k-probe": ("gamma_k_probe", "the robustness study's side experiment on the gain"),
    "remedy-study": ("remedy_study", "the remedies of the kinematic adaptation over the "
                     "400-pose grid (docs/robustness.md, \"Remedies\")"),
    "robustness-gap": ("robustness_gap", "what the misses of law (22) case 2 have in common "
                       "(docs/robustness.md, \"The gap of (22) case 2\")"),
    "omsimulator-check": ("ssp_omsimulator", "every target/ssp archive in OMSimulator with its "
                          "defaults (scripts/omsimulator-check)"),
    "online-twin": ("online_twin", "the numpy twin of the online step-size check"),
    "step-modes": ("step_modes", "the step-size bound along the paper's runs"),
}


def _epilog():
    width = max(map(len, COMMANDS))
    lines = ["commands:"]
    lines += [f"  {name:<{width}}  {what}" for name, (_, what) in COMMANDS.items()]
    lines.append("\n`ajfmu COMMAND --help` shows the options of one command.")
    return "\n".join(lines)


def main(argv=None):
    argv = sys.argv[1:] if argv is None else list(argv)
    ap = argparse.ArgumentParser(
        prog="ajfmu", description="The tools of adaptive-jacobian-fmu, one command each.",
        formatter_class=argparse.RawDescriptionHelpFormatter, epilog=_epilog())
    ap.add_argument("command", choices=COMMANDS, metavar="COMMAND",
                    help="one of the commands below")
    ap.add_argument("args", nargs=argparse.REMAINDER, help="the command's arguments")
    if not argv or argv[0] in ("-h", "--help"):
        ap.print_help()
        return 0 if argv else 2
    a = ap.parse_args(argv[:1])
    module = importlib.import_module(f"ajfmu.{COMMANDS[a.command][0]}")
    # argparse in the module names itself after argv[0]: "ajfmu COMMAND"
    sys.argv[0] = f"ajfmu {a.command}"
    status = module.main(argv[1:])
    return status if isinstance(status, int) else 0


if __name__ == "__main__":
    sys.exit(main())
