"""The native runner `ajfmu-run` (issue 10) against the fmpy driver, and its spec checks.

The runner and python/ajfmu/cosim.py are two independent masters of the same packaged
FMUs with the same Gauss-Seidel coupling; they must give the same metrics to 1e-12:
RMSE (43) over the 1 ms samples and |e(T)| from the full 20 s case 1 (the session's
fmpy run of conftest), the peak |u| and the min |det Ĵ| over every step from a 1 s run
recorded at every step by fmpy (det Ĵ computed here from the recorded θ2 and ϕ̂k with
the closed form of src/robot.rs), and the time of the refused step of a diverging run.
"""

import csv
import io
import json
import math
import subprocess
from pathlib import Path

import numpy as np
import pytest

from ajfmu import cases, cosim

REPO = Path(__file__).resolve().parents[2]
RUNNER = REPO / "target" / "release" / "ajfmu-run"
TOL = 1e-12


def case_base(law, case):
    """The start values of cosim.run_case(law, case) as spec keys."""
    csv_, psv = cases.start_values(law, case)
    base = {f"controller.{k}": v for k, v in csv_.items()}
    base.update({f"plant.{k}": v for k, v in psv.items()})
    return base


def write_spec(tmp_path, name="spec.json", **spec):
    spec.setdefault("controller", str(cosim.CONTROLLER_FMU))
    spec.setdefault("plant", str(cosim.PLANT_FMU))
    spec.setdefault("h", 1e-4)
    path = tmp_path / name
    path.write_text(json.dumps(spec))
    return path


def run_runner(spec_path, *args, check=True):
    assert RUNNER.is_file(), f"{RUNNER} is missing: build it with scripts/build-fmus"
    p = subprocess.run([str(RUNNER), str(spec_path), *args], capture_output=True, text=True)
    if check:
        assert p.returncode == 0, p.stderr
    return p


def rows_of(text):
    return list(csv.DictReader(io.StringIO(text)))


def rel(a, b):
    return abs(a - b) / max(abs(b), 1e-300)


@pytest.mark.slow
def test_case1_rmse_and_final_error_equal_fmpy(tmp_path, case1_fmu_controller_fmu_plant):
    spec = write_spec(tmp_path, T=20.0, coupling="gauss-seidel",
                      base=case_base("proposed", 1))
    (row,) = rows_of(run_runner(spec).stdout)
    fm = case1_fmu_controller_fmu_plant
    r = cosim.rmse(fm)
    assert row["diverged_at"] == ""
    assert rel(float(row["rmse_x1"]), r[0]) < TOL, (row["rmse_x1"], r[0])
    assert rel(float(row["rmse_x2"]), r[1]) < TOL, (row["rmse_x2"], r[1])
    assert rel(float(row["err_T"]), cosim.error_norm_at_end(fm)) < TOL
    # and these are the numbers of the README's Table 1 row "proposed case 1"
    assert round(float(row["rmse_x1"]), 4) == 0.0376


def test_peak_u_and_min_det_equal_fmpy_every_step(tmp_path, controller_fmu, plant_fmu):
    t_end, h = 1.0, 1e-4
    base = case_base("proposed", 1)
    spec = write_spec(tmp_path, T=t_end, base=base)
    (row,) = rows_of(run_runner(spec).stdout)
    csv_, psv = cases.start_values("proposed", 1)
    ctrl, plant = cosim.FMUController(controller_fmu, csv_), cosim.FMUPlant(plant_fmu, psv)
    try:
        fm = cosim.simulate(ctrl, plant, h=h, t_end=t_end, record_dt=h,
                            circle=cases.circle_from(csv_))
    finally:
        ctrl.close()
        plant.close()
    assert len(fm["t"]) == round(t_end / h) + 1
    peak = float(np.max(np.abs(fm["u"])))
    phi, th2 = fm["phi_k_hat"], fm["theta"][:, 1]
    det = phi[:, 0] * (phi[:, 1] * np.sin(th2) + phi[:, 2] * np.cos(th2))
    assert rel(float(row["max_abs_u"]), peak) < TOL, (row["max_abs_u"], peak)
    assert rel(float(row["min_abs_det_J_hat"]), float(np.min(np.abs(det)))) < TOL


