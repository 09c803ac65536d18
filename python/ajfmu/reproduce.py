"""Reproduce the paper's Table 1 and Figures 1-4 with the two FMUs.

    ajfmu reproduce [--h 1e-4] [--out out] [--jobs N] [--update-docs]

Runs the canonical cases of control-law.md at h = 1e-4 s: the proposed law (22) and
the comparison laws (41) and (42), each in cases 1 and 2, with the controller FMU driving
the plant FMU (Gauss-Seidel, fmpy). Every run is repeated with the independent Python
models (controller and arm) as a cross-check. Prints the RMSE table (43) beside the
paper's Table 1 and writes out/table1.json, out/table1.md and out/figure1..4.png, and
says whether the numbers are those of the committed docs/results/table1.json (bit for bit).
`--update-docs` also copies them to docs/results/ (what README.md shows), without the wall
times, so that a rerun of the same code leaves docs/results/ as it was, and pastes the table
into README.md (between <!-- results --> and <!-- /results -->).
"""

import argparse
import json
import math
import shutil
import sys
import time
from pathlib import Path

import numpy as np

from . import cases, cosim

LAWS = ("proposed", "41", "42")
CASES = (1, 2)

# The paper's percentage reductions of the RMSE of proposed case 2 against (41) and (42)
# (Sec. 4.2.2): x1 54.7 % and 33.1 %, x2 50.7 % and 50.4 %.
PAPER_REDUCTIONS = {"41": (54.7, 50.7), "42": (33.1, 50.4)}


def canonical_specs(h=cases.H_CANONICAL, controller="fmu", plant="fmu"):
    return [dict(law=law, case=case, controller=controller, plant=plant, h=h)
            for law in LAWS for case in CASES]


def summarize(result):
    """The numbers of one run that go into the table."""
    diverged = result["diverged_at"]
    return {
        # null for a run that diverged: it has no RMSE over 0..20 s
        "rmse": [float(v) for v in cosim.rmse(result)] if diverged is None else [None, None],
        "error_at_20s": None if diverged is not None else cosim.error_norm_at_end(result),
        "diverged_at": diverged,
        "diverged_because": result.get("diverged_because"),
        "max_abs_u": [float(v) for v in np.nanmax(np.abs(result["u"]), axis=0)],
        "wall_time": result.get("wall_time"),
    }


def table_rows(fmu_results, py_results, h):
    """Rows of table1.json; `py_results` (same order) may be None."""
    rows = []
    for i, r in enumerate(fmu_results):
        law, case = r["law"], r["case"]
        s = summarize(r)
        sp = summarize(py_results[i]) if py_results else None
        paper = cases.PAPER_TABLE1.get((law, case))
        rows.append({
            "name": cases.run_name(law, case),
            "law": cases.LAW_LABELS[law],
            "case": case,
            "rmse": s["rmse"],
            "paper": list(paper) if paper else None,
            "h": h,
            "error_at_20s": s["error_at_20s"],
            "diverged_at": s["diverged_at"],
            "diverged_because": s["diverged_because"],
            "max_abs_u": s["max_abs_u"],
            "wall_time_s": s["wall_time"],
            "python_models": sp and {"rmse": sp["rmse"], "error_at_20s": sp["error_at_20s"],
                                     "diverged_at": sp["diverged_at"]},
        })
    return rows


def _fmt(v, spec=".4f"):
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    return format(v, spec)


def reductions(rows):
    """Our RMSE reductions of proposed case 2 against (41) and (42) case 2, in %."""
    by = {(r["law"], r["case"]): r["rmse"] for r in rows}
    base = by[(cases.LAW_LABELS["proposed"], 2)]
    out = {}
    for law in ("41", "42"):
        other = by[(cases.LAW_LABELS[law], 2)]
        out[law] = [100.0 * (1 - b / o) if b is not None and o else None
                    for b, o in zip(base, other)]
    return out


