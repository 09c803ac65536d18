"""The robots of robots/robots.txt (the FMUs scripts/build-fmus builds from robots/), and a
plant-side driver for their generated plant FMUs.

`ROBOTS[name]` = Robot(name, urdf, tip, task, plant_urdf, options, n); the FMUs are
target/fmu/<name>Controller.fmu and target/fmu/<name>Plant.fmu; `options` are the packer's
sub-chain options (--joints, --lock, --base, --tip-offset) and `pinocchio_model(robot)` is
Pinocchio's model of that chain.
"""

import math
from dataclasses import dataclass
from pathlib import Path

from . import cosim

REPO = Path(__file__).resolve().parents[2]
ROBOTS_DIR = REPO / "robots"


@dataclass(frozen=True)
class Robot:
    name: str
    urdf: Path  # the nominal description (the controller's)
    tip: str
    task: str
    plant_urdf: Path  # the true arm (the plant's)
    options: tuple = ()  # more packer options: the sub-chain (docs/robots-from-urdf.md)

    @property
    def n(self):
        return len(self.task)

    @property
    def plant_fmu(self):
        return cosim.FMU_DIR / f"{self.name}Plant.fmu"

    @property
    def controller_fmu(self):
        return cosim.FMU_DIR / f"{self.name}Controller.fmu"


def read_manifest(path=ROBOTS_DIR / "robots.txt"):
    robots = {}
    for line in Path(path).read_text().splitlines():
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        name, urdf, tip, task, plant, *options = line.split()
        urdf = ROBOTS_DIR / urdf
        robots[name] = Robot(name, urdf, tip, task, urdf if plant == "-" else ROBOTS_DIR / plant,
                             tuple(options))
    return robots


ROBOTS = read_manifest()


def option(robot, flag):
    """The value of packer option `flag` (e.g. "--joints") of `robot`, or None."""
    opts = list(robot.options)
    return opts[opts.index(flag) + 1] if flag in opts else None


def pinocchio_model(robot, urdf=None):
    """Pinocchio's model of the robot's chain, from `urdf` (default: the plant's): the whole
    URDF, or with --joints Pinocchio's buildReducedModel, every other joint locked at its
    --lock value or, by the packer's rule, at 0 or the middle of its limits where 0 lies
    outside them. Returns (model, data, id of the tip frame)."""
    import pinocchio as pin

    model = pin.buildModelFromUrdf(str(urdf or robot.plant_urdf))
    joints = option(robot, "--joints")
    if joints:
        joints = joints.split(",")
        lock = dict((k, float(v)) for k, v in (item.split("=") for item in
                    (option(robot, "--lock") or "").split(",") if item))
        model = reduced_model(model, joints, lock)
    return model, model.createData(), model.getFrameId(robot.tip)


def reduced_model(model, joints, lock=None):
    """Pinocchio's `model` with every joint but `joints` locked at `lock`'s value or the
    packer's default (0, or the middle of the limits where 0 lies outside them), as
    src/chain/urdf.rs merges them (`buildReducedModel`); `model` itself if none is locked."""
    import numpy as np
    import pinocchio as pin

    lock = lock or {}
    q_ref = pin.neutral(model)
    locked = []
    for jid in range(1, model.njoints):
        if model.names[jid] in joints:
            continue
        locked.append(jid)
        i = model.joints[jid].idx_q
        lo, hi = model.lowerPositionLimit[i], model.upperPositionLimit[i]
        default = 0.5 * (lo + hi) if np.isfinite(lo + hi) and not lo <= 0 <= hi else 0.0
        if model.joints[jid].nq == 1:
            q_ref[i] = lock.get(model.names[jid], default)
    return pin.buildReducedModel(model, locked, q_ref) if locked else model


def vector_names(name, n):
    return [f"{name}[{i + 1}]" for i in range(n)]


