"""The closed loop as an SSP (target/ssp/PlanarArmTracking.ssp, and <Name>Tracking.ssp of
a generated pair) in engines that are not ours.

- `system(ssp)`: what the SSD says (components, bound parameter sets, connections, the
  default experiment, the step of libcosim's and of OMSimulator's annotation);
- `parameter_set(ssp, case)`: the values of resources/case<N>_<component>.ssv (one set per
  component per case);
- `fmpy_options(ssp)`: the arguments that make fmpy's simulate_ssp run the archive at the
  SSD's experiment and step (fmpy 0.3.32 reads neither the default experiment nor a step
  annotation: its defaults are stop 1 s and a step of stop / 100), not its parameter sets
  (fmpy applies no binding either; `fmpy_parameter_set` gives them);
- `jacobi(ssp, steps)`: our own Jacobi master over fmpy's FMU2Slave for any pair, from the
  SSD's connections and bound sets (the reference libcosim and fmpy are compared with);
- `libcosim_series(ssp, steps, ...)`, `run_libcosim(ssp, ...)`: the archive in libcosim
  (libcosimpy), every output (x and u) at every step;
- `run_fmpy_defaults(ssp)`: fmpy's simulate_ssp with `fmpy_options`, every parameter at
  its default; `tracking_summary(ssp, run)`: |e| at the end, |u| / u_max of such a run;
- `run_our_jacobi(ssp, case)`: our driver (cosim.simulate) under libcosim's Jacobi sequence
  with the same parameter set;
- `fmpy_parameter_set`, `run_fmpy(ssp, case, stop)`: the archive in fmpy's simulate_ssp,
  which does not apply the SSD's parameter bindings (the .ssv is passed explicitly);
- `fmpy_sequence(ssp, case, stop)`: fmpy's master sequence driven through our FMU wrappers;
- `run_ecos(ssp, case)`: the archive in ecos (ecospy), a third engine.

`python -m ajfmu.ssp` runs both cases in libcosim and ecos for 20 s and prints their RMSE (43)
beside Table 1 (docs/results/table1.json) and the difference to our driver, and times
fmpy's simulate_ssp (the numbers quoted in docs/ssp.md).
"""

import argparse
import io
import json
import time
import zipfile
from pathlib import Path

import numpy as np

from . import cases, cosim
from .controller import circle_reference

REPO = Path(__file__).resolve().parents[2]
SSP = REPO / "target" / "ssp" / "PlanarArmTracking.ssp"
H = 1e-4
H_NS = 100_000
STEPS = 200_000  # 20 s
NS = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
      "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
      "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
      "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations",
      "oms": "https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd"}
COMPONENTS = {"controller": "resources/AdaptiveJacobianController.fmu",
              "plant": "resources/PlanarArmPlant.fmu"}


