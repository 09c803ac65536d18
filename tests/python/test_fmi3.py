"""The FMI 3.0 Co-Simulation FMUs (target/fmu3, issue 21, docs/fmi3.md) through fmpy.

- every FMI 3 archive (the paper's and the pairs of robots/robots.txt) passes `fmpy validate` (fmpy's schema and rule checks);
- its variables are the FMI 2 description's scalars grouped into arrays, read from both
  descriptions by fmpy (names, start values, units, causalities);
- the 20 s case-1 closed loop of the FMI 3 controller and plant gives the FMI 2 FMUs'
  samples bit for bit (the same binaries, so any difference is the FMI 3 layer's);
- the FMI 3 layer's errors: illegal call sequences, unknown value references, wrong
  value counts, wrong types, NaN inputs, each refused with a logged message naming the
  FMI 3 function; the FMU state across instances; reset, then reuse.
"""

import ctypes
from ctypes import byref, c_bool, c_double, c_size_t, c_uint, c_void_p

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi3 import FMU3Slave, fmi3LogMessageCallback
from fmpy.validation import validate_fmu

from ajfmu import cases, cosim

FMU3_DIR = cosim.REPO / "target" / "fmu3"
NAMES = ["AdaptiveJacobianController", "PlanarArmPlant", "NullController"]
# Every FMU of scripts/build-fmus: the paper's and both of each robot in robots.txt.
ROBOTS = [line.split()[0] for line in (cosim.REPO / "robots" / "robots.txt").read_text()
          .splitlines() if line.strip() and not line.lstrip().startswith("#")]
ALL = NAMES + [f"{r}{role}" for r in ROBOTS for role in ("Controller", "Plant")]
OK, WARNING, DISCARD, ERROR = 0, 1, 2, 3


def fmu3(name):
    path = FMU3_DIR / f"{name}.fmu"
    assert path.is_file(), f"{path} is missing: build the FMUs with scripts/build-fmus"
    return path


