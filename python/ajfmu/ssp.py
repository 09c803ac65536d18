"""The closed loop as an SSP (target/ssp/PlanarArmTracking.ssp) in engines that are not ours.

- `parameter_set(ssp, case)`: the values of resources/case<N>.ssv;
- `run_libcosim(ssp, ...)`: the archive in libcosim (libcosimpy), x and u at every step;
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
      "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues"}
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


def parameter_set(ssp_path, case):
    """{name: value} of resources/case<N>.ssv, Integers as int, Reals as float."""
    from lxml import etree

    root = etree.fromstring(read_member(ssp_path, f"resources/case{case}.ssv"))
    out = {}
    for p in root.iterfind("ssv:Parameters/ssv:Parameter", NS):
        (typed,) = list(p)
        kind = etree.QName(typed).localname
        value = typed.get("value")
        out[p.get("name")] = int(value) if kind == "Integer" else float(value)
    return out


def fmu_variables(ssp_path):
    """{component: set of variable names} from the model descriptions inside the archive."""
    from fmpy import read_model_description

    return {component: {v.name for v in read_model_description(
                io.BytesIO(read_member(ssp_path, source))).modelVariables}
            for component, source in COMPONENTS.items()}


def split_by_component(values, variables):
    """{component: {name: value}} by which FMU has the variable (exactly one must)."""
    out = {c: {} for c in variables}
    for name, value in values.items():
        owners = [c for c, names in variables.items() if name in names]
        if len(owners) != 1:
            raise KeyError(f"{name} is a variable of {owners or 'no component'}")
        out[owners[0]][name] = value
    return out


def run_libcosim(ssp_path=SSP, steps=STEPS, step_size=H_NS, parameters=None):
    """libcosim's run of the archive: (t (n+1,), x (n+1, 2), u (n+1, 2)) at steps 0..n.

    `parameters` ({name: value}) are applied as initial values after loading: how a
    parameter set other than the SSD's default is selected (libcosimpy 0.0.6 has no
    argument for it). `step_size` None: the SSD's osp:FixedStepAlgorithm step."""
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
    variables = {c: {v.name.decode(): v.reference for v in execution.slave_variables(i)}
                 for c, i in index.items()}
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
    series = [("plant", "x[1]"), ("plant", "x[2]"), ("controller", "u[1]"),
              ("controller", "u[2]")]
    for c, n in series:
        observer.start_time_series(index[c], variables[c][n], CosimVariableType.REAL)
    if not execution.step(steps):
        raise RuntimeError("libcosim: step failed")
    if execution.status().current_time != steps * H_NS:
        raise RuntimeError(f"libcosim stopped at {execution.status().current_time} ns")
    columns = []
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
        columns.append(values)
    data = np.array(columns).T
    return np.asarray(times, dtype=float) / 1e9, data[:, 0:2], data[:, 2:4]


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


def fmpy_parameter_set(ssp_path, case):
    """resources/case<N>.ssv as fmpy's simulate_ssp wants it: system-level names
    ("controller.alpha"), since fmpy 0.3.32 does not apply the SSD's bindings."""
    from fmpy.ssp.ssd import read_ssv

    variables = fmu_variables(ssp_path)
    ps = read_ssv(str(ssp_path), resource=f"resources/case{case}.ssv")
    for p in ps.parameters:
        (component,) = [c for c, names in variables.items() if p.name in names]
        p.name = f"{component}.{p.name}"
    return ps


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
    import argparse

    argparse.ArgumentParser(description=__doc__.splitlines()[0]).parse_args(argv)
    print(f"{SSP.relative_to(REPO)} in libcosim, 20 s, h = {H} s, and in fmpy")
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
        print(f"case {case} ({how}): libcosim RMSE x1 {r[0]:.5f} m, x2 {r[1]:.5f} m; "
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
        print(f"case {case}: ecos RMSE x1 {r[0]:.5f} m, x2 {r[1]:.5f} m: "
              f"{100 * (r[0] / ref[0] - 1):+.2f} %, {100 * (r[1] / ref[1] - 1):+.2f} % from "
              f"Table 1; vs our Jacobi driver: x {max_relative_difference(x, ours['x']):.1e} "
              f"(t differs by up to {np.max(np.abs(t - ours['t'])):.1e} s); "
              f"ecos wall {wall:.1f} s")
    stop = 2.0
    wall = time.perf_counter()
    got = run_fmpy(SSP, 1, stop)
    wall = time.perf_counter() - wall
    d = max_relative_difference(got, fmpy_sequence(SSP, 1, stop))
    print(f"fmpy simulate_ssp, case 1, {stop} s: {1e3 * wall / len(got):.2f} ms per step; "
          f"vs its sequence through our wrappers: {d:.1e}")


if __name__ == "__main__":
    main()