def markdown_table(rows, h):
    lines = [
        f"RMSE (43) of x - xd over 0..20 s (1 ms samples), h = {h:g} s, both FMUs; "
        "paper = Table 1 of Zhou et al. 2020; Python = the independent Python models.",
        "",
        "| run | RMSE x1 (m) | RMSE x2 (m) | paper x1 | paper x2 | Python x1 | Python x2 "
        "| error at 20 s (mm) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        paper = r["paper"] or [None, None]
        py = r["python_models"]["rmse"] if r["python_models"] else [None, None]
        err = ("diverged at t = %.3f s" % r["diverged_at"] if r["diverged_at"] is not None
               else _fmt(1e3 * r["error_at_20s"], ".3f"))
        lines.append(f"| {r['name']} | {_fmt(r['rmse'][0])} | {_fmt(r['rmse'][1])} "
                     f"| {_fmt(paper[0])} | {_fmt(paper[1])} | {_fmt(py[0])} | {_fmt(py[1])} "
                     f"| {err} |")
    red = reductions(rows)
    lines += ["", "RMSE reduction of proposed case 2 against the comparison laws in case 2 "
              "(x1, x2):", "",
              "| against | ours x1 | ours x2 | paper x1 | paper x2 |", "|---|---|---|---|---|"]
    for law in ("41", "42"):
        ours = red[law]
        lines.append(f"| controller ({law}) | {_fmt(ours[0], '.1f')} % "
                     f"| {_fmt(ours[1], '.1f')} % | {PAPER_REDUCTIONS[law][0]} % "
                     f"| {PAPER_REDUCTIONS[law][1]} % |")
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------------------------------
# Figures
# ---------------------------------------------------------------------------------------

COLORS = {"proposed": "C0", "41": "C1", "42": "C2"}


def _valid(r, u_limit=1e4):
    """Samples before divergence (finite, |u| < u_limit A), so that a diverging run stays
    readable."""
    u = np.abs(r["u"]).max(axis=1)
    bad = ~(np.isfinite(u) & (u < u_limit) & np.isfinite(r["e"]).all(axis=1))
    n = int(np.argmax(bad)) if bad.any() else len(u)
    return slice(0, n)


def _label(r):
    name = cases.LAW_LABELS[r["law"]]
    if r["diverged_at"] is not None:
        name += f" (diverged at {r['diverged_at']:.2f} s)"
    return name


def plot_figure(results, case, path, title):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(15, 7.5), constrained_layout=True)
    gs = fig.add_gridspec(2, 3, width_ratios=[1.25, 1, 1])
    ax_path = fig.add_subplot(gs[:, 0])
    ax_e = [fig.add_subplot(gs[0, 1]), fig.add_subplot(gs[1, 1])]
    ax_u = [fig.add_subplot(gs[0, 2]), fig.add_subplot(gs[1, 2])]
    ref = results[0]
    ax_path.plot(ref["xd"][:, 0], ref["xd"][:, 1], "k--", lw=1.2, label="desired circle",
                 zorder=5)
    for r in results:
        sl = _valid(r)
        c = COLORS[r["law"]]
        # the proposed law is drawn first and wider, so that a law that follows it
        # closely (41) stays visible on top of it
        lw = 2.4 if r["law"] == "proposed" and len(results) > 1 else 0.9
        t = r["t"][sl]
        ax_path.plot(r["x"][sl, 0], r["x"][sl, 1], color=c, lw=lw, label=_label(r))
        for i in range(2):
            ax_e[i].plot(t, 1e3 * r["e"][sl, i], color=c, lw=lw, label=_label(r))
            ax_u[i].plot(t, r["u"][sl, i], color=c, lw=lw, label=_label(r))
    ax_path.plot(*ref["x"][0], "ko", ms=4)
    ax_path.annotate("x(0)", ref["x"][0], textcoords="offset points", xytext=(5, 5))
    ax_path.set_aspect("equal")
    ax_path.set_xlim(-0.35, 0.55)
    ax_path.set_ylim(0.05, 0.75)
    ax_path.set_xlabel("x1 (m)")
    ax_path.set_ylabel("x2 (m)")
    ax_path.set_title("(a) end-effector path")
    ax_path.legend(loc="lower left", fontsize=8)
    for i in range(2):
        ax_e[i].set_ylabel(f"Δx{i + 1} (mm)")
        ax_e[i].set_xlabel("t (s)")
        ax_e[i].set_ylim(-40, 40)
        ax_e[i].grid(alpha=0.3)
        ax_u[i].set_ylabel(f"u{i + 1} (A)")
        ax_u[i].set_xlabel("t (s)")
        ax_u[i].set_yscale("symlog", linthresh=1.0)
        ax_u[i].set_ylim(-1e4, 1e4)
        ax_u[i].grid(alpha=0.3)
    ax_e[0].set_title("(b) tracking errors (clipped to ±40 mm)")
    ax_u[0].set_title("(c) control currents (symlog)")
    ax_e[0].legend(fontsize=8)
    fig.suptitle(title)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_figures(results, out):
    by = {(r["law"], r["case"]): r for r in results}
    paths = []
    specs = [
        (1, ["proposed"], "figure1_case1_proposed.png",
         "Figure 1: proposed law (22), case 1 (constant KT)"),
        (1, list(LAWS), "figure2_case1_comparison.png",
         "Figure 2: laws (22), (41), (42), case 1"),
        (2, ["proposed"], "figure3_case2_proposed.png",
         "Figure 3: proposed law (22), case 2 (KT switches at 5 s and 13 s)"),
        (2, list(LAWS), "figure4_case2_comparison.png",
         "Figure 4: laws (22), (41), (42), case 2"),
    ]
    for case, laws, name, title in specs:
        path = out / name
        plot_figure([by[(law, case)] for law in laws], case, path, title)
        paths.append(path)
    return paths