class FMU3Component:
    """An FMI 3.0 Co-Simulation FMU with the interface of cosim.FMUComponent, addressed by
    the FMI 2 scalar names ("theta[1]"): each maps to (array variable, element)."""

    def __init__(self, path, start_values=None, instance_name="fmu3", t0=0.0, logging=False):
        unzipdir, md = cosim.load_fmu(path)
        assert md.fmiVersion == "3.0"
        self.path = path
        self.variables = {v.name: v for v in md.modelVariables}
        self.messages = []

        def log(env, status, category, message):
            self.messages.append((status, category.decode(), message.decode()))

        self.fmu = FMU3Slave(guid=md.guid, unzipDirectory=unzipdir,
                             modelIdentifier=md.coSimulation.modelIdentifier,
                             instanceName=instance_name)
        self.fmu.instantiate(loggingOn=logging, logMessage=log)
        self._c = self.fmu.component
        dll = self.fmu.dll
        self._get, self._set, self._step = dll.fmi3GetFloat64, dll.fmi3SetFloat64, dll.fmi3DoStep
        self._get.argtypes = self._set.argtypes = [c_void_p, ctypes.POINTER(c_uint), c_size_t,
                                                   ctypes.POINTER(c_double), c_size_t]
        self._step.argtypes = [c_void_p, c_double, c_double, c_bool] + [c_void_p] * 4
        self._flags = [c_bool(), c_bool(), c_bool()]
        self._last = c_double()
        self._initialized = False
        # Whole arrays are set at once: the elements not given keep their start values.
        arrays = {}
        for name, value in (start_values or {}).items():
            var, element = self.element(name)
            if var.type == "Float64":
                if var.name not in arrays:
                    arrays[var.name] = [float(s) for s in var.start.split()]
                arrays[var.name][element] = float(value)
            else:
                self.fmu.setInt32([var.valueReference], [int(value)])
        for name, values in arrays.items():
            self.fmu.setFloat64([self.variables[name].valueReference], values)
        self.fmu.enterInitializationMode(startTime=t0)

    def element(self, name):
        """(FMI 3 variable, 0-based element) of an FMI 2 scalar name."""
        base, _, index = name.partition("[")
        var = self.variables[base]
        return var, int(index.rstrip("]")) - 1 if index else 0

    def _layout(self, names):
        vars_, picks, offsets, total = [], [], {}, 0
        for name in names:
            var, element = self.element(name)
            if var.name not in offsets:
                offsets[var.name] = total
                vars_.append(var)
                total += int(var.dimensions[0].start) if var.dimensions else 1
            picks.append(offsets[var.name] + element)
        vrs = (c_uint * len(vars_))(*[v.valueReference for v in vars_])
        return vrs, len(vars_), picks, total

    def real_getter(self, names):
        vrs, n, picks, total = self._layout(names)
        buf = (c_double * total)()
        f, c = self._get, self._c

        def get():
            status = f(c, vrs, n, buf, total)
            assert status <= WARNING, f"fmi3GetFloat64{tuple(names)} -> {status}"
            return [buf[i] for i in picks]

        return get

    def real_setter(self, names):
        vrs, n, picks, total = self._layout(names)
        assert picks == list(range(total)), f"{names}: whole arrays, in order"
        buf = (c_double * total)()
        f, c = self._set, self._c

        def set_(values):
            buf[:] = values
            status = f(c, vrs, n, buf, total)
            assert status <= WARNING, f"fmi3SetFloat64{tuple(names)} -> {status}"

        return set_

    def initialize(self, t0=0.0):
        self.fmu.exitInitializationMode()
        self._initialized = True

    def do_step(self, t, h):
        flags = self._flags
        status = self._step(self._c, t, h, True, byref(flags[0]), byref(flags[1]),
                            byref(flags[2]), byref(self._last))
        if status == DISCARD:
            raise cosim.SimulationDiverged(f"fmi3DoStep({t}, {h}) -> fmi3Discard", t)
        assert status <= WARNING, f"fmi3DoStep({t}, {h}) -> {status}: {self.messages[-3:]}"

    def close(self):
        if self.fmu is not None:
            if self._initialized:
                self.fmu.terminate()
            self.fmu.freeInstance()
            self.fmu = None


class FMU3Controller(FMU3Component):
    def __init__(self, path, start_values=None, **kw):
        super().__init__(path, start_values, "controller", **kw)
        self.set_plant_outputs = self.real_setter(cosim.CONTROLLER_INPUTS)
        self.get_u = self.real_getter(["u[1]", "u[2]"])
        self.get_outputs = self.real_getter(cosim.CONTROLLER_OUTPUTS)
        self.get_estimates = self.real_getter(cosim.ESTIMATES)


class FMU3Plant(FMU3Component):
    def __init__(self, path, start_values=None, **kw):
        super().__init__(path, start_values, "plant", **kw)
        self.set_u = self.real_setter(["u[1]", "u[2]"])
        self.outputs = self.real_getter(cosim.PLANT_OUTPUTS)


@pytest.mark.parametrize("name", ALL)
def test_fmpy_validates_the_fmi3_archive(name):
    assert validate_fmu(str(fmu3(name))) == []


@pytest.mark.parametrize("name", ALL)
def test_the_fmi3_arrays_are_the_fmi2_scalars(name):
    md2 = read_model_description(str(cosim.FMU_DIR / f"{name}.fmu"))
    md3 = read_model_description(str(fmu3(name)))
    assert md3.fmiVersion == "3.0" and md2.fmiVersion == "2.0"
    assert md3.guid == md2.guid, "the token is the interface's hash, as the FMI 2 GUID"
    scalars2 = sorted((v.name, v.causality, v.variability, v.unit,
                       None if v.start is None else float(v.start))
                      for v in md2.modelVariables)
    scalars3 = []
    vrs = set()
    for v in md3.modelVariables:
        assert v.valueReference not in vrs, "FMI 3 value references are unique"
        vrs.add(v.valueReference)
        if v.causality == "independent":
            assert (v.name, v.type, v.valueReference) == ("time", "Float64", 0)
            continue
        n = int(v.dimensions[0].start) if v.dimensions else 1
        starts = [None] * n if v.start is None else [float(s) for s in v.start.split()]
        assert len(starts) == n, f"{v.name}: one start value per element"
        for i in range(n):
            name_i = f"{v.name}[{i + 1}]" if v.dimensions else v.name
            scalars3.append((name_i, v.causality, v.variability, v.unit, starts[i]))
    assert sorted(scalars3) == scalars2


