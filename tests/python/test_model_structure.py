"""The model descriptions as a master reads them (issue 18): fmpy's reader (which validates
against the FMI 2.0 schema) on every built FMU, the paper's and the generated ones
(target/fmu, scripts/build-fmus):

- `<ModelStructure>` lists every output in `<Outputs>` and `<InitialUnknowns>`, with the
  dependencies the physics says: a plant's θ, θ̇, x, ẋ and a controller's estimates are
  states, so they depend on no input at a communication point (a master that connects
  controller and plant finds no algebraic loop); the controllers' u, e, s and the plants'
  torque are computed from the inputs the step samples; in initialization mode every
  output also depends on the parameters;
- no start value is infinite or NaN (FMI Library built with mingw cannot read INF, and
  OMSimulator logs an error for each).
"""
import math
import pathlib

import pytest
from fmpy import read_model_description

ROOT = pathlib.Path(__file__).resolve().parents[2]
FMU_DIR = ROOT / "target" / "fmu"


def robot_names():
    lines = (ROOT / "robots" / "robots.txt").read_text().splitlines()
    return [line.split()[0] for line in lines if line.strip() and not line.startswith("#")]


PLANT_STATES = {"theta", "theta_dot", "x", "x_dot"}
FMUS = ([("AdaptiveJacobianController", {"phi_k_hat", "phi_d_hat", "phi_a_hat"}),
         ("PlanarArmPlant", PLANT_STATES),
         ("NullController", {"u"})]  # the null controller's u is always 0
        + [(f"{n}Plant", PLANT_STATES) for n in robot_names()]
        + [(f"{n}Controller", None) for n in robot_names()])


def base(name):
    return name.split("[")[0]


@pytest.mark.parametrize("model, states", FMUS)
def test_the_model_structure_as_fmpy_reads_it(model, states):
    path = FMU_DIR / f"{model}.fmu"
    assert path.is_file(), f"{path} is missing: scripts/build-fmus builds it"
    md = read_model_description(str(path), validate=True)
    variables = md.modelVariables
    if states is None:  # a generated controller: the estimates phi_k_hat, phi_d_hat_<kind>, ...
        states = {base(v.name) for v in variables
                  if v.causality == "output" and base(v.name).startswith("phi_")}
        assert {"phi_k_hat", "phi_a_hat"} <= states
    inputs = [v for v in variables if v.causality == "input"]
    parameters = [v for v in variables if v.causality == "parameter"]
    outputs = [v for v in variables if v.causality == "output"]
    listed = [u.variable for u in md.outputs]
    assert listed == outputs
    assert [u.variable for u in md.initialUnknowns] == outputs
    order = {id(v): i for i, v in enumerate(variables)}
    for unknown, initial in [(u, False) for u in md.outputs] + \
                            [(u, True) for u in md.initialUnknowns]:
        v = unknown.variable
        expected = [] if base(v.name) in states else list(inputs)
        if initial:
            expected = sorted(expected + parameters, key=lambda w: order[id(w)])
        assert unknown.dependencies == expected, (v.name, initial)
    assert any(base(v.name) in states for v in outputs)
    assert any(base(v.name) not in states for v in outputs) or model == "NullController"
    for v in variables:
        if v.start is not None and v.type == "Real":
            assert math.isfinite(float(v.start)), (v.name, v.start)