def max_relative_difference(a, b):
    """max |a - b| / max(|a|, 1) (the masters' tolerance measure)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    assert a.shape == b.shape, (a.shape, b.shape)
    return float(np.max(np.abs(a - b) / np.maximum(np.abs(a), 1.0)))


def read_member(ssp_path, name):
    with zipfile.ZipFile(ssp_path) as z:
        return z.read(name)


def read_ssv(ssp_path, member):
    """{name: value} of the parameter set `member` of the archive, Integers as int, Reals
    as float."""
    from lxml import etree

    root = etree.fromstring(read_member(ssp_path, member))
    out = {}
    for p in root.iterfind("ssv:Parameters/ssv:Parameter", NS):
        (typed,) = list(p)
        kind = etree.QName(typed).localname
        value = typed.get("value")
        out[p.get("name")] = int(value) if kind == "Integer" else float(value)
    return out


def case_sets(ssp_path, case):
    """{component: {name: value}} of the case `case` (a number, or a name like "default"):
    resources/<case>_<component>.ssv of each component."""
    name = f"case{case}" if isinstance(case, int) else case
    return {c: read_ssv(ssp_path, f"resources/{name}_{c}.ssv")
            for c in system(ssp_path)["components"]}


def parameter_set(ssp_path, case):
    """{name: value} of both components' sets of case <N> (the paper's names are disjoint)."""
    out = {}
    for values in case_sets(ssp_path, case).values():
        assert not set(values) & set(out), "a name in both components' sets"
        out.update(values)
    return out


def system(ssp_path):
    """What SystemStructure.ssd says: components {name: FMU source}, bindings {name: [.ssv
    sources]}, connections [(start element, connector, end element, connector)], start,
    stop, the step of libcosim's osp:FixedStepAlgorithm and of OMSimulator's
    oms:SimulationInformation (None where absent) and OMSimulator's solver per component."""
    from lxml import etree

    root = etree.fromstring(read_member(ssp_path, "SystemStructure.ssd"))
    sys_ = root.find("ssd:System", NS)
    components, bindings, oms_solver = {}, {}, {}
    for c in sys_.iterfind("ssd:Elements/ssd:Component", NS):
        components[c.get("name")] = c.get("source")
        bindings[c.get("name")] = [b.get("source") for b in
                                   c.iterfind("ssd:ParameterBindings/ssd:ParameterBinding", NS)]
        info = c.find("ssd:Annotations/ssc:Annotation[@type='org.openmodelica']"
                      "/oms:Annotations/oms:SimulationInformation", NS)
        oms_solver[c.get("name")] = None if info is None else info.get("name")
    connections = [(c.get("startElement"), c.get("startConnector"), c.get("endElement"),
                    c.get("endConnector")) for c in sys_.iterfind("ssd:Connections/ssd:Connection", NS)]
    experiment = root.find("ssd:DefaultExperiment", NS)
    osp = experiment.find(".//osp:FixedStepAlgorithm", NS)
    solvers = {s.get("name"): s for s in sys_.iterfind(
        "ssd:Annotations/ssc:Annotation[@type='org.openmodelica']/oms:Annotations/"
        "oms:SimulationInformation", NS)}
    return {"components": components, "bindings": bindings, "connections": connections,
            "start": float(experiment.get("startTime")), "stop": float(experiment.get("stopTime")),
            "osp_step": None if osp is None else float(osp.get("baseStepSize")),
            "oms_solvers": {n: (s.get("method"), float(s.get("fixedStepSize")))
                            for n, s in solvers.items()},
            "oms_solver": oms_solver}


def fmu_variables(ssp_path):
    """{component: set of variable names} from the model descriptions inside the archive."""
    from fmpy import read_model_description

    return {component: {v.name for v in read_model_description(
                io.BytesIO(read_member(ssp_path, source))).modelVariables}
            for component, source in system(ssp_path)["components"].items()}


def split_by_component(values, variables):
    """{component: {name: value}} by which FMU has the variable (exactly one must)."""
    out = {c: {} for c in variables}
    for name, value in values.items():
        owners = [c for c, names in variables.items() if name in names]
        if len(owners) != 1:
            raise KeyError(f"{name} is a variable of {owners or 'no component'}")
        out[owners[0]][name] = value
    return out


