"""Every SSP of scripts/build-fmus (target/ssp/*.ssp) in OpenModelica's OMSimulator, with
its own defaults (issue 18): run by scripts/omsimulator-check, never by scripts/test
(OMSimulator is not on PyPI here: it is built from source beside the project,
/work/shared/docs/importers.md "OMSimulator", docs/compatibility.md).

OMSimulator runs in its own Python (`--python`, or $OMSIMULATOR_PYTHON, or .venv's if it
imports OMSimulator), in a subprocess per archive:

1. **defaults**: its command line with nothing but the file, `python -m OMSimulator
   FILE.ssp`, in an empty directory (it writes `<name>_res.mat` there, every variable at
   every step: its default). Every line it prints that starts with `error` or `warning`
   (its logger's prefixes), and any Python warning or traceback, is recorded; the run
   passes with exit status 0 and none of them.
2. **results**: the same archive through its Python API, `SSP(path).instantiate()`,
   `initialize()`, `simulate()` with nothing changed but where the results go (a CSV of
   the coupled connectors after every step, `setResultFile`, `setLoggingInterval`,
   `addSignalsToResults`: recording only). The paper's archive runs case 1 (the bound
   sets) and case 2 (a copy of the archive whose SSD binds the case-2 sets: "edit the
   bindings", docs/ssp.md); x is compared with our driver under libcosim's Jacobi
   sequence (`ssp.run_our_jacobi`) and its RMSE (43) with Table 1. A generated pair runs
   its default experiment; its first 200 steps are compared with our Jacobi master
   (`ssp.jacobi`) and the end with `ssp.tracking_summary` (|x - xd| below 1 % of the
   circle's radius, |u_i| <= u_max_i), the checks of tests/python/test_ssp_defaults_*.py.

    PYTHONPATH=python .venv/bin/python -m ajfmu.ssp_omsimulator [--python PY] [SSP ...]

Exit status: 0 all clean (or OMSimulator absent: a message says so), 1 otherwise.
"""

import argparse
import csv
import os
import re
import shutil
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

import numpy as np

from . import cases, ssp

REPO = Path(__file__).resolve().parents[2]
SSP_DIR = REPO / "target" / "ssp"
LOG_LINE = re.compile(r"^\s*(error|warning)\b", re.IGNORECASE)
# The first steps of a generated pair compared with our Jacobi master (as test_ssp.py).
COMPARE_STEPS = 200
# OMSimulator's logging interval (0: after every step; an interval > 0 samples at the first
# step at least that long after the last sample, so with h = 0.1 ms the samples drift off
# the 1 ms grid); the checks pick the 1 ms samples out (`on_grid`).
LOGGING_INTERVAL = 0.0
SAMPLE_DT = 1e-3
# The signals recorded in the results run (OMSimulator names them <system>.<component>.<name>).
SIGNALS = r".*\.(plant\.x|controller\.u|controller\.e)\[.*"

# Runs inside OMSimulator's Python: argv = ssp, result csv, logging interval, regex.
DRIVER = r"""
import sys, warnings
warnings.simplefilter("always")
from OMSimulator import SSP
path, result, interval, regex = sys.argv[1:5]
model = SSP(path).instantiate()
model.setResultFile(result)
model.setLoggingInterval(float(interval))
model.removeSignalsFromResults(".*")
model.addSignalsToResults(regex)
model.initialize()
model.simulate()
model.terminate()
model.delete()
"""


def find_python(explicit=None):
    """The Python that imports OMSimulator, or None."""
    for py in (explicit, os.environ.get("OMSIMULATOR_PYTHON"), str(REPO / ".venv" / "bin" / "python")):
        if not py:
            continue
        try:
            r = subprocess.run([py, "-c", "import OMSimulator"], capture_output=True, timeout=120)
        except (OSError, subprocess.TimeoutExpired):
            continue
        if r.returncode == 0:
            return py
        if py == explicit:
            raise SystemExit(f"{py} cannot import OMSimulator:\n{r.stderr.decode()}")
    return None


def version(py):
    r = subprocess.run([py, "-c", "import OMSimulator as o; print(o.Capi.getVersion())"],
                       capture_output=True, text=True)
    return r.stdout.strip() or r.stderr.strip().splitlines()[-1]