@pytest.fixture(scope="module")
def case1_fmi3(tmp_path_factory):
    """Proposed law, case 1, h = 1e-4 s, 20 s: the FMI 3 controller and plant."""
    def run():
        csv, psv = cases.start_values("proposed", 1)
        ctrl = FMU3Controller(fmu3("AdaptiveJacobianController"), csv)
        plant = FMU3Plant(fmu3("PlanarArmPlant"), psv)
        try:
            return cosim.simulate(ctrl, plant, circle=cases.circle_from(csv))
        finally:
            plant.close()
            ctrl.close()
    from conftest import shared
    return shared(tmp_path_factory, "case1_fmi3", run)


@pytest.mark.slow
def test_the_fmi3_loop_gives_the_fmi2_samples_bit_for_bit(case1_fmi3,
                                                          case1_fmu_controller_fmu_plant):
    fmi2 = case1_fmu_controller_fmu_plant
    assert fmi2["diverged_at"] is None and len(case1_fmi3["t"]) == 20001
    for key in ("t", "u", "theta", "theta_dot", "x", "x_dot", "e", "s", "phi_k_hat",
                "phi_d_hat", "phi_a_hat"):
        assert np.array_equal(case1_fmi3[key], fmi2[key]), key
        assert case1_fmi3[key].tobytes() == fmi2[key].tobytes(), f"{key}: the same bits"


# ---- the FMI 3 layer's checks, through raw calls ------------------------------------


@pytest.fixture
def controller():
    c = FMU3Component(fmu3("AdaptiveJacobianController"), instance_name="checks", logging=True)
    yield c
    c.close()


def status_of(call, *args):
    """The status of an fmpy call (fmpy raises on fmi3Discard and worse)."""
    try:
        call(*args)
        return OK
    except FMICallException as e:
        return e.status


def raw_get(c, vrs, n_values):
    buf = (c_double * max(n_values, 1))()
    arr = (c_uint * len(vrs))(*vrs)
    return c._get(c._c, arr, len(vrs), buf, n_values), list(buf)[:n_values]


def last_error(c):
    errors = [m for s, _, m in c.messages if s >= DISCARD]
    assert errors, "the refusal is logged"
    return errors[-1]


def test_an_fmi3_array_is_read_whole_and_a_wrong_count_is_refused(controller):
    c = controller
    k_p = c.variables["phi_d_hat0"]  # a parameter array of 4
    assert int(k_p.dimensions[0].start) == 4
    status, values = raw_get(c, [k_p.valueReference], 4)
    assert status == OK and values == [float(s) for s in k_p.start.split()]
    for wrong in (3, 5):
        status, _ = raw_get(c, [k_p.valueReference], wrong)
        assert status == ERROR
        assert "nValues" in last_error(c) and "fmi3GetFloat64" in last_error(c)
    status, _ = raw_get(c, [999], 1)
    assert status == ERROR and "unknown value reference 999" in last_error(c)
    law = c.variables["law"]
    status, _ = raw_get(c, [law.valueReference], 1)
    assert status == ERROR and "Int32" in last_error(c)
    status, values = raw_get(c, [0], 1)
    assert status == OK and values == [0.0], "time"