def libcosim_series(ssp_path, steps, step_size=None, parameters=None, series=None):
    """libcosim's run of the archive: {"time": (n+1,), "<component>.<variable>": (n+1,)} at
    steps 0..n (0: the values after initialization), for every Real variable of `series`
    ([(component, name)]; default: every output of every component).

    `parameters` ({name: value}) are applied as initial values after loading: how a
    parameter set other than the SSD's default is selected (libcosimpy 0.0.6 has no
    argument for it). `step_size` (ns) None: the SSD's osp:FixedStepAlgorithm step, as
    libcosim does when it is left out."""
    from libcosimpy.CosimEnums import CosimVariableCausality, CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    # ERROR: libcosim's default level logs every FMI call
    log_output_level(CosimLogLevel.ERROR)
    kwargs = {} if step_size is None else {"step_size": step_size}
    h_ns = step_size if step_size is not None else round(system(ssp_path)["osp_step"] * 1e9)
    execution = CosimExecution.from_ssp_file(str(ssp_path), **kwargs)
    index = {s.name.decode(): s.index for s in execution.slave_infos()}
    infos = {c: {v.name.decode(): v for v in execution.slave_variables(i)}
             for c, i in index.items()}
    variables = {c: {n: v.reference for n, v in vs.items()} for c, vs in infos.items()}
    if series is None:
        series = [(c, n) for c, vs in infos.items() for n, v in vs.items()
                  if v.causality == CosimVariableCausality.OUTPUT.value
                  and v.type == CosimVariableType.REAL.value]
    by = split_by_component(parameters or {}, {c: set(v) for c, v in variables.items()})
    for component, values in by.items():
        for name, value in values.items():
            ref = variables[component][name]
            if isinstance(value, int):
                ok = execution.integer_initial_value(index[component], ref, value)
            else:
                ok = execution.real_initial_value(index[component], ref, value)
            if not ok:
                raise RuntimeError(f"libcosim refused the initial value of {component}.{name}")
    observer = CosimObserver.create_time_series(buffer_size=steps + 10)
    execution.add_observer(observer)
    for c, n in series:
        observer.start_time_series(index[c], variables[c][n], CosimVariableType.REAL)
    if not execution.step(steps):
        raise RuntimeError("libcosim: step failed")
    if execution.status().current_time != steps * h_ns:
        raise RuntimeError(f"libcosim stopped at {execution.status().current_time} ns")
    out = {}
    for c, n in series:
        # libcosimpy 0.0.6 returns one sample less than asked for when from_step = 0:
        # step 0 (the values after initialization) and steps 1..n are read separately
        ref = variables[c][n]
        t0, s0, v0 = observer.time_series_real_samples(index[c], ref, from_step=0,
                                                       sample_count=2)
        times, numbers, values = observer.time_series_real_samples(
            index[c], ref, from_step=1, sample_count=steps)
        times, numbers, values = (list(t0) + list(times), list(s0) + list(numbers),
                                  list(v0) + list(values))
        if numbers != list(range(steps + 1)):
            raise RuntimeError(f"libcosim: samples of {c}.{n} are not steps 0..{steps}")
        out.setdefault("time", np.asarray(times, dtype=float) / 1e9)
        out[f"{c}.{n}"] = np.asarray(values, dtype=float)
    return out


def run_libcosim(ssp_path=SSP, steps=STEPS, step_size=H_NS, parameters=None):
    """libcosim's run of the archive (`libcosim_series`): (t (n+1,), x (n+1, 2), u (n+1, 2))
    at steps 0..n (x[1], x[2] of the plant, u[1], u[2] of the controller)."""
    series = [("plant", "x[1]"), ("plant", "x[2]"), ("controller", "u[1]"),
              ("controller", "u[2]")]
    r = libcosim_series(ssp_path, steps, step_size, parameters, series)
    data = np.column_stack([r[f"{c}.{n}"] for c, n in series])
    return r["time"], data[:, 0:2], data[:, 2:4]