def problems(text):
    """The error and warning lines of OMSimulator's output (and Python's)."""
    out = []
    for line in text.splitlines():
        if LOG_LINE.match(line) or "Warning:" in line or line.startswith("Traceback"):
            out.append(line.rstrip())
    return out


def run_defaults(py, path):
    """`python -m OMSimulator FILE` in an empty directory: (exit status, output, problem lines)."""
    with tempfile.TemporaryDirectory() as tmp:
        r = subprocess.run([py, "-m", "OMSimulator", str(Path(path).resolve())], cwd=tmp,
                           capture_output=True, text=True)
    text = r.stdout + r.stderr
    return r.returncode, text, problems(text)


def read_result(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    names = [n.strip().strip('"') for n in rows[0]]
    data = np.array([[float(v) for v in r] for r in rows[1:] if r and not r[0].startswith("#")])
    return {n: data[:, i] for i, n in enumerate(names)}


def run_results(py, path, tmp):
    """The archive through OMSimulator's Python API, x, u and e recorded after every step: ({"time", "<component>.<connector>"}, output, problem lines)."""
    result = Path(tmp) / (Path(path).stem + "_res.csv")
    r = subprocess.run([py, "-c", DRIVER, str(Path(path).resolve()), str(result),
                        repr(LOGGING_INTERVAL), SIGNALS],
                       cwd=tmp, capture_output=True, text=True)
    text = r.stdout + r.stderr
    if r.returncode != 0 or not result.exists():
        return None, text, problems(text) or [f"exit status {r.returncode}"]
    raw = read_result(result)
    # A time it logs twice (at an event and at the logging interval): keep the last row.
    t = raw["time"]
    keep = np.append(t[1:] != t[:-1], True)
    out = {}
    for name, values in raw.items():
        key = name.split(".", 1)[1] if name != "time" else "time"
        out[key] = values[keep]
    return out, text, problems(text)


def on_grid(run, dt=SAMPLE_DT):
    """The samples of `run` at the multiples of dt."""
    k = run["time"] / dt
    keep = np.abs(k - np.round(k)) < 1e-6
    return {name: values[keep] for name, values in run.items()}


def rebind(path, case, tmp):
    """A copy of the paper's archive whose SSD binds the sets of `case`."""
    out = Path(tmp) / f"{Path(path).stem}_case{case}.ssp"
    with zipfile.ZipFile(path) as src, zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as dst:
        for item in src.infolist():
            data = src.read(item.filename)
            if item.filename == "SystemStructure.ssd":
                data = data.replace(b'source="resources/case1_', f'source="resources/case{case}_'.encode())
            dst.writestr(item, data)
    return out


def check_paper(py, path, tmp):
    """Both cases of the paper's archive: RMSE (43) against Table 1 and x against our
    Jacobi driver. Returns (lines, problem lines)."""
    lines, bad = [], []
    for case in (1, 2):
        archive = path if case == 1 else rebind(path, case, tmp)
        run, _, found = run_results(py, archive, tmp)
        bad += [f"case {case} results run: {p}" for p in found]
        if run is None:
            continue
        run = on_grid(run)
        values = ssp.parameter_set(path, case)
        t = run["time"]
        x = np.column_stack([run["plant.x[1]"], run["plant.x[2]"]])
        r = ssp.rmse(t, x, values, every=1)
        ref = ssp.table1(f"proposed case {case}")
        ours = ssp.run_our_jacobi(path, case)
        k = min(len(t), len(ours["t"]))
        dt = float(np.max(np.abs(t[:k] - ours["t"][:k])))
        dx = float(np.max(np.abs(x[:k] - ours["x"][:k])))
        lines.append(f"case {case}: {len(t)} samples to t = {t[-1]:g} s; RMSE x1 {r[0]:.5f} m, "
                     f"x2 {r[1]:.5f} m; Table 1 {ref[0]:.5f}, {ref[1]:.5f} "
                     f"({100 * (r[0] / ref[0] - 1):+.2f} %, {100 * (r[1] / ref[1] - 1):+.2f} %); "
                     f"max |x - x_ours| {dx:.1e} m (times within {dt:.1e} s)")
        if t[-1] < cases.T_END - 1e-9:
            bad.append(f"case {case}: stopped at t = {t[-1]:g} s")
        if np.any(np.abs(r / ref - 1) > 0.01):
            bad.append(f"case {case}: RMSE more than 1 % from Table 1")
    return lines, bad


def check_pair(py, path, tmp):
    """A generated pair's archive at its defaults: the first COMPARE_STEPS steps against our
    Jacobi master, the end against the circle. Returns (lines, problem lines)."""
    run, _, found = run_results(py, path, tmp)
    bad = [f"results run: {p}" for p in found]
    if run is None:
        return [], bad
    run = on_grid(run)
    s = ssp.system(path)
    h = s["osp_step"]
    t = run["time"]
    x = ssp.vector(run, "plant.x")
    u = ssp.vector(run, "controller.u")
    ours = ssp.jacobi(path, COMPARE_STEPS)
    every = round(SAMPLE_DT / h)
    k = COMPARE_STEPS // every + 1
    ox = ssp.vector(ours, "plant.x")[::every][:k]
    dx = float(np.max(np.abs(x[:k] - ox)))
    du = float(np.max(np.abs(u[:k] - ssp.vector(ours, "controller.u")[::every][:k])))
    summary = ssp.tracking_summary(path, t, x, u, x[0])
    lines = [f"{len(t)} samples to t = {t[-1]:g} s (step {h:g} s); first {COMPARE_STEPS} steps: "
             f"max |x - x_ours| {dx:.1e} m, |u - u_ours| {du:.1e}; |x - xd| at the end {1e3 * summary['e_end']:.4f} mm "
             f"(radius {1e3 * summary['radius']:.2f} mm); max |u_i| / u_max_i "
             f"{summary['u_ratio']:.2f}"]
    if t[-1] < s["stop"] - 1e-9:
        bad.append(f"stopped at t = {t[-1]:g} s")
    if dx > 1e-9 or du > 1e-9 * max(1.0, float(np.max(np.abs(u[:k])))):
        bad.append(f"first {COMPARE_STEPS} steps differ from our Jacobi master: x by {dx:.1e} m, "
                   f"u by {du:.1e}")
    if not (summary["finite"] and summary["e_end"] < 0.01 * summary["radius"]
            and summary["u_ratio"] <= 1.0):
        bad.append("did not converge (|x - xd| at the end >= 1 % of the radius, or |u| > u_max)")
    return lines, bad


def main(argv=None):
    ap = argparse.ArgumentParser(prog="scripts/omsimulator-check", description=__doc__.split("\n\n")[0])
    ap.add_argument("--python", help="a Python that imports OMSimulator (default: "
                    "$OMSIMULATOR_PYTHON, then .venv/bin/python)")
    ap.add_argument("--defaults-only", action="store_true",
                    help="only the command-line run with OMSimulator's defaults")
    ap.add_argument("ssp", nargs="*", help="archives (default: target/ssp/*.ssp)")
    a = ap.parse_args(argv)
    py = find_python(a.python)
    if py is None:
        print("OMSimulator not found (no Python given by --python or $OMSIMULATOR_PYTHON, and "
              ".venv's does not import it): skipped. Build it as /work/shared/docs/importers.md "
              "\"OMSimulator\" says.")
        return 0
    paths = [Path(p) for p in a.ssp] or sorted(SSP_DIR.glob("*.ssp"))
    if not paths:
        print(f"no archive in {SSP_DIR}: run scripts/build-fmus first")
        return 1
    print(f"OMSimulator {version(py)} ({py})")
    failed = 0
    for path in paths:
        status, _, found = run_defaults(py, path)
        print(f"\n{path.name}: `python -m OMSimulator {path.name}`: exit status {status}, "
              f"{len(found)} error/warning lines")
        for line in found:
            print(f"    {line}")
        bad = list(found) + ([f"exit status {status}"] if status else [])
        if not a.defaults_only:
            with tempfile.TemporaryDirectory() as tmp:
                check = check_paper if path.name == "PlanarArmTracking.ssp" else check_pair
                lines, more = check(py, path, tmp)
            for line in lines:
                print(f"  {line}")
            for line in more:
                print(f"    {line}")
            bad += more
        print(f"  {'clean' if not bad else 'NOT clean'}")
        failed += bool(bad)
    print(f"\n{len(paths) - failed} of {len(paths)} archives clean")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
