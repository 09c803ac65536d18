"""The closed loop as an SSP (target/ssp/PlanarArmTracking.ssp, written by
scripts/build-fmus): valid against the SSP 1.0 schemas (lxml with the schemas fmpy ships,
and pyssp-standard), one parameter set per component per case equal to the
canonical cases of python/ajfmu/cases.py, its FMUs the ones built and clean under
`fmpy validate`, the step declared for libcosim and OMSimulator, and it runs unchanged in
two engines that are not ours:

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

A third engine, ecos (ecospy), runs both cases for 20 s as well. Finally
`package-fmus --check-ssp` refuses archives with a connection to an unknown
connector, a unit mismatch across a connection, or an unknown parameter.

The SSPs of the pairs generated from robots/robots.txt (target/ssp/<Name>Tracking.ssp,
`package-fmus --robot ... --ssp` in scripts/build-fmus) pass the same checks, and short
runs in libcosim (at the SSD's step, its own default) and in fmpy's simulate_ssp (with the
SSD's step and experiment, `ajfmu.ssp.fmpy_options`) agree to 1e-12 with our own Jacobi
master over fmpy's FMU2Slave (`ajfmu.ssp.jacobi`) under each engine's sequence; the full
default experiments of both engines are tests/python/test_ssp_defaults.py.
"""

import contextlib
import io
import os
import re
import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest
from lxml import etree

from ajfmu import cases
from ajfmu import ssp as ssp_run

REPO = Path(__file__).resolve().parents[2]
PACKER = REPO / "target" / "release" / "package-fmus"
H, H_NS, STEPS = ssp_run.H, ssp_run.H_NS, ssp_run.STEPS
TOLERANCE = 1e-12  # on |a - b| / max(|a|, 1)
SSD_NS = ssp_run.NS
COMPONENTS = ssp_run.COMPONENTS
max_relative_difference = ssp_run.max_relative_difference
read_member = ssp_run.read_member
parameter_set = ssp_run.parameter_set


@pytest.fixture(scope="module")
def ssp():
    assert ssp_run.SSP.is_file(), f"{ssp_run.SSP} is missing: scripts/build-fmus writes it"
    return ssp_run.SSP


def schema(name):
    import fmpy
    return etree.XMLSchema(file=str(Path(fmpy.__file__).parent / "ssp" / "schema" / name))


# ---------------------------------------------------------------------------------------
# the archive
# ---------------------------------------------------------------------------------------

SETS = [f"resources/case{n}_{c}.ssv" for n in (1, 2) for c in ("controller", "plant")]


def test_the_archive_holds_the_ssd_the_fmus_as_built_and_both_parameter_sets(ssp):
    with zipfile.ZipFile(ssp) as z:
        names = set(z.namelist())
        assert {"SystemStructure.ssd", *SETS, *COMPONENTS.values()} <= names
        assert not any(n.endswith(".ssv") for n in names - set(SETS))
        for source in COMPONENTS.values():
            built = REPO / "target" / "fmu" / Path(source).name
            assert z.read(source) == built.read_bytes(), f"{source} is not the built FMU"