def test_det_j_hat_closed_form_is_the_jacobian_determinant():
    """The closed form the runner and the test use, against the determinant of Ĵ
    built entry by entry from (5) of the paper (x = ϕk1 [c1, s1] + ϕk2 [c12, s12]
    + ϕk3 [-s12, c12]), by central differences."""
    rng = np.random.default_rng(3)
    for _ in range(20):
        th = rng.uniform(-3, 3, 2)
        phi = rng.uniform(0.05, 0.5, 3)

        def x(t):
            c1, s1, c12, s12 = math.cos(t[0]), math.sin(t[0]), math.cos(t[0] + t[1]), \
                math.sin(t[0] + t[1])
            return np.array([phi[0] * c1 + phi[1] * c12 - phi[2] * s12,
                             phi[0] * s1 + phi[1] * s12 + phi[2] * c12])

        eps = 1e-6
        J = np.column_stack([(x(th + eps * e) - x(th - eps * e)) / (2 * eps)
                             for e in np.eye(2)])
        closed = phi[0] * (phi[1] * math.sin(th[1]) + phi[2] * math.cos(th[1]))
        assert abs(np.linalg.det(J) - closed) < 1e-8


def test_refused_step_is_recorded_and_the_sweep_goes_on(tmp_path):
    """(42) in case 1 diverges (README): the runner records the same refused step as
    the fmpy driver, and runs the next case to T."""
    base = case_base("42", 1)
    spec = write_spec(tmp_path, T=2.0, base=base,
                      cases=[{"controller.law": 3}, {"controller.law": 1}])
    rows = rows_of(run_runner(spec).stdout)
    assert [r["controller.law"] for r in rows] == ["3", "1"]
    fm = cosim.run_case("42", 1, t_end=2.0)
    assert fm["diverged_at"] is not None
    assert float(rows[0]["diverged_at"]) == fm["diverged_at"]
    assert rows[0]["err_T"] == ""
    assert rows[1]["diverged_at"] == "" and float(rows[1]["err_T"]) > 0


@pytest.mark.parametrize("entry, message", [
    ({"base": {"controller.alpah": 3.0}}, '"controller.alpah": AdaptiveJacobianController '
                                          'has no variable "alpah"'),
    ({"grid": {"plant.theta0[3]": [0.1]}}, 'has no variable "theta0[3]"'),
    ({"cases": [{"controller.law": 4}]}, '"controller.law" = 4 is above its max 3'),
    ({"cases": [{"controller.law": 0}]}, '"controller.law" = 0 is below its min 1'),
    ({"base": {"controller.law": 1.5}}, '"controller.law" = 1.5 must be an integer'),
    ({"base": {"controller.u[1]": 0.0}}, "only parameters and inputs can be set"),
    ({"base": {"arm.l1": 0.3}}, 'key "arm.l1" must be'),
    ({"grdi": {}}, 'unknown spec entry "grdi"'),
])
def test_bad_spec_is_refused_before_any_run(tmp_path, entry, message):
    spec = dict(T=0.01, grid={"plant.theta0[1]": [1.0, 1.2]})
    spec.update(entry)
    path = write_spec(tmp_path, **spec)
    p = run_runner(path, check=False)
    assert p.returncode != 0
    assert message in p.stderr, p.stderr
    assert p.stdout == ""


def test_range_from_the_model_description(tmp_path):
    """The declared min/max are read from the FMU: a Real with a declared range (if the
    FMUs declare any) is refused outside it, and accepted at its bounds."""
    from fmpy import read_model_description

    md = read_model_description(str(cosim.CONTROLLER_FMU))
    law = next(v for v in md.modelVariables if v.name == "law")
    path = write_spec(tmp_path, T=0.01, grid={"controller.law": [int(law.min), int(law.max)]})
    assert len(rows_of(run_runner(path).stdout)) == 2
    for md_path, comp in ((cosim.CONTROLLER_FMU, "controller"), (cosim.PLANT_FMU, "plant")):
        md = read_model_description(str(md_path))
        for v in md.modelVariables:
            if v.type == "Real" and v.causality == "parameter" and v.max is not None:
                bad = write_spec(tmp_path, name="bad.json", T=0.01,
                                 base={f"{comp}.{v.name}": float(v.max) * 2 + 1})
                p = run_runner(bad, check=False)
                assert p.returncode != 0 and f"{comp}.{v.name}" in p.stderr


