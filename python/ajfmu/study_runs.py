"""Closed-loop runs of a study through the native runner `ajfmu-run` (and `scripts/sweep`
over it), for any controller and plant pair (issue 18): the shared piece of the
robustness study (python/ajfmu/robustness.py), its side experiment
(python/ajfmu/gamma_k_probe.py) and the tests that used the former driver
examples/robustness_study (removed).

A study is a list of `Run`s; `spec_of` turns them into one runner spec whose `cases` are
the runs (each with its own h, T, record_dt, parameters, measurement noise and delay, KT
schedule: the runner's master options, runner/src/spec.rs), so that run i of the spec is
the i-th Run. `run_study` runs the spec (through `ajfmu.sweep`, resumable, with --jobs
workers; or, for a few runs, one runner process) and `summary` turns each CSV row into
the study's metrics:

- `outcome`: `diverged` if a step was refused (`t_stop` = its t), else `converged` if
  |e(T)| < 3 mm (CONVERGED_M), else `bounded`;
- `err_final_m` = err_T, `rmse_x<i>_m` = rmse_x<i>, `rmse_late_m`: the RMSE of |e| over
  the samples of the last quarter [0.75 T_LATE, T_LATE] (the window columns);
- `peak_u_A` = max_abs_u, `min_det_m2` = min_abs_det_J_hat_sampled (the paper's
  controller) and `min_sigma` = min_sigma_J_hat (every controller with a Ĵ);
- `phi_k_in_box`: ϕ̂k within [phi_k_min, phi_k_max] after every controller step (the
  runner's `track` min and max of each ϕ̂k entry);
- with the controller's online step-size check (output step_bound; the study sets
  step_check = online unless the run sets it): `min_step_bound_s` (whole run),
  `min_step_bound_transient_s` (first T_TRANSIENT s), `t_min_step_bound`,
  `t_step_bound_exceeded` (first t with step_bound < h; NaN: never), and `warning_steps`.
"""

import csv
import json
import math
import subprocess
from dataclasses import dataclass, field
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
RUNNER = REPO / "target" / "release" / "ajfmu-run"
CONVERGED_M = 3e-3
# The start transient of the step study (python/ajfmu/step_modes.py uses the same 0.1 s).
T_TRANSIENT = 0.1
# The last quarter of the study's 20 s runs.
T_LATE = 20.0
STEP_CHECK_ONLINE = 2


@dataclass
class Run:
    """One closed loop: id, communication step h, end time, the FMUs' start values (FMI
    names), the measurement noise (standard deviation on x, m), delay (steps) and seed,
    and whether the master tells the controller the plant's scheduled KT(t)."""
    id: str
    h: float
    t_end: float
    controller: dict = field(default_factory=dict)
    plant: dict = field(default_factory=dict)
    noise: float = 0.0
    delay: int = 0
    seed: int = 1
    follow_kt: bool = False


def rust_number(x):
    """How the runner writes a window bound in a column name (Rust's f64 Display)."""
    x = float(x)
    return str(int(x)) if x.is_integer() else repr(x)


def _variables(fmu):
    from ajfmu.cosim import load_fmu

    return {v.name for v in load_fmu(fmu)[1].modelVariables}


def spec_of(runs, controller_fmu, plant_fmu):
    """The runner spec of `runs` (one case per run, in order)."""
    names = _variables(controller_fmu)
    has_bound = "step_bound" in names
    p = sum(1 for n in names if n.startswith("phi_k_hat["))
    cases = []
    for r in runs:
        steps = max(1, round(r.t_end / r.h))
        every = max(1, round(1e-3 / r.h))
        c = dict(r.controller)
        if has_bound and "step_check" not in c:
            c["step_check"] = STEP_CHECK_ONLINE
        case = {"h": r.h, "T": steps * r.h, "record_dt": every * r.h,
                "noise.x": r.noise, "noise_seed": r.seed, "delay_steps": r.delay,
                "kt_from_plant": bool(r.follow_kt)}
        case.update({f"controller.{k}": v for k, v in c.items()})
        case.update({f"plant.{k}": v for k, v in r.plant.items()})
        cases.append(case)
    track = [f"controller.phi_k_hat[{i}]" for i in range(1, p + 1)]
    if has_bound:
        track.insert(0, {"key": "controller.step_bound", "below_h": True})
    return {"controller": str(controller_fmu), "plant": str(plant_fmu),
            "h": 1e-3, "T": 1.0,
            "windows": [[0.0, T_TRANSIENT], [0.75 * T_LATE, T_LATE]],
            "track": track, "cases": cases}