@pytest.mark.parametrize("member, xsd", [
    ("SystemStructure.ssd", "SystemStructureDescription.xsd"),
    *[(s, "SystemStructureParameterValues.xsd") for s in SETS],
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
                ["AdaptiveJacobianController.fmu", "PlanarArmPlant.fmu",
                 *[Path(s).name for s in SETS]])
            with archive.system_structure as ssd:
                ssd.__check_compliance__()  # raises on a schema violation
                assert ssd.system.check_connections(connector_not_in_system=True) == []
            sets = archive.ssv
            assert len(sets) == 4
            for ssv in sets:
                ssv.__check_compliance__()
                assert len(ssv.parameters) == len(ssp_run.read_ssv(
                    ssp, f"resources/{Path(ssv.file_path).name}"))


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
    # case 1, the default: each component its own set
    assert bindings == ["resources/case1_controller.ssv", "resources/case1_plant.ssv"]


def test_each_parameter_set_names_only_parameters_of_its_component(ssp):
    """One set per component per case: OMSimulator applies every name of a bound set to
    the component and logs an error for each it lacks (docs/compatibility.md). Checked
    against the model descriptions inside the archive, read by fmpy."""
    from fmpy import read_model_description

    for component, source in COMPONENTS.items():
        md = read_model_description(io.BytesIO(read_member(ssp, source)))
        parameters = {v.name for v in md.modelVariables if v.causality == "parameter"}
        for case in (1, 2):
            names = set(ssp_run.read_ssv(ssp, f"resources/case{case}_{component}.ssv"))
            assert names and names <= parameters, (component, case, names - parameters)


def check_oms_and_osp_step(ssp, h):
    """libcosim's osp:FixedStepAlgorithm and OMSimulator's oms:SimulationInformation
    declare the same step `h`; OMSimulator's solver is its fixed-step master oms_ma and
    every component names it (as OMSimulatorPython's SSD reader wants it)."""
    s = ssp_run.system(ssp)
    assert s["osp_step"] == h
    (name,) = s["oms_solvers"]
    assert s["oms_solvers"][name] == ("oms_ma", h)
    assert set(s["oms_solver"].values()) == {name}


def test_the_step_is_declared_for_libcosim_and_omsimulator(ssp):
    check_oms_and_osp_step(ssp, H)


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

run_libcosim = ssp_run.run_libcosim
run_our_jacobi = ssp_run.run_our_jacobi
libcosim_rmse = ssp_run.rmse
table1 = ssp_run.table1


@pytest.fixture(scope="module")
def libcosim_case1(ssp):
    return run_libcosim(ssp)


def test_libcosim_takes_the_step_from_the_ssd_annotation(ssp):
    """Without step_size, libcosimpy 0.0.6 uses the SSD's osp:FixedStepAlgorithm."""
    t, x, _ = run_libcosim(ssp, steps=10, step_size=None)
    assert t[-1] == pytest.approx(10 * H, abs=1e-15)


@pytest.mark.slow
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


@pytest.mark.slow
def test_libcosim_case1_rmse_is_table1_within_2_percent(ssp, libcosim_case1):
    t, x, _ = libcosim_case1
    rmse = libcosim_rmse(t, x, parameter_set(ssp, 1))
    reference = table1("proposed case 1")
    assert np.all(np.abs(rmse / reference - 1) <= 0.02), (rmse, reference)


@pytest.mark.slow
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


@pytest.mark.slow
@pytest.mark.parametrize("case", [1, 2])
def test_fmpy_simulate_ssp_runs_the_ssp_with_the_ssv(ssp, case):
    got = ssp_run.run_fmpy(ssp, case, FMPY_STOP)
    expected = ssp_run.fmpy_sequence(ssp, case, FMPY_STOP)
    assert got.shape == expected.shape
    # t accumulates rounding, so `while t < stop` makes one step more than stop / h
    assert len(got) == round(FMPY_STOP / H) + 1
    assert max_relative_difference(got, expected) <= TOLERANCE
    # the parameter set made the difference: without it the FMUs' defaults run
    if case == 2:
        from fmpy.ssp.simulation import simulate_ssp
        default = simulate_ssp(str(ssp), stop_time=0.05, step_size=H)
        assert max_relative_difference(default["controller.u[1]"],
                                       got[:len(default), 3]) > 1e-6


# ---------------------------------------------------------------------------------------
# ecos (ecospy), a third engine
# ---------------------------------------------------------------------------------------

@pytest.mark.slow
@pytest.mark.parametrize("case", [1, 2])
def test_ecos_runs_both_cases_for_20_s_like_libcosim(ssp, case):
    """ecos applies case1.ssv when `init` names the bound set, and case2.ssv set value by
    value before `init`. Its master is Jacobi like libcosim's, but it advances time by
    repeated addition (3e-11 s off libcosim's integer-ns points after 20 s), so it agrees
    with our Jacobi driver to 1e-9 instead of bit for bit."""
    values = parameter_set(ssp, case)
    t, x = ssp_run.run_ecos(ssp, case)
    assert len(t) == STEPS // 10 + 1
    rmse = libcosim_rmse(t, x, values, every=1)
    reference = table1(f"proposed case {case}")
    assert np.all(np.abs(rmse / reference - 1) <= 0.02), (rmse, reference)
    ours = run_our_jacobi(ssp, case)
    assert np.max(np.abs(t - ours["t"])) < 1e-9
    assert max_relative_difference(x, ours["x"]) <= 1e-9


def test_ecos_applies_both_components_sets_of_the_named_case(ssp):
    """The two sets of case 1 are both named case1: ecos's init(parameter_set="case1")
    applies each to its component (the plant's RK4 sub-step 1e-4 s of the case, not its
    default 2.5e-5 s; the controller's Kp = alpha Kv as the case computes it, one ulp
    above its default 11.2), init() without a name neither."""
    from ecospy import EcosLib, EcosSimulation

    EcosLib.set_log_level("err")
    got = {}
    for name in ("case1", None):
        sim = EcosSimulation(step_size=H, ssp_path=str(ssp))
        try:
            assert sim.init(parameter_set=name) if name else sim.init()
            got[name] = (sim.get_real("plant::max_substep"), sim.get_real("controller::Kp[1]"))
            sim.terminate()
        finally:
            sim.free()
    values = parameter_set(ssp, 1)
    assert got["case1"] == (values["max_substep"], values["Kp[1]"]) == (1e-4, 3.2 * 3.5)
    assert got[None] == (2.5e-5, 11.2) and 3.2 * 3.5 != 11.2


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
    ("resources/case2_controller.ssv", 'name="Gamma_k[2]"', 'name="Gamma_K[2]"',
     'resources/case2_controller.ssv: parameter "Gamma_K[2]": unknown parameter'),
    ("resources/case1_plant.ssv", 'name="l1"', 'name="alpha"',
     'resources/case1_plant.ssv: parameter "alpha": unknown parameter, not a variable of '
     'plant, which binds the set'),
])
def test_check_ssp_refuses_bad_input_with_a_clear_message(ssp, tmp_path, member, old, new,
                                                          message):
    proc = check_ssp(tampered(ssp, tmp_path, member, old, new))
    assert proc.returncode == 1
    assert message in proc.stderr, proc.stderr
    assert "refused" in proc.stderr