def test_rows_do_not_depend_on_batching(tmp_path):
    spec = write_spec(tmp_path, T=0.2, base={"plant.max_substep": 1e-4},
                      grid={"plant.theta0[1]": [1.2, 1.5, 1.8], "plant.theta0[2]": [0.4, 0.6]},
                      cases=[{"controller.law": 1}, {"controller.law": 2}])
    listed = rows_of(run_runner(spec, "--list").stdout)
    assert len(listed) == 12
    # the first grid key varies slowest, cases innermost
    assert [(r["plant.theta0[1]"], r["plant.theta0[2]"], r["controller.law"])
            for r in listed[:4]] == [("1.2", "0.4", "1"), ("1.2", "0.4", "2"),
                                     ("1.2", "0.6", "1"), ("1.2", "0.6", "2")]
    whole = run_runner(spec).stdout.splitlines()
    parts = (run_runner(spec, "--runs", "7-11,0").stdout.splitlines()
             + run_runner(spec, "--runs", "3,1,2,4-6").stdout.splitlines()[1:])

    wall = whole[0].split(",").index("wall_s")

    def strip(lines):  # the rows without wall_s
        return sorted(",".join(c for i, c in enumerate(line.split(",")) if i != wall)
                      for line in lines[1:])

    assert parts[0] == whole[0]
    assert strip(parts) == strip(whole)
    assert len(set(strip(whole))) == 12