class RobotPlantFMU(cosim.FMUComponent):
    """<name>Plant.fmu with the driver's plant interface (outputs θ, θ̇, x, ẋ)."""

    def __init__(self, path, n, start_values=None, instance_name="plant", **kw):
        super().__init__(path, start_values, instance_name, **kw)
        self.n = n
        self.set_u = self.real_setter(vector_names("u", n))
        self.set_kt = self.real_setter(vector_names("KT", n))
        self.outputs = self.real_getter(
            vector_names("theta", n) + vector_names("theta_dot", n) + vector_names("x", n)
            + vector_names("x_dot", n))
        self.get_tau = self.real_getter(vector_names("tau", n))


class RobotControllerFMU(cosim.FMUComponent):
    """<name>Controller.fmu: inputs θ, θ̇, x, ẋ (and xd, xd_dot, xd_ddot with an external
    reference), output u."""

    def __init__(self, path, n, start_values=None, instance_name="controller", **kw):
        super().__init__(path, start_values, instance_name, **kw)
        self.n = n
        self.set_plant_outputs = self.real_setter(
            vector_names("theta", n) + vector_names("theta_dot", n) + vector_names("x", n)
            + vector_names("x_dot", n))
        names = {v.name for v in self.model_description.modelVariables}
        self.has_reference_inputs = "xd[1]" in names
        if self.has_reference_inputs:
            self.set_reference = self.real_setter(
                vector_names("xd", n) + vector_names("xd_dot", n) + vector_names("xd_ddot", n))
        self.get_u = self.real_getter(vector_names("u", n))
        self.get_e = self.real_getter(vector_names("e", n))


def circle(center, radius, rate, phase=0.0, a=(1.0, 0.0, 0.0), b=(0.0, 1.0, 0.0)):
    """xd(t) = center + radius (sin(rate t + phase) a + cos(rate t + phase) b) (the paper's
    circle for a = e1, b = e2) and its first two derivatives: a circle in the plane through `center` spanned by the orthonormal a, b
    (m = len(center) components)."""
    import numpy as np

    c = np.asarray(center, float)
    m = len(c)
    a, b = np.asarray(a, float)[:m], np.asarray(b, float)[:m]

    def reference(t):
        p = rate * t + phase
        ca, sa = np.cos(p), np.sin(p)
        return (c + radius * (sa * a + ca * b),
                radius * rate * (ca * a - sa * b),
                -radius * rate * rate * (sa * a + ca * b))

    return reference


def simulate(controller, plant, reference, h=1e-4, t_end=20.0, record_dt=1e-3):
    """The closed loop of a robot's controller and plant FMUs (Gauss-Seidel, as
    cosim.simulate): at t_k the controller gets the plant's outputs (and xd, xd_dot, xd_ddot
    of `reference` when it has those inputs; `reference=None`: the controller's built-in
    circle alone, xd not recorded), steps, and the plant integrates over
    [t_k, t_k + h] with u held. Returns t, x, xd, e = x - xd, u, theta sampled every
    record_dt."""
    import numpy as np

    n = plant.n
    steps = round(t_end / h)
    every = round(record_dt / h)
    rows = []
    plant.initialize(0.0)
    y = plant.outputs()
    controller.set_plant_outputs(y)
    external = reference is not None and controller.has_reference_inputs
    nan = [math.nan] * n
    if external:
        controller.set_reference(np.concatenate(reference(0.0)))
    controller.initialize(0.0)
    for k in range(steps + 1):
        t = k * h
        controller.set_plant_outputs(y)
        if external:
            controller.set_reference(np.concatenate(reference(t)))
        controller.do_step(t, h)
        u = controller.get_u()
        if k % every == 0:
            rows.append((t, *y[2 * n:3 * n], *(reference(t)[0] if reference else nan), *u, *y[:n], *controller.get_e()))
        if k < steps:
            plant.set_u(u)
            plant.do_step(t, h)
            y = plant.outputs()
    a = np.array(rows)
    x, xd = a[:, 1:1 + n], a[:, 1 + n:1 + 2 * n]
    return {"t": a[:, 0], "x": x, "xd": xd, "u": a[:, 1 + 2 * n:1 + 3 * n],
            "theta": a[:, 1 + 3 * n:1 + 4 * n], "e": a[:, 1 + 4 * n:]}
