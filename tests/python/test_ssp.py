"""The closed loop as an SSP (target/ssp/PlanarArmTracking.ssp, written by
scripts/build-fmus): valid against the SSP 1.0 schemas (lxml with the schemas fmpy ships,
and pyssp-standard), its parameter sets equal to the
canonical cases of python/ajfmu/cases.py, its FMUs the ones built and clean under
`fmpy validate`, and it runs unchanged in two engines that are not ours:

- libcosim (libcosimpy 0.0.6, `CosimExecution.from_ssp_file`): case 1 for the full 20 s
  at the SSD's step agrees with our own driver (python/ajfmu/cosim.py) run under the same
  Jacobi sequence to 1e-12, and its RMSE (43) is within 2 % of Table 1 (docs/results,
  our Gauss-Seidel runs); case 2, selected by applying resources/case2.ssv, likewise.
- fmpy (`fmpy.ssp.simulation.simulate_ssp`): fmpy 0.3.32 does not apply the SSD's
  parameter bindings, so the .ssv is read and passed as `parameter_set`. Its master is
  pure Python (about 0.15 ms per step here, 30 s for the 20 s case), so it runs the
  first 2 s (20,000 steps, the transient that dominates the RMSE) of each case,
  compared to 1e-12 with the same sequence driven through our own fast FMU wrappers:
  fmpy steps every component from the connector values of the previous step (Jacobi),
  the connector values start at 0 (the first step sees zero inputs), and time advances
  by repeated addition of the step.

Finally `package-fmus --check-ssp` refuses archives with a connection to an unknown
connector, a unit mismatch across a connection, or an unknown parameter.
"""

import contextlib
import io
import json
import os
import re
import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest
from lxml import etree

from ajfmu import cases, cosim
from ajfmu.controller import circle_reference

REPO = Path(__file__).resolve().parents[2]
SSP = REPO / "target" / "ssp" / "PlanarArmTracking.ssp"
PACKER = REPO / "target" / "release" / "package-fmus"
H = 1e-4
H_NS = 100_000
STEPS = 200_000  # 20 s
TOLERANCE = 1e-12  # on |a - b| / max(|a|, 1)
SSD_NS = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
          "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
          "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues"}
COMPONENTS = {"controller": "resources/AdaptiveJacobianController.fmu",
              "plant": "resources/PlanarArmPlant.fmu"}


def max_relative_difference(a, b):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    assert a.shape == b.shape, (a.shape, b.shape)
    return float(np.max(np.abs(a - b) / np.maximum(np.abs(a), 1.0)))


@pytest.fixture(scope="module")
def ssp():
    assert SSP.is_file(), f"{SSP} is missing: scripts/build-fmus writes it"
    return SSP


def read_member(ssp_path, name):
    with zipfile.ZipFile(ssp_path) as z:
        return z.read(name)


def schema(name):
    import fmpy
    return etree.XMLSchema(file=str(Path(fmpy.__file__).parent / "ssp" / "schema" / name))


def parameter_set(ssp_path, case):
    """{name: value} of resources/case<N>.ssv, Integers as int, Reals as float."""
    root = etree.fromstring(read_member(ssp_path, f"resources/case{case}.ssv"))
    out = {}
    for p in root.iterfind("ssv:Parameters/ssv:Parameter", SSD_NS):
        (typed,) = list(p)
        kind = etree.QName(typed).localname
        out[p.get("name")] = int(typed.get("value")) if kind == "Integer" else float(
            typed.get("value"))
    return out


def split_by_component(values, variables):
    """{component: {name: value}} by which FMU has the variable (exactly one does)."""
    out = {c: {} for c in variables}
    for name, value in values.items():
        owners = [c for c, names in variables.items() if name in names]
        assert len(owners) == 1, (name, owners)
        out[owners[0]][name] = value
    return out


@pytest.fixture(scope="module")
def fmu_variables(ssp):
    from fmpy import read_model_description
    out = {}
    for component, source in COMPONENTS.items():
        md = read_model_description(io.BytesIO(read_member(ssp, source)))
        out[component] = {v.name for v in md.modelVariables}
    return out


# ---------------------------------------------------------------------------------------
# the archive
# ---------------------------------------------------------------------------------------