def _slave(ssp_path, component, source, t0, values, tmp):
    """An fmpy FMU2Slave of `component` (instantiated, experiment set up, `values` set, in
    initialization mode) and {name: (vr, type)} of its variables."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    path = Path(tmp) / Path(source).name
    path.write_bytes(read_member(ssp_path, source))
    md = read_model_description(str(path))
    slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(path), unzipdir=str(Path(tmp) / component)),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName=component)
    slave.instantiate()
    slave.setupExperiment(startTime=t0)
    variables = {v.name: (v.valueReference, v.type) for v in md.modelVariables}
    for name, value in values.items():
        vr, kind = variables[name]
        if kind == "Real":
            slave.setReal([vr], [float(value)])
        else:
            slave.setInteger([vr], [int(value)])
    slave.enterInitializationMode()
    return slave, variables


def jacobi(ssp_path, steps, step_size=None, case=None, zero_start=False):
    """Our own fixed-step Jacobi master for the archive's pair (any pair), over fmpy's
    FMU2Slave, from the SSD alone: its components, connections and bound parameter sets
    (or case `case`'s), its declared step (`step_size` None).

    - `zero_start` False: libcosim's sequence. In initialization mode every connection is
      transferred twice (outputs follow the sets there, and the longest chain of declared
      dependencies in a controller-plant loop is two), then every component exits it;
      each step k every component steps from t_k = k h (integer nanoseconds, as libcosim),
      then every connection is transferred.
    - `zero_start` True: fmpy 0.3.32's simulate_ssp: no transfer at initialization, the
      connector values start at 0, each component in turn sets its inputs from them and
      steps, then every connection is transferred, and t advances by repeated addition
      while t < stop.

    Returns {"time": (n+1,) or (n,), "<component>.<connector>": ...}: the values after
    initialization and after every step (zero_start: after every step, as simulate_ssp).
    A refused step raises cosim.SimulationDiverged naming the component and the time."""
    import tempfile

    s = system(ssp_path)
    h = step_size or s["osp_step"]
    t0 = s["start"]
    if case is None:
        sets = {c: {} for c in s["components"]}
        for c, sources in s["bindings"].items():
            for source in sources:
                sets[c].update(read_ssv(ssp_path, source))
    else:
        sets = case_sets(ssp_path, case)
    with tempfile.TemporaryDirectory() as tmp:
        slaves = {c: _slave(ssp_path, c, source, t0, sets[c], tmp)
                  for c, source in s["components"].items()}
        try:
            def get(c, name):
                slave, variables = slaves[c]
                return slave.getReal([variables[name][0]])[0]

            def put(c, name, value):
                slave, variables = slaves[c]
                slave.setReal([variables[name][0]], [value])

            def step(c, t, h):
                from fmpy.fmi1 import FMICallException
                try:
                    slaves[c][0].doStep(currentCommunicationPoint=t, communicationStepSize=h)
                except FMICallException as e:
                    raise cosim.SimulationDiverged(f"{c}: fmi2DoStep({t}, {h}): {e}", t) from e

            conns = s["connections"]
            outputs = sorted({(a, b) for a, b, _, _ in conns})
            rows = []

            def record(t):
                rows.append((t, *[get(c, n) for c, n in outputs]))

            if not zero_start:
                for _ in range(2):
                    for a, b, c, d in conns:
                        put(c, d, get(a, b))
                for slave, _ in slaves.values():
                    slave.exitInitializationMode()
                h_ns, t0_ns = round(h * 1e9), round(t0 * 1e9)
                record(t0)
                for k in range(steps):
                    t = (t0_ns + k * h_ns) / 1e9
                    h_k = (t0_ns + (k + 1) * h_ns) / 1e9 - t
                    for c in slaves:
                        step(c, t, h_k)
                    for a, b, c, d in conns:
                        put(c, d, get(a, b))
                    record((t0_ns + (k + 1) * h_ns) / 1e9)
            else:
                for slave, _ in slaves.values():
                    slave.exitInitializationMode()
                # the values the inputs get: updated only after every component stepped
                held = {(a, b): 0.0 for a, b, _, _ in conns}
                stop = t0 + steps * h
                t = t0
                while t < stop:
                    for c in s["components"]:
                        for a, b, cc, d in conns:
                            if cc == c:
                                put(c, d, held[(a, b)])
                        step(c, t, h)
                    held = {key: get(*key) for key in held}
                    record(t)
                    t += h
        finally:
            for slave, _ in slaves.values():
                slave.terminate()
                slave.freeInstance()
    a = np.array(rows)
    out = {"time": a[:, 0]}
    for i, (c, n) in enumerate(outputs):
        out[f"{c}.{n}"] = a[:, i + 1]
    return out


def _components(ssp_path, case):
    values = parameter_set(ssp_path, case)
    by = split_by_component(values, fmu_variables(ssp_path))
    controller = cosim.FMUController(cosim.CONTROLLER_FMU, by["controller"])
    try:
        plant = cosim.FMUPlant(cosim.PLANT_FMU, by["plant"])
    except BaseException:
        controller.close()
        raise
    return values, controller, plant


def run_our_jacobi(ssp_path=SSP, case=1, t_end=cases.T_END):
    """Our driver (cosim.simulate, 1 ms samples), libcosim's Jacobi sequence, the
    parameters of case<N>.ssv."""
    values, controller, plant = _components(ssp_path, case)
    try:
        return cosim.simulate(controller, plant, h=H, t_end=t_end,
                              circle=cases.circle_from(values), scheme="jacobi")
    finally:
        plant.close()
        controller.close()


def rmse(t, x, values, every=10):
    """RMSE (43) of x - xd over the samples t[::every] (1 ms), xd from the parameter set."""
    center, radius, rate, phase = cases.circle_from(values)
    ts, xs = t[::every], x[::every]
    xd = np.array([circle_reference(ti, center, radius, rate, phase)[0] for ti in ts])
    return np.sqrt(np.mean((xs - xd) ** 2, axis=0))


def table1(name):
    """(RMSE x1, x2) of the run `name` in docs/results/table1.json (Gauss-Seidel)."""
    rows = json.loads((REPO / "docs" / "results" / "table1.json").read_text())
    (row,) = [r for r in rows if r["name"] == name]
    return np.array(row["rmse"])


def fmpy_parameter_set(ssp_path, case=None):
    """The components' sets of case <N> (None: the sets the SSD binds) as fmpy's
    simulate_ssp wants them: one set of system-level names ("controller.alpha"), since
    fmpy 0.3.32 does not apply the SSD's bindings."""
    from fmpy.ssp.ssd import read_ssv as fmpy_read_ssv

    s = system(ssp_path)
    merged = None
    for component in s["components"]:
        if case is None:
            sources = s["bindings"][component]
        else:
            name = f"case{case}" if isinstance(case, int) else case
            sources = [f"resources/{name}_{component}.ssv"]
        for source in sources:
            ps = fmpy_read_ssv(str(ssp_path), resource=source)
            for p in ps.parameters:
                p.name = f"{component}.{p.name}"
            if merged is None:
                merged = ps
            else:
                merged.parameters.extend(ps.parameters)
    return merged


def fmpy_options(ssp_path):
    """Keyword arguments of fmpy's simulate_ssp that run the archive at the SSD's default
    experiment and declared step (libcosim's annotation, which OMSimulator's equals): fmpy
    0.3.32 reads neither and would run 0-1 s at stop / 100. Not the bound parameter sets:
    fmpy does not apply them, and with these options alone every FMU runs at its own
    defaults (for a generated pair the sets hold exactly those; for the paper's archive
    add `parameter_set=fmpy_parameter_set(ssp_path)` to run its case 1)."""
    s = system(ssp_path)
    return {"start_time": s["start"], "stop_time": s["stop"], "step_size": s["osp_step"]}


def run_fmpy_defaults(ssp_path, stop_time=None):
    """fmpy's simulate_ssp of the archive with `fmpy_options` (every FMU parameter at its
    default), to the SSD's stop time or `stop_time`: {"time", "<component>.<connector>"}
    (fmpy's record: after every step, from t = start)."""
    from fmpy.ssp.simulation import simulate_ssp

    options = fmpy_options(ssp_path)
    if stop_time is not None:
        options["stop_time"] = stop_time
    result = simulate_ssp(str(ssp_path), **options)
    return {name: np.asarray(result[name], dtype=float) for name in result.dtype.names}


def default_parameters(ssp_path, component):
    """{name: start value} of the parameters of `component`'s FMU inside the archive (its
    model description)."""
    from fmpy import read_model_description

    source = system(ssp_path)["components"][component]
    md = read_model_description(io.BytesIO(read_member(ssp_path, source)))
    return {v.name: float(v.start) for v in md.modelVariables
            if v.causality == "parameter" and v.type == "Real"}


def vector(run, name):
    """The columns `name[1]`, `name[2]`, ... of a run as an (n, m) array."""
    keys = sorted((k for k in run if k.startswith(name + "[")),
                  key=lambda k: int(k[len(name) + 1:-1]))
    return np.column_stack([run[k] for k in keys])


def circle_xd(params, center, t):
    """The built-in circle of the controller's parameters `params` about `center`, at the
    times `t` (after the smooth start): xd = c + r (sin(phase + rate t) a + cos(phase +
    rate t) b) (docs/robot-controller.md), here from the parameters, not from the FMU."""
    m = len(center)
    a = np.array([params[f"circle_axis_a[{i + 1}]"] for i in range(m)])
    b = np.array([params[f"circle_axis_b[{i + 1}]"] for i in range(m)])
    w = params["circle_phase"] + params["circle_rate"] * np.asarray(t)[:, None]
    return np.asarray(center) + params["circle_radius"] * (np.sin(w) * a + np.cos(w) * b)


def tracking_summary(ssp_path, t, x, u, center):
    """What "converges with its defaults" is checked on, for a run of a generated pair's
    archive: x (n, m) of the plant at the times t (n,), u (n, N) of the controller, and
    the centre the controller latched (`circle_center_source = start`: the x it sampled
    first). Returns the circle's radius and u_max (the controller's defaults), |x - xd| at
    the end, the largest |u_i| / u_max_i, the end time and whether all is finite."""
    params = default_parameters(ssp_path, "controller")
    u_max = np.array([params[f"u_max[{i + 1}]"] for i in range(u.shape[1])])
    e_end = x[-1] - circle_xd(params, center, t[-1:])[0]
    return {"radius": params["circle_radius"], "u_max": u_max,
            "e_end": float(np.linalg.norm(e_end)),
            "u_ratio": float(np.max(np.abs(u) / u_max)), "t_end": float(t[-1]),
            "finite": bool(np.isfinite(u).all() and np.isfinite(x).all())}


def libcosim_default_summary(ssp_path):
    """The archive in libcosim at its defaults (the SSD's step, experiment, bound sets):
    `tracking_summary` of the full default experiment. libcosim transfers the plant's
    outputs before the first step, so the controller latches the centre at x(0); the
    controller's own e = x - xd at the end is returned as well (`e_end_fmu`)."""
    s = system(ssp_path)
    steps = round((s["stop"] - s["start"]) / s["osp_step"])
    n = sum(1 for c in s["connections"] if c[0] == "controller")
    m = sum(1 for c in s["connections"] if c[0] == "plant" and c[1].startswith("x["))
    series = ([("plant", f"x[{i + 1}]") for i in range(m)]
              + [("controller", f"{v}[{i + 1}]") for v in ("u", "e") for i in range(n)])
    run = libcosim_series(ssp_path, steps, series=series)
    x, u = vector(run, "plant.x"), vector(run, "controller.u")
    out = tracking_summary(ssp_path, run["time"], x, u, x[0])
    out["e_end_fmu"] = float(np.linalg.norm(vector(run, "controller.e")[-1]))
    out["steps"] = steps
    return out


def fmpy_default_summary(ssp_path, stop_time=None):
    """The archive in fmpy's simulate_ssp with `fmpy_options` (every parameter at its
    default): `tracking_summary` to the SSD's stop time (or `stop_time`). fmpy records
    after each step from t: row k holds x(t_k + h). Its connectors start at 0, so the
    controller's first step sees θ = 0, x = 0, holds u = 0 and latches at its second step
    the plant's x after the first (row 0)."""
    run = run_fmpy_defaults(ssp_path, stop_time)
    h = fmpy_options(ssp_path)["step_size"]
    x, u = vector(run, "plant.x"), vector(run, "controller.u")
    out = tracking_summary(ssp_path, run["time"] + h, x, u, x[0])
    out["steps"] = len(run["time"])
    out["u_first"] = u[0].tolist()
    return out


def run_fmpy(ssp_path=SSP, case=1, stop_time=2.0):
    """fmpy's simulate_ssp of the archive with case<N>.ssv: rows (t, x1, x2, u1, u2)."""
    from fmpy.ssp.simulation import simulate_ssp

    result = simulate_ssp(str(ssp_path), stop_time=stop_time, step_size=H,
                          parameter_set=fmpy_parameter_set(ssp_path, case))
    return np.column_stack([result["time"], result["plant.x[1]"], result["plant.x[2]"],
                            result["controller.u[1]"], result["controller.u[2]"]])


def fmpy_sequence(ssp_path=SSP, case=1, stop_time=2.0):
    """fmpy 0.3.32's simulate_ssp sequence through our FMU wrappers: each step, every
    component gets the connector values of the previous step (Jacobi), the connector
    values start at 0, t advances by repeated addition. Rows as `run_fmpy`: t, then the
    plant's x and the controller's u after the step."""
    _, c, p = _components(ssp_path, case)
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


def run_ecos(ssp_path=SSP, case=1, t_end=cases.T_END, every=10):
    """ecos's run of the archive (ecospy): (t, x (n, 2)) every `every` steps from 0.

    ecos applies a bound parameter set only when `init` names it (case 1: "case1", the
    SSD's binding); an unbound set (case 2) is applied with set_real / set_integer before
    `init`. ecos advances time by repeated addition of the step."""
    from ecospy import EcosLib, EcosSimulation

    # "err": like libcosim, ecos warns about each name of the shared set that a
    # component does not have
    EcosLib.set_log_level("err")
    sim = EcosSimulation(step_size=H, ssp_path=str(ssp_path))
    try:
        if case == 1:
            ok = sim.init(parameter_set="case1")
        else:
            values = parameter_set(ssp_path, case)
            for component, vals in split_by_component(values, fmu_variables(ssp_path)).items():
                for name, value in vals.items():
                    setter = sim.set_integer if isinstance(value, int) else sim.set_real
                    setter(f"{component}::{name}", value)
            ok = sim.init()
        if not ok:
            raise RuntimeError("ecos: init failed")

        def sample():
            return sim.get_time(), sim.get_real("plant::x[1]"), sim.get_real("plant::x[2]")

        rows = [sample()]
        for _ in range(round(t_end / H) // every):
            sim.step(every)
            rows.append(sample())
        sim.terminate()
    finally:
        sim.free()
    a = np.array(rows)
    return a[:, 0], a[:, 1:3]


def main(argv=None):
    argparse.ArgumentParser(
        description="Runs target/ssp/PlanarArmTracking.ssp in libcosim (both cases, 20 s), "
                    "ecos and fmpy and prints the RMSE beside Table 1 (the numbers of "
                    "docs/ssp.md).").parse_args(argv)
    from tqdm import tqdm

    # One unit per engine run: libcosim and ecos for each case (each beside our driver),
    # then fmpy's simulate_ssp.
    bar = tqdm(total=5, desc="ssp", unit="run")
    tqdm.write(f"{SSP.relative_to(REPO)} in libcosim, 20 s, h = {H} s, and in fmpy")
    for case in (1, 2):
        values = parameter_set(SSP, case)
        wall = time.perf_counter()
        t, x, u = run_libcosim(SSP, parameters=None if case == 1 else values)
        wall = time.perf_counter() - wall
        r = rmse(t, x, values)
        ref = table1(f"proposed case {case}")
        ours = run_our_jacobi(SSP, case)
        dx = max_relative_difference(x[::10], ours["x"])
        du = max_relative_difference(u[1::10], ours["u"][:-1])
        how = "the SSD's default set" if case == 1 else "case2.ssv as initial values"
        bar.update()
        tqdm.write(f"case {case} ({how}): libcosim RMSE x1 {r[0]:.5f} m, x2 {r[1]:.5f} m; "
              f"Table 1 (Gauss-Seidel) {ref[0]:.5f}, {ref[1]:.5f}: "
              f"{100 * (r[0] / ref[0] - 1):+.2f} %, {100 * (r[1] / ref[1] - 1):+.2f} %; "
              f"vs our Jacobi driver: x {dx:.1e}, u {du:.1e}; libcosim wall {wall:.1f} s")
    for case in (1, 2):
        values = parameter_set(SSP, case)
        wall = time.perf_counter()
        t, x = run_ecos(SSP, case)
        wall = time.perf_counter() - wall
        r = rmse(t, x, values, every=1)
        ref = table1(f"proposed case {case}")
        ours = run_our_jacobi(SSP, case)
        bar.update()
        tqdm.write(f"case {case}: ecos RMSE x1 {r[0]:.5f} m, x2 {r[1]:.5f} m: "
              f"{100 * (r[0] / ref[0] - 1):+.2f} %, {100 * (r[1] / ref[1] - 1):+.2f} % from "
              f"Table 1; vs our Jacobi driver: x {max_relative_difference(x, ours['x']):.1e} "
              f"(t differs by up to {np.max(np.abs(t - ours['t'])):.1e} s); "
              f"ecos wall {wall:.1f} s")
    stop = 2.0
    wall = time.perf_counter()
    got = run_fmpy(SSP, 1, stop)
    wall = time.perf_counter() - wall
    d = max_relative_difference(got, fmpy_sequence(SSP, 1, stop))
    bar.update()
    bar.close()
    print(f"fmpy simulate_ssp, case 1, {stop} s: {1e3 * wall / len(got):.2f} ms per step; "
          f"vs its sequence through our wrappers: {d:.1e}")


if __name__ == "__main__":
    main()