def test_illegal_fmi3_sequences_are_refused_and_logged(controller):
    c = controller
    fmu = c.fmu
    # In Initialization Mode: no step, no second initialization.
    assert status_of(fmu.doStep, 0.0, 1e-4) == ERROR
    assert "fmi3DoStep is not allowed in state InitializationMode" in last_error(c)
    assert status_of(fmu.enterInitializationMode) == ERROR
    u = c.variables["u"]
    assert status_of(fmu.setFloat64, [u.valueReference], [1.0, 2.0]) == ERROR
    assert "fmi3SetFloat64: cannot set u[1] in state InitializationMode" in last_error(c)
    law = c.variables["law"]
    assert status_of(fmu.setInt32, [law.valueReference], [99]) == ERROR
    assert "fmi3SetInt32" in last_error(c) and "is not an item" in last_error(c)
    assert status_of(fmu.setFloat64, [0], [1.0]) == ERROR
    assert "independent variable" in last_error(c)
    c.initialize()
    # A fixed parameter after initialization; a step that does not continue the last one.
    phi = c.variables["phi_d_hat0"]
    assert status_of(fmu.setFloat64, [phi.valueReference], [1.0] * 4) == ERROR
    assert status_of(fmu.doStep, 1.0, 1e-4) == ERROR
    assert "does not continue the last step" in last_error(c)
    assert status_of(fmu.enterEventMode) == ERROR
    assert "hasEventMode" in last_error(c)
    assert all("fmi2" not in m for _, _, m in c.messages), "FMI 3 names only"


def test_a_nan_input_discards_the_step_with_its_name(controller):
    c = controller
    c.initialize()
    theta = c.variables["theta"]
    c.fmu.setFloat64([theta.valueReference], [float("nan"), 0.5])
    flags = [c_bool(), c_bool(), c_bool()]
    last = c_double(-1.0)
    status = c._step(c._c, 0.0, 1e-4, True, byref(flags[0]), byref(flags[1]),
                     byref(flags[2]), byref(last))
    assert status == DISCARD
    assert "theta[1]" in last_error(c) and "not finite" in last_error(c)
    assert last.value == 0.0, "lastSuccessfulTime: the start"
    assert [f.value for f in flags] == [False, False, False]
    # Still in Step Mode (FMI 3.0.2 §2.2.4: "the FMU is in the same state as before the
    # call ... the computation may continue"): the same step again is discarded again,
    # and with theta finite the step is the one of an instance that never saw the NaN.
    assert status_of(c.fmu.doStep, 0.0, 1e-4) == DISCARD
    c.fmu.setFloat64([theta.valueReference], [0.1, 0.5])
    c.do_step(0.0, 1e-4)
    fresh = FMU3Component(fmu3("AdaptiveJacobianController"), instance_name="fresh")
    try:
        fresh.initialize()
        fresh.fmu.setFloat64([theta.valueReference], [0.1, 0.5])
        fresh.do_step(0.0, 1e-4)
        u = c.variables["u"].valueReference
        assert c.fmu.getFloat64([u], 2) == fresh.fmu.getFloat64([u], 2)
    finally:
        fresh.close()


def steps(c, n, t0=0.0, h=1e-4):
    get_u = c.real_getter(["u[1]", "u[2]"])
    out = []
    for k in range(n):
        c.do_step(t0 + k * h, h)
        out.append(get_u())
    return out


def test_the_fmi3_state_moves_between_instances_and_reset_restarts(controller):
    a = controller
    a.initialize()
    steps(a, 50)
    state = a.fmu.getFMUState()
    data = a.fmu.serializeFMUState(state)
    a.fmu.freeFMUState(state)
    expected = steps(a, 50, t0=50e-4)
    b = FMU3Component(fmu3("AdaptiveJacobianController"), instance_name="other")
    try:
        b.initialize()
        restored = b.fmu.deserializeFMUState(data)
        b.fmu.setFMUState(restored)
        b.fmu.freeFMUState(restored)
        assert steps(b, 50, t0=50e-4) == expected, "bit for bit"
    finally:
        b.close()
    # Reset, then the same run from the start as a fresh instance.
    a.fmu.reset()
    a.fmu.enterInitializationMode(startTime=0.0)
    a.fmu.exitInitializationMode()
    first = steps(a, 20)
    c = FMU3Component(fmu3("AdaptiveJacobianController"), instance_name="fresh")
    try:
        c.initialize()
        assert steps(c, 20) == first
    finally:
        c.close()


