"""Replays the cross-check inputs through Reference-FMUs' C `fmusim` (scripts/fmusim-replay).

For each FMU of docs/cross-check/ (the paper's controller, plant and null model) and each
fmusim given: `fmusim --log-level warning --stop-time 0.1 --output-interval 0.0001
--input-file <Model>_in.csv --output-file OUT <Model>.fmu` on the FMI 2.0 archive
(target/fmu) with the FMI 2 fmusim, on the FMI 3.0 archive (target/fmu3, docs/fmi3.md) with
the FMI 3 fmusim; then the outputs against <Model>_ref.csv at every communication point.
A run passes if fmusim exits 0, prints nothing at log level `warning` (no warning, no
error), and every output equals the reference to TOLERANCE relative to max(|ref|, 1).

fmusim (modelica/Reference-FMUs tag v0.0.39, the last with the C fmusim) is built beside
the project, never by it (docs/compatibility.md, "Checked by hand", says how); no test
depends on it. Without a fmusim (neither option nor FMUSIM2 / FMUSIM3 in the environment)
this says so and exits 0.

FMI 3 files: the cross-check files name scalars as FMI 2 does (`theta[1]`, `theta[2]`);
an FMI 3 archive has the array `theta`. The input file given to fmusim 3 has one column
per array, its cell the elements separated by spaces (fmusim's `FMIParseValues`), and
an array column of fmusim's output is split the same way back into `theta[1]`, ...
"""
import argparse
import csv
import os
import re
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
CROSS_CHECK = ROOT / "docs" / "cross-check"
FMU_DIRS = {2: ROOT / "target" / "fmu", 3: ROOT / "target" / "fmu3"}
MODELS = ["AdaptiveJacobianController", "PlanarArmPlant", "NullController"]
TOLERANCE = 1e-12
_ELEMENT = re.compile(r"^(.*)\[(\d+)\]$")


def read_csv(path):
    """(names, rows of strings) of a CSV with a header row."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def read_opt(path):
    """The `<Model>_ref.opt` settings: {"StartTime": 0.0, "StopTime": 0.1, ...}."""
    out = {}
    for line in Path(path).read_text().splitlines():
        if "," in line:
            key, value = line.split(",", 1)
            out[key.strip()] = float(value)
    return out


def group_arrays(names, rows):
    """Scalar columns `a[1]`, `a[2]`, ... (in order, contiguous) -> one column `a` whose
    cells hold the elements separated by spaces; other columns unchanged. Raises
    ValueError if the elements of an array are not 1..n in order."""
    out_names, groups = [], []
    for i, name in enumerate(names):
        m = _ELEMENT.match(name)
        base, index = (m.group(1), int(m.group(2))) if m else (name, None)
        if index is not None and out_names and out_names[-1] == base and groups[-1][1]:
            if index != len(groups[-1][0]) + 1:
                raise ValueError(f"{name}: elements of {base} out of order")
            groups[-1][0].append(i)
            continue
        if index is not None and index != 1:
            raise ValueError(f"{name}: elements of {base} out of order")
        out_names.append(base)
        groups.append(([i], index is not None))
    out_rows = [[" ".join(row[i] for i in cols) for cols, _ in groups] for row in rows]
    return out_names, out_rows


def split_arrays(names, rows):
    """The inverse of group_arrays for a parsed result: {scalar name: [float per row]}; a
    column whose cells hold several numbers becomes `name[1]`, `name[2]`, ..."""
    out = {}
    for j, name in enumerate(names):
        cells = [row[j].split() for row in rows]
        n = len(cells[0]) if cells else 1
        if any(len(c) != n for c in cells):
            raise ValueError(f"{name}: rows with different element counts")
        if n == 1 and not _ELEMENT.match(name):
            out[name] = [float(c[0]) for c in cells]
        else:
            for k in range(n):
                out[name if n == 1 else f"{name}[{k + 1}]"] = [float(c[k]) for c in cells]
    return out


def write_csv(path, names, rows):
    with open(path, "w", newline="") as f:
        w = csv.writer(f, quoting=csv.QUOTE_MINIMAL, lineterminator="\n")
        w.writerow(names)
        w.writerows(rows)


def compare(result, reference):
    """(rows compared, max |result - ref| / max(|ref|, 1), missing columns) over the
    reference's columns; the time columns must agree to the same tolerance."""
    names, rows = reference
    ref = {n: [float(r[j]) for r in rows] for j, n in enumerate(names)}
    missing = [n for n in ref if n not in result]
    worst = 0.0
    n_rows = len(rows)
    for name, values in ref.items():
        if name in missing:
            continue
        got = result[name]
        if len(got) != n_rows:
            return n_rows, float("inf"), missing + [f"{name} ({len(got)} rows)"]
        for a, b in zip(got, values):
            worst = max(worst, abs(a - b) / max(abs(b), 1.0))
    return n_rows, worst, missing