def test_the_archive_holds_the_ssd_the_fmus_as_built_and_both_parameter_sets(ssp):
    with zipfile.ZipFile(ssp) as z:
        names = set(z.namelist())
        assert {"SystemStructure.ssd", "resources/case1.ssv", "resources/case2.ssv",
                *COMPONENTS.values()} <= names
        for source in COMPONENTS.values():
            built = REPO / "target" / "fmu" / Path(source).name
            assert z.read(source) == built.read_bytes(), f"{source} is not the built FMU"


@pytest.mark.parametrize("member, xsd", [
    ("SystemStructure.ssd", "SystemStructureDescription.xsd"),
    ("resources/case1.ssv", "SystemStructureParameterValues.xsd"),
    ("resources/case2.ssv", "SystemStructureParameterValues.xsd"),
])
def test_valid_against_the_ssp_1_0_schemas(ssp, member, xsd):
    s = schema(xsd)
    doc = etree.parse(io.BytesIO(read_member(ssp, member)))
    assert s.validate(doc), "\n".join(str(e) for e in s.error_log)


def test_pyssp_standard_validates_the_archive(ssp):
    """A second validator: pyssp-standard (xmlschema, not libxml2) on the SSD and every
    .ssv, and its check of the connections' semantics (output -> input, one source per
    input, connectors that exist)."""
    import warnings

    from pyssp_standard.ssp import SSP as PysspArchive

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        with PysspArchive(str(ssp), mode="r") as archive:
            assert sorted(archive.resources) == sorted(
                ["AdaptiveJacobianController.fmu", "PlanarArmPlant.fmu", "case1.ssv",
                 "case2.ssv"])
            with archive.system_structure as ssd:
                ssd.__check_compliance__()  # raises on a schema violation
                assert ssd.system.check_connections(connector_not_in_system=True) == []
            sets = archive.ssv
            assert len(sets) == 2
            for ssv in sets:
                ssv.__check_compliance__()
                assert len(ssv.parameters) == len(parameter_set(ssp, 1))


def test_a_broken_ssd_fails_the_schema(ssp):
    """The schema check can fail: an SSD connection without its endConnector."""
    text = read_member(ssp, "SystemStructure.ssd").decode()
    broken = text.replace(' endConnector="u[1]"', "", 1)
    assert broken != text
    assert not schema("SystemStructureDescription.xsd").validate(
        etree.parse(io.BytesIO(broken.encode())))


def test_the_ssd_wires_the_loop_with_units_and_the_step(ssp):
    root = etree.fromstring(read_member(ssp, "SystemStructure.ssd"))
    connections = {(c.get("startElement"), c.get("startConnector"), c.get("endElement"),
                    c.get("endConnector"))
                   for c in root.iterfind(".//ssd:Connection", SSD_NS)}
    measured = [f"{n}[{i}]" for n in ("theta", "theta_dot", "x", "x_dot") for i in (1, 2)]
    expected = ({("plant", n, "controller", n) for n in measured}
                | {("controller", f"u[{i}]", "plant", f"u[{i}]") for i in (1, 2)})
    assert connections == expected
    units = {(c.getparent().getparent().get("name"), c.get("name")):
             c.find("ssc:Real", SSD_NS).get("unit")
             for c in root.iterfind(".//ssd:Connector", SSD_NS)}
    assert units[("plant", "theta_dot[1]")] == units[("controller", "theta_dot[1]")] == "rad/s"
    assert units[("controller", "u[2]")] == units[("plant", "u[2]")] == "A"
    experiment = root.find("ssd:DefaultExperiment", SSD_NS)
    assert float(experiment.get("startTime")) == 0.0
    assert float(experiment.get("stopTime")) == 20.0
    algorithm = experiment.find(".//{*}FixedStepAlgorithm")
    assert float(algorithm.get("baseStepSize")) == H
    bindings = [b.get("source") for b in root.iterfind(".//ssd:ParameterBinding", SSD_NS)]
    assert bindings == ["resources/case1.ssv"] * 2  # the default, on both components


@pytest.mark.parametrize("case", [1, 2])
def test_the_parameter_sets_are_the_canonical_cases_of_cases_py(ssp, case):
    """Rust (src/ssp/cases.rs) and Python (python/ajfmu/cases.py) declare the cases
    independently; they must agree name for name and value for value."""
    csv, psv = cases.start_values("proposed", case)
    expected = {**csv, **psv}
    got = parameter_set(ssp, case)
    assert sorted(got) == sorted(expected)
    for name, value in expected.items():
        assert type(got[name]) is type(value), name
        assert got[name] == value, name