# ---------------------------------------------------------------------------------------
# docs/ssp.md's libcosim example, run verbatim
# ---------------------------------------------------------------------------------------

def test_readme_ssp_example_runs_case1_in_libcosim(ssp):
    text = (REPO / "docs" / "ssp.md").read_text()
    match = re.search(r"<!-- ssp-example -->\s*```python\n(.*?)```", text, re.S)
    assert match, "docs/ssp.md lost its marked libcosim example"
    out = io.StringIO()
    cwd = os.getcwd()
    os.chdir(REPO)
    try:
        with contextlib.redirect_stdout(out):
            exec(compile(match.group(1), "docs/ssp.md SSP example", "exec"),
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


# ---------------------------------------------------------------------------------------
# the SSPs of the generated pairs (robots/robots.txt, package-fmus --robot ... --ssp)
# ---------------------------------------------------------------------------------------

def robot_names():
    lines = (REPO / "robots" / "robots.txt").read_text().splitlines()
    return [line.split()[0] for line in lines if line.strip() and not line.startswith("#")]


GENERATED_STEPS = 200  # a short run at the SSD's step


@pytest.fixture(scope="module", params=robot_names())
def generated_ssp(request):
    path = REPO / "target" / "ssp" / f"{request.param}Tracking.ssp"
    assert path.is_file(), f"{path} is missing: scripts/build-fmus writes it"
    return request.param, path


def test_a_generated_ssp_is_valid_and_wires_the_pair_by_name(generated_ssp):
    name, ssp = generated_ssp
    assert check_ssp(ssp).returncode == 0
    with zipfile.ZipFile(ssp) as z:
        members = set(z.namelist())
    assert {f"resources/{name}Controller.fmu", f"resources/{name}Plant.fmu",
            "resources/default_controller.ssv", "resources/default_plant.ssv"} <= members
    s = schema("SystemStructureDescription.xsd")
    assert s.validate(etree.parse(io.BytesIO(read_member(ssp, "SystemStructure.ssd"))))
    for member in ("resources/default_controller.ssv", "resources/default_plant.ssv"):
        v = schema("SystemStructureParameterValues.xsd")
        assert v.validate(etree.parse(io.BytesIO(read_member(ssp, member)))), member
    system = ssp_run.system(ssp)
    from fmpy import read_model_description
    md = {c: read_model_description(io.BytesIO(read_member(ssp, src)))
          for c, src in system["components"].items()}
    variables = {c: {v.name: v for v in m.modelVariables} for c, m in md.items()}
    # every plant output that the controller has as an input, and u back, nothing else
    expected = {("plant", n, "controller", n) for n, v in variables["plant"].items()
                if v.causality == "output" and getattr(variables["controller"].get(n),
                                                       "causality", None) == "input"}
    expected |= {("controller", n, "plant", n) for n, v in variables["controller"].items()
                 if v.causality == "output" and getattr(variables["plant"].get(n),
                                                        "causality", None) == "input"}
    assert set(system["connections"]) == expected
    n = sum(1 for v in variables["plant"] if v.startswith("u["))
    assert sum(1 for c in system["connections"] if c[1].startswith("u[")) == n >= 2
    # the controller's default experiment and step, declared for both engines
    experiment = md["controller"].defaultExperiment
    assert (system["start"], system["stop"]) == (float(experiment.startTime),
                                                 float(experiment.stopTime))
    check_oms_and_osp_step(ssp, float(experiment.stepSize))
    # one set per component: each names only (and every one of) its parameters, at the
    # start values of its FMU
    for c in ("controller", "plant"):
        values = ssp_run.read_ssv(ssp, f"resources/default_{c}.ssv")
        parameters = {k: v for k, v in variables[c].items() if v.causality == "parameter"}
        assert set(values) == set(parameters), c
        for k, value in values.items():
            assert value == type(value)(parameters[k].start), (c, k)


def test_libcosim_runs_a_generated_ssp_with_its_defaults_like_our_jacobi_master(generated_ssp):
    _, ssp = generated_ssp
    t, x, u = run_libcosim(ssp, steps=GENERATED_STEPS, step_size=None)
    ours = ssp_run.jacobi(ssp, GENERATED_STEPS)
    assert np.array_equal(t, ours["time"])
    assert max_relative_difference(x, np.column_stack(
        [ours["plant.x[1]"], ours["plant.x[2]"]])) <= TOLERANCE
    assert max_relative_difference(u, np.column_stack(
        [ours["controller.u[1]"], ours["controller.u[2]"]])) <= TOLERANCE
    assert np.all(np.isfinite(u)) and np.ptp(x[:, 0]) > 0  # the arm moves


def test_fmpy_runs_a_generated_ssp_with_the_ssds_settings_like_our_jacobi_master(generated_ssp):
    """fmpy's simulate_ssp with the SSD's step and experiment (`fmpy_options`) equals our
    model of its master sequence. That sequence starts every connector at 0, so the
    controller's first step sees θ = 0, x = 0, which no arm inside its ϕ̂k box measures:
    it holds u = 0 and latches the start at its second step, on the plant's x (before
    that rule, issue 22, every generated pair's plant refused a step here). Not the SSD's
    parameter sets: they hold the start values, so the run with them is the same."""
    from fmpy.ssp.simulation import simulate_ssp

    name, ssp = generated_ssp
    options = ssp_run.fmpy_options(ssp)
    assert set(options) == {"start_time", "stop_time", "step_size"}
    h = options["step_size"]
    options["stop_time"] = options["start_time"] + GENERATED_STEPS * h
    got = simulate_ssp(str(ssp), **options)
    ours = ssp_run.jacobi(ssp, GENERATED_STEPS, zero_start=True)
    assert len(got) == len(ours["time"])
    assert max_relative_difference(got["time"], ours["time"]) <= TOLERANCE
    n = sum(1 for k in ours if k.startswith("controller.u["))
    keys = [f"plant.x[{i}]" for i in range(1, n + 1)] + [f"controller.u[{i}]"
                                                          for i in range(1, n + 1)]
    for key in keys:
        assert max_relative_difference(got[key], ours[key]) <= TOLERANCE, key
    # the first step held u = 0; then the controller drives the arm
    assert all(got[f"controller.u[{i}]"][0] == 0.0 for i in range(1, n + 1))
    assert any(np.any(got[f"controller.u[{i}]"] != 0.0) for i in range(1, n + 1))
    with_sets = simulate_ssp(str(ssp), **options,
                             parameter_set=ssp_run.fmpy_parameter_set(ssp))
    for key in keys:
        assert max_relative_difference(with_sets[key], got[key]) == 0.0, key


LIBCOSIM_WARNINGS = """
import sys
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
log_output_level(CosimLogLevel.WARNING)
execution = CosimExecution.from_ssp_file(sys.argv[1])
assert execution.step(10)
"""


@pytest.mark.parametrize("name", ["PlanarArm", *robot_names()])
def test_libcosim_logs_no_warning_on_an_ssp(name):
    """libcosim at its WARNING level, loading the archive with its defaults and stepping:
    nothing logged (with the former set shared by both components it warned once per
    name the other component has: 116 times for the PlanarArmTracking.ssp of 551de15)."""
    import sys
    path = REPO / "target" / "ssp" / f"{name}Tracking.ssp"
    proc = subprocess.run([sys.executable, "-c", LIBCOSIM_WARNINGS, str(path)],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    logged = [line for line in (proc.stdout + proc.stderr).splitlines()
              if "[warning]" in line or "[error]" in line]
    assert logged == [], logged[:5]