def run_study(runs, controller_fmu, plant_fmu, out_dir, jobs=2, use_sweep=True,
              runner=RUNNER):
    """Runs `runs`; returns {run id: summary}. With `use_sweep`, through ajfmu.sweep
    (Dask, `jobs` workers; out_dir/runs.csv is resumed if it holds some of them)."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    spec = spec_of(runs, controller_fmu, plant_fmu)
    spec_path = out_dir / "spec.json"
    spec_path.write_text(json.dumps(spec))
    out = out_dir / "runs.csv"
    if use_sweep:
        from ajfmu import sweep

        sweep.sweep(spec_path, out, workers=jobs, runner=runner, progress=True,
                    log=lambda *a: None)
    else:
        assert Path(runner).is_file(), f"{runner} is missing: build it with scripts/build-fmus"
        with out.open("w") as f:
            subprocess.run([str(runner), str(spec_path)], stdout=f, check=True)
    rows = {int(r["run"]): r for r in csv.DictReader(out.open())}
    return {r.id: summary(r, rows[i]) for i, r in enumerate(runs)}


def _num(v):
    return float(v) if v not in ("", None) else math.nan


def summary(run, row):
    """The study's metrics (module doc) of one runner row of `run`."""
    t_end = round(run.t_end / run.h) * run.h
    div = row["diverged_at"] != ""
    err = _num(row["err_T"])
    s = {"id": run.id,
         "outcome": "diverged" if div else ("converged" if err < CONVERGED_M else "bounded"),
         "t_stop": _num(row["diverged_at"]) if div else t_end,
         "err_final_m": math.nan if div else err}
    m = 1
    while f"rmse_x{m + 1}" in row:
        m += 1
    for i in range(1, m + 1):
        s[f"rmse_x{i}_m"] = math.nan if div else _num(row[f"rmse_x{i}"])
    a, b = rust_number(0.75 * T_LATE), rust_number(T_LATE)
    late = [_num(row[f"rmse_x{i}_{a}_{b}"]) for i in range(1, m + 1)]
    s["rmse_late_m"] = math.nan if div else math.sqrt(sum(v * v for v in late))
    s["peak_u_A"] = _num(row["max_abs_u"])
    s["min_det_m2"] = _num(row["min_abs_det_J_hat_sampled"])
    s["min_sigma"] = _num(row["min_sigma_J_hat"])
    in_box = True
    i = 1
    while f"min_controller.phi_k_hat[{i}]" in row:
        lo = float(run.controller.get(f"phi_k_min[{i}]", -math.inf))
        hi = float(run.controller.get(f"phi_k_max[{i}]", math.inf))
        in_box &= (_num(row[f"min_controller.phi_k_hat[{i}]"]) >= lo
                   and _num(row[f"max_controller.phi_k_hat[{i}]"]) <= hi)
        i += 1
    s["phi_k_in_box"] = "true" if in_box else "false"
    s["warning_steps"] = int(row["warning_steps"])
    bound = "controller.step_bound"
    if f"min_{bound}" in row:
        s["min_step_bound_s"] = _num(row[f"min_{bound}"])
        s["min_step_bound_transient_s"] = _num(
            row[f"min_{bound}_{rust_number(0.0)}_{rust_number(T_TRANSIENT)}"])
        s["t_min_step_bound"] = _num(row[f"t_min_{bound}"])
        s["t_step_bound_exceeded"] = _num(row[f"t_below_h_{bound}"])
    k = 1
    while f"phi_k_hat{k}_T" in row:
        s[f"phi_k_hat{k}"] = _num(row[f"phi_k_hat{k}_T"])
        k += 1
    k = 1
    while f"phi_a_hat{k}_T" in row:
        s[f"phi_a_hat{k}"] = _num(row[f"phi_a_hat{k}_T"])
        k += 1
    return s


FIELDS = ["id", "outcome", "t_stop", "err_final_m", "rmse_x1_m", "rmse_x2_m", "rmse_x3_m",
          "rmse_late_m", "peak_u_A", "min_det_m2", "min_sigma", "phi_k_in_box",
          "warning_steps", "min_step_bound_s", "min_step_bound_transient_s",
          "t_min_step_bound", "t_step_bound_exceeded"]


def write_summaries(summaries, path):
    """The summaries as one CSV (the study's out/robustness/runs.csv)."""
    keys = list(FIELDS)
    for s in summaries:
        keys += [k for k in s if k not in keys]
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys, lineterminator="\n")
        w.writeheader()
        for s in summaries:
            w.writerow({k: s.get(k, "") for k in keys})