def test_fmpy_validate_is_clean_on_each_fmu_inside(ssp, tmp_path):
    from fmpy.validation import validate_fmu
    for source in COMPONENTS.values():
        path = tmp_path / Path(source).name
        path.write_bytes(read_member(ssp, source))
        assert validate_fmu(str(path)) == [], source


# ---------------------------------------------------------------------------------------
# libcosim
# ---------------------------------------------------------------------------------------

def run_libcosim(ssp_path, steps=STEPS, step_size=H_NS, parameters=None):
    """x and u of libcosim's run of the .ssp, every step from 0: (t, x (n, 2), u (n, 2)).

    `parameters`: {name: value} applied as initial values after loading (a parameter set
    other than the SSD's default)."""
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    # ERROR: libcosim warns about each name of the shared parameter set that a
    # component does not have (SSP 1.0 says such names are ignored).
    log_output_level(CosimLogLevel.ERROR)
    kwargs = {} if step_size is None else {"step_size": step_size}
    execution = CosimExecution.from_ssp_file(str(ssp_path), **kwargs)
    index = {s.name.decode(): s.index for s in execution.slave_infos()}
    assert sorted(index) == ["controller", "plant"]
    variables = {c: {v.name.decode(): v for v in execution.slave_variables(i)}
                 for c, i in index.items()}
    for component, values in split_by_component(
            parameters or {}, {c: set(v) for c, v in variables.items()}).items():
        for name, value in values.items():
            ref = variables[component][name].reference
            if isinstance(value, int):
                assert execution.integer_initial_value(index[component], ref, value), name
            else:
                assert execution.real_initial_value(index[component], ref, value), name
    observer = CosimObserver.create_time_series(buffer_size=steps + 10)
    assert execution.add_observer(observer)
    series = [("plant", "x[1]"), ("plant", "x[2]"), ("controller", "u[1]"),
              ("controller", "u[2]")]
    for c, n in series:
        observer.start_time_series(index[c], variables[c][n].reference, CosimVariableType.REAL)
    assert execution.step(steps), "libcosim step failed"
    assert execution.status().current_time == steps * H_NS
    columns = []
    for c, n in series:
        # libcosimpy 0.0.6 returns one sample less than asked for when from_step = 0:
        # step 0 (the values after initialization) and steps 1..n are read separately
        ref = variables[c][n].reference
        t0, s0, v0 = observer.time_series_real_samples(index[c], ref, from_step=0,
                                                       sample_count=2)
        times, step_numbers, values = observer.time_series_real_samples(
            index[c], ref, from_step=1, sample_count=steps)
        times, step_numbers, values = (list(t0) + list(times), list(s0) + list(step_numbers),
                                       list(v0) + list(values))
        assert step_numbers == list(range(steps + 1)), (c, n)
        columns.append(values)
    t = np.asarray(times, dtype=float) / 1e9
    data = np.array(columns).T
    return t, data[:, 0:2], data[:, 2:4]


def run_our_jacobi(ssp_path, case, t_end=cases.T_END):
    """Our driver (cosim.simulate), libcosim's Jacobi sequence, the .ssv's parameters."""
    from fmpy import read_model_description
    values = parameter_set(ssp_path, case)
    names = {c: {v.name for v in read_model_description(str(path)).modelVariables}
             for c, path in (("controller", cosim.CONTROLLER_FMU), ("plant", cosim.PLANT_FMU))}
    by = split_by_component(values, names)
    controller = cosim.FMUController(cosim.CONTROLLER_FMU, by["controller"])
    try:
        plant = cosim.FMUPlant(cosim.PLANT_FMU, by["plant"])
        try:
            return cosim.simulate(controller, plant, h=H, t_end=t_end,
                                  circle=cases.circle_from(values), scheme="jacobi")
        finally:
            plant.close()
    finally:
        controller.close()


def libcosim_rmse(t, x, values):
    """RMSE (43) over the 1 ms samples 0..20 s of x - xd, xd from the parameter set."""
    every = 10
    center, radius, rate, phase = cases.circle_from(values)
    ts, xs = t[::every], x[::every]
    xd = np.array([circle_reference(ti, center, radius, rate, phase)[0] for ti in ts])
    return np.sqrt(np.mean((xs - xd) ** 2, axis=0))