def test_serve_answers_each_batch_as_runs_would(tmp_path):
    """`--serve` (the runner scripts/sweep keeps per worker): the header once, then per
    line of run ids on stdin the rows `--runs` gives for them, then an empty line; the
    FMUs are loaded once for every batch; it ends at the end of stdin, and refuses a bad
    batch naming it."""
    spec = write_spec(tmp_path, T=0.2, base={"plant.max_substep": 1e-4},
                      grid={"plant.theta0[1]": [1.2, 1.5, 1.8], "plant.theta0[2]": [0.4, 0.6]})
    p = subprocess.run([str(RUNNER), str(spec), "--serve"], input="4,0\n\n5\n1-3\n",
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    header, *answers = p.stdout.split("\n", 1)[0], *p.stdout.split("\n", 1)[1].split("\n\n")
    assert answers[-1] == ""  # the last batch ends with its empty line too
    batches = [a.splitlines() for a in answers[:-1]]
    assert [len(b) for b in batches] == [2, 1, 3]
    wall = header.split(",").index("wall_s")

    def strip(lines):  # the rows without wall_s
        return [[c for i, c in enumerate(line.split(",")) if i != wall] for line in lines]

    for ids, rows in (("4,0", batches[0]), ("5", batches[1]), ("1-3", batches[2])):
        expected = run_runner(spec, "--runs", ids).stdout.splitlines()
        assert expected[0] == header
        assert strip(rows) == strip(expected[1:])
    p = subprocess.run([str(RUNNER), str(spec), "--serve"], input="1\n7\n0\n",
                       capture_output=True, text=True, timeout=120)
    assert p.returncode != 0
    assert 'batch "7"' in p.stderr and "run 7 does not exist" in p.stderr, p.stderr
    assert len(p.stdout.split("\n\n")) == 2  # batch 1 answered, nothing after the bad one


def test_example_specs_are_valid_and_the_readme_shows_one():
    """The example specs run on a fresh clone (paths relative to the checkout), and the
    spec of docs/sweeps.md is examples/sweeps/initial-pose.json."""
    specs = sorted((REPO / "examples" / "sweeps").glob("*.json"))
    assert specs
    for spec in specs:
        p = subprocess.run([str(RUNNER), str(spec), "--check"], capture_output=True,
                           text=True, cwd=REPO)
        assert p.returncode == 0, (spec, p.stderr)
    readme = (REPO / "docs" / "sweeps.md").read_text()
    section = readme.split("# Sweeps", 1)[1]
    block = section.split("```json\n", 1)[1].split("```", 1)[0]
    example = REPO / "examples" / "sweeps" / "initial-pose.json"
    assert json.loads(block) == json.loads(example.read_text())


def test_jacobi_coupling_equals_an_fmpy_jacobi_loop(tmp_path, controller_fmu, plant_fmu):
    """Jacobi (as libcosim, tests/python/test_masters.py, with t_k = k h): the runner's u at
    the 1 ms samples (--series) equal an fmpy loop's to 1e-12, and its RMSE is computed
    from the same samples; Gauss-Seidel gives clearly different u."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    h, steps = 1e-4, 5000
    names = cosim.CONTROLLER_INPUTS

    def slave(path, name):
        md = read_model_description(str(path))
        vr = {v.name: v.valueReference for v in md.modelVariables}
        s = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(path)),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        s.instantiate()
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        return s, vr

    c, cv = slave(controller_fmu, "controller")
    p, pv = slave(plant_fmu, "plant")
    cy, cu = [cv[n] for n in names], [cv["u[1]"], cv["u[2]"]]
    py, pu = [pv[n] for n in names], [pv["u[1]"], pv["u[2]"]]
    ce = [cv["e[1]"], cv["e[2]"]]
    try:
        for _ in range(2):
            y, u = p.getReal(py), c.getReal(cu)
            c.setReal(cy, y)
            p.setReal(pu, u)
        c.exitInitializationMode()
        p.exitInitializationMode()
        y, u = p.getReal(py), c.getReal(cu)
        us, es = [], []
        for k in range(steps + 1):
            t = k * h
            c.setReal(cy, y)
            c.doStep(t, h)
            if k % 10 == 0:
                us.append(c.getReal(cu))
                es.append(c.getReal(ce))
            if k == steps:
                break
            p.setReal(pu, u)
            p.doStep(t, h)
            y, u = p.getReal(py), c.getReal(cu)
    finally:
        for s in (c, p):
            s.terminate()
            s.freeInstance()
    rows = {}
    for coupling in ("jacobi", "gauss-seidel"):
        spec = write_spec(tmp_path, name=f"{coupling}.json", T=steps * h, coupling=coupling)
        series = tmp_path / coupling
        (rows[coupling],) = rows_of(run_runner(spec, "--series", str(series)).stdout)
        data = np.genfromtxt(series / "run-0.csv", delimiter=",", names=True)
        rows[coupling + "_u"] = np.column_stack([data["u1"], data["u2"]])
    us, es = np.array(us), np.array(es)
    du = np.max(np.abs(rows["jacobi_u"] - us) / np.maximum(np.abs(us), 1.0))
    assert du < TOL, du
    rmse = np.sqrt(np.mean(es * es, axis=0))
    assert rel(float(rows["jacobi"]["rmse_x1"]), rmse[0]) < TOL
    assert rel(float(rows["jacobi"]["rmse_x2"]), rmse[1]) < TOL
    dgs = np.max(np.abs(rows["gauss-seidel_u"] - us) / np.maximum(np.abs(us), 1.0))
    assert dgs > 1e-6, dgs


def test_real_ranges_come_from_the_fmus_model_description(tmp_path):
    """A copy of the controller FMU whose modelDescription.xml declares a range for the
    Real `alpha` (min 1, max 10): the runner refuses 10.5 and 0.5, naming the key, and
    accepts the bounds, so ranges are read from each FMU, not built into the runner."""
    import re
    import zipfile

    src = cosim.CONTROLLER_FMU
    fmu = tmp_path / "AdaptiveJacobianController.fmu"
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(fmu, "w", zipfile.ZIP_DEFLATED) as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename == "modelDescription.xml":
                xml = data.decode()
                m = re.search(r'<ScalarVariable name="alpha"[^>]*>\s*<Real [^>]*>', xml)
                real = re.sub(r'\s(min|max)="[^"]*"', "", m.group(0))
                real = real.replace("<Real ", '<Real min="1.0" max="10.0" ')
                xml = xml[:m.start()] + real + xml[m.end():]
                data = xml.encode()
            zout.writestr(item, data)
    for value, ok, why in ((10.5, False, "above its max 10"), (0.5, False, "below its min 1"),
                           (10.0, True, ""), (1.0, True, "")):
        spec = write_spec(tmp_path, controller=str(fmu), T=0.01,
                          base={"controller.alpha": value})
        p = run_runner(spec, "--check", check=False)
        assert (p.returncode == 0) == ok, p.stderr
        if not ok:
            assert f'"controller.alpha" = {value} is {why}' in p.stderr, p.stderr