# ---------------------------------------------------------------------------------------

DOCS_RESULTS = cosim.REPO / "docs" / "results"


def committed_rows(rows):
    """The rows as docs/results/table1.json keeps them: without the wall times, which change
    from run to run."""
    return [{k: v for k, v in r.items() if k != "wall_time_s"} for r in rows]


def compare_with_committed(rows, path=DOCS_RESULTS / "table1.json"):
    """The names of the runs whose numbers differ (in any bit) from `path`'s; None if
    there is no such file."""
    if not path.is_file():
        return None
    old = {r["name"]: r for r in committed_rows(json.loads(path.read_text()))}
    new = committed_rows(json.loads(json.dumps(rows)))
    return [r["name"] for r in new if old.get(r["name"]) != r] + \
        [name for name in old if name not in {r["name"] for r in new}]


def update_docs(out, figures):
    """Copies the results in `out` to docs/results/ (table1.json without wall times)."""
    DOCS_RESULTS.mkdir(parents=True, exist_ok=True)
    rows = json.loads((out / "table1.json").read_text())
    (DOCS_RESULTS / "table1.json").write_text(json.dumps(committed_rows(rows), indent=2)
                                              + "\n")
    for p in [out / "table1.md", *figures]:
        shutil.copyfile(p, DOCS_RESULTS / p.name)
    print(f"copied table1.json (without wall times), table1.md and the figures to "
          f"{DOCS_RESULTS}")
    readme = cosim.REPO / "README.md"
    text = readme.read_text()
    start, end = "<!-- results -->\n", "\n<!-- /results -->"
    i, j = text.index(start) + len(start), text.index(end)
    new = text[:i] + (out / "table1.md").read_text().strip() + text[j:]
    if new != text:
        readme.write_text(new)
        print(f"updated the table of {readme}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--h", type=float, default=cases.H_CANONICAL,
                    help="communication step (s), default 1e-4")
    ap.add_argument("--out", type=Path, default=cosim.REPO / "out")
    ap.add_argument("--jobs", type=int, default=None, help="worker processes")
    ap.add_argument("--no-python-crosscheck", action="store_true",
                    help="skip the runs with the Python models")
    ap.add_argument("--update-docs", action="store_true",
                    help="also copy the results to docs/results/ (README.md's copy)")
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    for p in (cosim.CONTROLLER_FMU, cosim.PLANT_FMU):
        if not p.is_file():
            sys.exit(f"{p} is missing: build the FMUs with scripts/build-fmus")

    wall = time.perf_counter()
    specs = canonical_specs(args.h)
    if not args.no_python_crosscheck:
        specs += canonical_specs(args.h, controller="python", plant="python")
    results = cosim.run_many(specs, args.jobs, progress="closed loops")
    fmu_results, py_results = results[:6], results[6:] or None
    rows = table_rows(fmu_results, py_results, args.h)

    (args.out / "table1.json").write_text(json.dumps(rows, indent=2) + "\n")
    md = markdown_table(rows, args.h)
    (args.out / "table1.md").write_text(md)
    figures = write_figures(fmu_results, args.out)
    print(md)
    for r in rows:
        if r["wall_time_s"] is not None:
            print(f"  {r['name']}: {r['wall_time_s']:.1f} s wall for "
                  f"{round(cases.T_END / args.h)} steps")
    print(f"wrote {args.out / 'table1.json'}, {args.out / 'table1.md'}, "
          + ", ".join(str(p.name) for p in figures)
          + f" ({time.perf_counter() - wall:.0f} s)")
    differ = compare_with_committed(rows)
    if differ is None:
        print("no docs/results/table1.json to compare with")
    elif differ:
        print("differs from docs/results/table1.json in: " + ", ".join(differ))
    else:
        print("same numbers as docs/results/table1.json, bit for bit")
    if args.update_docs:
        update_docs(args.out, figures)


if __name__ == "__main__":
    main()