def table1(name):
    rows = json.loads((REPO / "docs" / "results" / "table1.json").read_text())
    (row,) = [r for r in rows if r["name"] == name]
    return np.array(row["rmse"])


@pytest.fixture(scope="module")
def libcosim_case1(ssp):
    return run_libcosim(ssp)


def test_libcosim_takes_the_step_from_the_ssd_annotation(ssp):
    """Without step_size, libcosimpy 0.0.6 uses the SSD's osp:FixedStepAlgorithm."""
    t, x, _ = run_libcosim(ssp, steps=10, step_size=None)
    assert t[-1] == pytest.approx(10 * H, abs=1e-15)


def test_libcosim_case1_agrees_with_our_driver_under_its_jacobi_sequence(ssp, libcosim_case1):
    t, x, u = libcosim_case1
    ours = run_our_jacobi(ssp, 1)
    every = 10
    assert len(ours["t"]) == STEPS // every + 1
    assert np.array_equal(t[::every], ours["t"])
    assert max_relative_difference(x[::every], ours["x"]) <= TOLERANCE
    # libcosim's u after step n comes from the controller's step n - 1; the driver
    # records u with the samples the step read
    assert max_relative_difference(u[1::every], ours["u"][:-1]) <= TOLERANCE


def test_libcosim_case1_rmse_is_table1_within_2_percent(ssp, libcosim_case1):
    t, x, _ = libcosim_case1
    rmse = libcosim_rmse(t, x, parameter_set(ssp, 1))
    reference = table1("proposed case 1")
    assert np.all(np.abs(rmse / reference - 1) <= 0.02), (rmse, reference)


def test_libcosim_case2_from_case2_ssv_is_table1_within_2_percent(ssp):
    values = parameter_set(ssp, 2)
    t, x, _ = run_libcosim(ssp, parameters=values)
    rmse = libcosim_rmse(t, x, values)
    reference = table1("proposed case 2")
    assert np.all(np.abs(rmse / reference - 1) <= 0.02), (rmse, reference)
    # The RMSE of cases 1 and 2 differ by less than 2 %, so check that case 2 is what
    # ran: libcosim = our driver with case2.ssv under the same sequence.
    ours = run_our_jacobi(ssp, 2)
    assert max_relative_difference(x[::10], ours["x"]) <= TOLERANCE


# ---------------------------------------------------------------------------------------
# fmpy
# ---------------------------------------------------------------------------------------

FMPY_STOP = 2.0


def fmpy_parameter_set(ssp_path, case, fmu_variables):
    """resources/case<N>.ssv as fmpy's simulate_ssp wants it: system-level names
    ("controller.alpha"), since fmpy 0.3.32 does not apply the SSD's bindings."""
    from fmpy.ssp.ssd import read_ssv
    ps = read_ssv(str(ssp_path), resource=f"resources/case{case}.ssv")
    for p in ps.parameters:
        (component,) = [c for c, names in fmu_variables.items() if p.name in names]
        p.name = f"{component}.{p.name}"
    return ps


def fmpy_sequence(ssp_path, case, stop_time):
    """fmpy's simulate_ssp sequence through our FMU wrappers: Jacobi, connector values
    starting at 0, t accumulated. Rows: (t, plant x after the step, controller u after)."""
    from fmpy import read_model_description
    values = parameter_set(ssp_path, case)
    names = {c: {v.name for v in read_model_description(str(path)).modelVariables}
             for c, path in (("controller", cosim.CONTROLLER_FMU), ("plant", cosim.PLANT_FMU))}
    by = split_by_component(values, names)
    c = cosim.FMUController(cosim.CONTROLLER_FMU, by["controller"])
    p = cosim.FMUPlant(cosim.PLANT_FMU, by["plant"])
    try:
        p.initialize()
        c.initialize()
        y, u = [0.0] * 8, [0.0] * 2
        t, rows = 0.0, []
        get_x = p.real_getter(["x[1]", "x[2]"])
        while t < stop_time:
            c.set_plant_outputs(y)
            c.do_step(t, H)
            u_next = c.get_u()
            p.set_u(u)
            p.do_step(t, H)
            y, u = p.outputs(), u_next
            rows.append((t, *get_x(), *u))
            t += H
    finally:
        c.close()
        p.close()
    return np.array(rows)