# ---- the generated pairs (package-fmus --robot) ----------------------------------------

PAIRS = ["Planar2R", "Puma3"]  # a 2-joint planar and a 3-joint spatial arm (robots.txt)


def pair_loop(version, name, n_steps):
    """n_steps of the Gauss-Seidel loop (plant outputs -> controller inputs of the same
    name, controller u -> plant u) of the generated pair, through fmpy's FMU2Slave or
    FMU3Slave; the controller's u after every step."""
    from fmpy.fmi2 import FMU2Slave

    folder = cosim.FMU_DIR if version == 2 else FMU3_DIR
    parts = {}
    for role in ("Controller", "Plant"):
        unzipdir, md = cosim.load_fmu(folder / f"{name}{role}.fmu")
        cls = FMU2Slave if version == 2 else FMU3Slave
        fmu = cls(guid=md.guid, unzipDirectory=unzipdir,
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName=role)
        fmu.instantiate()
        if version == 2:
            fmu.setupExperiment(startTime=0.0)
            fmu.enterInitializationMode()
        else:
            fmu.enterInitializationMode(startTime=0.0)
        parts[role] = (fmu, md)
    (ctrl, cmd), (plant, pmd) = parts["Controller"], parts["Plant"]
    h = float(cmd.defaultExperiment.stepSize)
    outputs = {v.name: v for v in pmd.modelVariables if v.causality == "output"}
    inputs = [v for v in cmd.modelVariables if v.causality == "input" and v.name in outputs]
    assert len(inputs) >= 4, [v.name for v in inputs]
    u_out = [v for v in cmd.modelVariables if v.causality == "output"
             and v.name.split("[")[0] == "u"]
    u_in = [v for v in pmd.modelVariables if v.causality == "input"
            and v.name.split("[")[0] == "u"]
    size = sum(int(v.dimensions[0].start) if v.dimensions else 1 for v in inputs)
    n_u = sum(int(v.dimensions[0].start) if v.dimensions else 1 for v in u_out)
    src = [outputs[v.name].valueReference for v in inputs]
    dst = [v.valueReference for v in inputs]
    uo, ui = [v.valueReference for v in u_out], [v.valueReference for v in u_in]
    if version == 2:
        get = lambda f, vrs, n: f.getReal(vrs)  # noqa: E731
        put = lambda f, vrs, x: f.setReal(vrs, x)  # noqa: E731
    else:
        get = lambda f, vrs, n: f.getFloat64(vrs, n)  # noqa: E731
        put = lambda f, vrs, x: f.setFloat64(vrs, x)  # noqa: E731
    us = []
    try:
        plant.exitInitializationMode()
        put(ctrl, dst, get(plant, src, size))
        ctrl.exitInitializationMode()
        for k in range(n_steps):
            t = k * h
            put(ctrl, dst, get(plant, src, size))
            ctrl.doStep(t, h)
            u = get(ctrl, uo, n_u)
            us.append(u)
            put(plant, ui, u)
            plant.doStep(t, h)
    finally:
        for fmu in (ctrl, plant):
            fmu.terminate()
            fmu.freeInstance()
    return np.array(us)


@pytest.mark.parametrize("name", PAIRS)
def test_a_generated_pair_is_valid_fmi3_and_steps_as_its_fmi2_twin(name):
    for role in ("Controller", "Plant"):
        assert validate_fmu(str(fmu3(name + role))) == [], role
    fmi2, fmi3 = pair_loop(2, name, 500), pair_loop(3, name, 500)
    assert fmi2.shape == fmi3.shape and np.abs(fmi2).max() > 0
    assert fmi2.tobytes() == fmi3.tobytes(), "the same u, bit for bit"