def replay(fmusim, version, model, out_dir, fmu_dir=None):
    """One replay; a dict of what happened."""
    fmu = (fmu_dir or FMU_DIRS[version]) / f"{model}.fmu"
    folder = CROSS_CHECK / model
    opt = read_opt(folder / f"{model}_ref.opt")
    names, rows = read_csv(folder / f"{model}_in.csv")
    if version == 3:
        names, rows = group_arrays(names, rows)
    out_dir.mkdir(parents=True, exist_ok=True)
    input_file = out_dir / f"{model}_fmi{version}_in.csv"
    output_file = out_dir / f"{model}_fmi{version}_out.csv"
    write_csv(input_file, names, rows)
    output_file.unlink(missing_ok=True)
    cmd = [str(fmusim), "--log-level", "warning",
           "--start-time", repr(opt["StartTime"]), "--stop-time", repr(opt["StopTime"]),
           "--output-interval", repr(opt["StepSize"]),
           "--input-file", str(input_file), "--output-file", str(output_file), str(fmu)]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    printed = (proc.stdout + proc.stderr).strip()
    run = {"model": model, "version": version, "cmd": cmd, "returncode": proc.returncode,
           "printed": printed, "rows": 0, "max_rel": float("inf"), "missing": []}
    if output_file.is_file():
        out_names, out_rows = read_csv(output_file)
        result = split_arrays(out_names, out_rows)
        run["rows"], run["max_rel"], run["missing"] = compare(
            result, read_csv(folder / f"{model}_ref.csv"))
    run["ok"] = (proc.returncode == 0 and not printed and not run["missing"]
                 and run["max_rel"] <= TOLERANCE)
    return run


def main(argv=None):
    ap = argparse.ArgumentParser(
        prog="ajfmu fmusim-replay", description=__doc__.splitlines()[0],
        epilog="Exit status: 0 if every run passed (or no fmusim was given), 1 otherwise.")
    ap.add_argument("--fmusim2", type=Path, default=os.environ.get("FMUSIM2"),
                    help="the FMI 2 fmusim (default: $FMUSIM2)")
    ap.add_argument("--fmusim3", type=Path, default=os.environ.get("FMUSIM3"),
                    help="the FMI 3 fmusim (default: $FMUSIM3)")
    ap.add_argument("--out", type=Path, default=ROOT / "target" / "fmusim",
                    help="where the input and output files of each run go")
    ap.add_argument("--models", nargs="+", default=MODELS, choices=MODELS)
    args = ap.parse_args(argv)
    given = {v: p for v, p in ((2, args.fmusim2), (3, args.fmusim3)) if p}
    if not given:
        print("fmusim-replay: skipped, no fmusim given (--fmusim2 / --fmusim3, or "
              "FMUSIM2 / FMUSIM3)")
        return 0
    failed = 0
    for version, fmusim in given.items():
        if not Path(fmusim).is_file():
            ap.error(f"--fmusim{version} {fmusim}: no such file")
        for model in args.models:
            r = replay(fmusim, version, model, args.out)
            failed += not r["ok"]
            print(f"{'ok  ' if r['ok'] else 'FAIL'} FMI {version} {model}: exit "
                  f"{r['returncode']}, {r['rows']} rows, max |out - ref| / max(|ref|, 1) = "
                  f"{r['max_rel']:.2e}" + (f", missing {r['missing']}" if r["missing"] else "")
                  + (f", printed:\n{r['printed']}" if r["printed"] else ", nothing printed"))
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