@pytest.mark.parametrize("case", [1, 2])
def test_fmpy_simulate_ssp_runs_the_ssp_with_the_ssv(ssp, fmu_variables, case):
    from fmpy.ssp.simulation import simulate_ssp
    ps = fmpy_parameter_set(ssp, case, fmu_variables)
    result = simulate_ssp(str(ssp), stop_time=FMPY_STOP, step_size=H, parameter_set=ps)
    expected = fmpy_sequence(ssp, case, FMPY_STOP)
    got = np.column_stack([result["time"], result["plant.x[1]"], result["plant.x[2]"],
                           result["controller.u[1]"], result["controller.u[2]"]])
    assert got.shape == expected.shape
    assert max_relative_difference(got, expected) <= TOLERANCE
    # the parameter set made the difference: without it the FMUs' defaults run
    if case == 2:
        default = simulate_ssp(str(ssp), stop_time=0.05, step_size=H)
        assert max_relative_difference(default["controller.u[1]"],
                                       result["controller.u[1]"][:len(default)]) > 1e-6


# ---------------------------------------------------------------------------------------
# bad input: package-fmus --check-ssp
# ---------------------------------------------------------------------------------------

def check_ssp(path):
    assert PACKER.is_file(), f"{PACKER} is missing: scripts/build-fmus builds it"
    return subprocess.run([str(PACKER), "--check-ssp", str(path)], capture_output=True,
                          text=True)


def tampered(ssp_path, tmp_path, member, old, new):
    out = tmp_path / f"tampered-{abs(hash((member, old, new)))}.ssp"
    with zipfile.ZipFile(ssp_path) as src, zipfile.ZipFile(out, "w") as dst:
        for item in src.infolist():
            data = src.read(item)
            if item.filename == member:
                text = data.decode()
                assert text.count(old) == 1, old
                data = text.replace(old, new).encode()
            dst.writestr(item, data)
    return out


def test_check_ssp_accepts_the_built_archive(ssp):
    proc = check_ssp(ssp)
    assert proc.returncode == 0, proc.stderr
    assert "match the FMUs" in proc.stdout


@pytest.mark.parametrize("member, old, new, message", [
    ("SystemStructure.ssd",
     'startConnector="x_dot[1]" endElement="controller" endConnector="x_dot[1]"',
     'startConnector="x_dot[1]" endElement="controller" endConnector="xdot[1]"',
     'connection plant.x_dot[1] -> controller.xdot[1]: unknown connector "xdot[1]" of controller'),
    ("SystemStructure.ssd",
     'startConnector="theta[2]" endElement="controller"',
     'startConnector="x[2]" endElement="controller"',
     "connection plant.x[2] -> controller.theta[2]: unit mismatch, m -> rad"),
    ("resources/case2.ssv", 'name="Gamma_k[2]"', 'name="Gamma_K[2]"',
     'resources/case2.ssv: parameter "Gamma_K[2]": unknown parameter'),
])
def test_check_ssp_refuses_bad_input_with_a_clear_message(ssp, tmp_path, member, old, new,
                                                          message):
    proc = check_ssp(tampered(ssp, tmp_path, member, old, new))
    assert proc.returncode == 1
    assert message in proc.stderr, proc.stderr
    assert "refused" in proc.stderr


# ---------------------------------------------------------------------------------------
# README.md's libcosim example, run verbatim
# ---------------------------------------------------------------------------------------

def test_readme_ssp_example_runs_case1_in_libcosim(ssp):
    text = (REPO / "README.md").read_text()
    match = re.search(r"<!-- ssp-example -->\s*```python\n(.*?)```", text, re.S)
    assert match, "README.md lost its marked libcosim example"
    out = io.StringIO()
    cwd = os.getcwd()
    os.chdir(REPO)
    try:
        with contextlib.redirect_stdout(out):
            exec(compile(match.group(1), "README.md SSP example", "exec"),
                 {"__name__": "__readme__"})
    finally:
        os.chdir(cwd)
    printed = out.getvalue()
    found = re.search(r"tracking error at t = 20\.0 s: ([-+0-9.]+) mm, ([-+0-9.]+) mm",
                      printed)
    assert found, printed
    # Table 1's run ends 1.4 mm from the circle (Gauss-Seidel); libcosim's Jacobi run
    # must end as close (the arm starts 0.67 m away)
    e1, e2 = float(found.group(1)), float(found.group(2))
    assert (e1 * e1 + e2 * e2) ** 0.5 < 3.0
