"""Real robot descriptions as PyPI's `example-robot-data` (6.0.0) and `rtb-data` (2.0.0) ship
them, unedited, through the packer (issue 19): each either packs (a 2- or 3-joint sub-chain
named with --tip, --joints, --tip-offset; every other joint locked, grippers and sensor frames
merged) and its generated controller FMU, driven through fmpy, converges against a plant
integrated here with Pinocchio (`pin.aba`, RK4) on Pinocchio's own reduction of the URDF
(`buildReducedModel` at the same locked values) made into a perturbed copy (masses and
inertias +20 %, joint offsets +5 %, a payload of 10 % of the arm's mass at the tip), or is
refused with the message that says what to change.
"""

import json
import math
import subprocess
import sysconfig
import zipfile
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from fmpy import read_model_description

from ajfmu.robots import RobotControllerFMU
from conftest import REPO

PACKER = REPO / "target" / "release" / "package-fmus"


def _data_dirs():
    erd = Path(sysconfig.get_paths()["purelib"]) / "cmeel.prefix" / "share" / \
        "example-robot-data" / "robots"
    try:
        import rtbdata
    except ImportError:  # pragma: no cover - requirements.txt installs it
        rtbdata = None
    assert erd.is_dir() and rtbdata is not None, \
        "example-robot-data and rtb-data are missing: pip install -r requirements.txt"
    return erd, Path(rtbdata.__file__).parent / "xacro"


ERD, RTB = _data_dirs()

# name: (URDF, packer arguments); every one packs.
PACKS = {
    "UR5": (ERD / "ur_description/urdf/ur5_robot.urdf",
            ["--tip", "wrist_1_link",
             "--joints", "shoulder_pan_joint,shoulder_lift_joint,elbow_joint"]),
    "Panda": (ERD / "panda_description/urdf/panda.urdf",
              ["--tip", "panda_link5", "--joints", "panda_joint1,panda_joint2,panda_joint4"]),
    "Pendulum": (ERD / "double_pendulum_description/urdf/double_pendulum.urdf",
                 ["--tip", "link2", "--tip-offset", "0,0,0.2"]),
    # Every first moment zero (the masses at the link origins): the gain rule's rod scale.
    "KR16": (RTB / "kuka_description/kuka_kr16/urdf/kr16_2.urdf",
             ["--tip", "link_4", "--joints", "joint_a1,joint_a2,joint_a3"]),
}

# (URDF, packer arguments, what the refusal must say)
REFUSALS = [
    (ERD / "ur_description/urdf/ur5_robot.urdf", ["--tip", "forearm_link"],
     "joint 'elbow_joint' does not move the tip link 'forearm_link' (the tip lies on its axis)"),
    (ERD / "double_pendulum_description/urdf/double_pendulum.urdf",
     ["--tip", "link2", "--tip-offset", "0,0,0.2", "--task", "xy"],
     "the chain moves the tip in the y-z plane; use --task yz"),
    (ERD / "ur_description/urdf/ur5_robot.urdf", ["--tip", "tool0"],
     "the chain has n = 6 moving joints"),
    (ERD / "finger_edu_description/robots/finger_edu.urdf", ["--tip", "finger_tip_link"],
     "link 'finger_lower_link' has an inertia about its centre of mass that is not positive "
     "definite: izz = 0"),
    (ERD / "kinova_description/robots/kinova.urdf",
     ["--tip", "j2s6s200_link_4",
      "--joints", "j2s6s200_joint_1,j2s6s200_joint_2,j2s6s200_joint_3",
      "--lock", "j2s6s200_joint_3=0"],
     "--lock names joint 'j2s6s200_joint_3'"),
    (RTB / "abb_irb140_description/urdf/irb140.urdf", ["--tip", "link_4"],
     "moving link 'link_1' (with the links fixed to it) has no positive mass"),
    (RTB / "kuka_description/kuka_lbr_iiwa/urdf/lbr_iiwa_14_r820.urdf", ["--tip", "link_4"],
     "has no positive mass"),
    (RTB / "abb_irb140_description/urdf/irb140.xacro", ["--tip", "link_4"],
     "this is a xacro file, not a URDF: expand it first"),
]


def _pack(out, urdf, args, name):
    assert PACKER.is_file(), f"{PACKER} is missing: cargo build --release --bins"
    return subprocess.run([PACKER, "--robot", urdf, *args, "--name", name, "--out", out,
                           "--platforms", "linux64"], capture_output=True, text=True)


@pytest.mark.parametrize("urdf, args, needle", REFUSALS,
                         ids=[f"{u.stem}-{a[1]}" for u, a, _ in REFUSALS])
def test_refusals_say_what_to_change(tmp_path, urdf, args, needle):
    assert urdf.is_file(), urdf
    r = _pack(tmp_path / "fmu", urdf, args, "Bad")
    assert r.returncode == 1, r.stdout + r.stderr
    assert needle in r.stderr, r.stderr
    assert "no FMU written" in r.stderr
    assert not (tmp_path / "fmu").exists() or not list((tmp_path / "fmu").iterdir())


@pytest.fixture(scope="session")
def packed(tmp_path_factory):
    out = tmp_path_factory.mktemp("real-robots")
    for name, (urdf, args) in PACKS.items():
        r = _pack(out, urdf, args, name)
        assert r.returncode == 0, f"{name}: {r.stderr}"
    return out


def _starts(md, name):
    """Start values of the array variable `name` ([1]..[n]) in a model description."""
    vals = {}
    for v in md.modelVariables:
        if v.name.startswith(name + "["):
            vals[int(v.name[len(name) + 1:-1])] = float(v.start)
    return [vals[i] for i in sorted(vals)]


def _default_lock(model, jid):
    """0, or the middle of the joint's limits where 0 lies outside them (the packer's rule,
    docs/robots-from-urdf.md), for a 1-dof joint."""
    i = model.joints[jid].idx_q
    lo, hi = model.lowerPositionLimit[i], model.upperPositionLimit[i]
    return 0.5 * (lo + hi) if np.isfinite(lo) and np.isfinite(hi) and not lo <= 0 <= hi else 0.0


def _reduced_true_arm(urdf, robot, perturb=True):
    """Pinocchio's reduction of the URDF to the controlled joints (every other joint locked
    at robot.json's value, or the default rule off the path), perturbed (unless not
    `perturb`), with a task-point frame; returns (model, frame id, controlled joint
    names)."""
    model = pin.buildModelFromUrdf(str(urdf))
    tip = model.getFrameId(robot["tip"])
    path = [model.names[j] for j in model.supports[model.frames[tip].parentJoint]][1:]
    lock = robot.get("lock", {})
    controlled = robot.get("joints") or [j for j in path if j not in lock]
    q_ref = pin.neutral(model)
    locked = []
    for jid in range(1, model.njoints):
        name = model.names[jid]
        if name in controlled:
            continue
        locked.append(jid)
        q_ref[model.joints[jid].idx_q] = lock.get(name, _default_lock(model, jid))
    red = pin.buildReducedModel(model, locked, q_ref)
    assert [red.names[j] for j in range(1, red.njoints)] == controlled
    mass = sum(red.inertias[j].mass for j in range(1, red.njoints)) if perturb else 0.0
    for j in range(1, red.njoints if perturb else 1):
        i = red.inertias[j]
        red.inertias[j] = pin.Inertia(1.2 * i.mass, i.lever, 1.2 * i.inertia)
        if j > 1:
            p = red.jointPlacements[j].copy()
            p.translation = 1.05 * p.translation
            red.jointPlacements[j] = p
    f = red.frames[red.getFrameId(robot["tip"])]
    point = f.placement * pin.SE3(np.eye(3), np.array(robot.get("tip_offset", [0, 0, 0]), float))
    if perturb:
        red.appendBodyToJoint(f.parentJoint, pin.Inertia.FromSphere(0.1 * mass, 0.03), point)
    fid = red.addFrame(pin.Frame("task_point", f.parentJoint, point, pin.FrameType.OP_FRAME))
    return red, fid, controlled


class Diverged(RuntimeError):
    def __init__(self, message, t):
        super().__init__(message)
        self.t = t


ROWS = {"xy": [0, 1], "xz": [0, 2], "yz": [1, 2], "xyz": [0, 1, 2]}


def _closed_loop(fmu_dir, name, urdf, t_end=4.0, perturb=True, start_values=None):
    """The controller FMU `name` against the Pinocchio plant; the errors e(t_k), the step."""
    ctrl_path = fmu_dir / f"{name}Controller.fmu"
    robot = json.loads(zipfile.ZipFile(ctrl_path).read("resources/robot.json"))
    model, fid, controlled = _reduced_true_arm(urdf, robot, perturb)
    data = model.createData()
    n = len(controlled)
    rows = ROWS[robot["task"]]
    q = np.array(_starts(read_model_description(str(fmu_dir / f"{name}Plant.fmu")), "theta0"))
    v = np.zeros(n)
    h = read_model_description(str(ctrl_path)).defaultExperiment.stepSize
    h = float(h)
    sub = max(1, math.ceil(h / 2e-4))
    dt = h / sub

    def acc(q, v, tau):
        return pin.aba(model, data, q, v, tau - model.damping * v)

    def outputs(q, v):
        pin.forwardKinematics(model, data, q, v)
        pin.updateFramePlacements(model, data)
        x = data.oMf[fid].translation[rows]
        j = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)[:3][rows]
        return np.concatenate([q, v, x, j @ v])

    ctrl = RobotControllerFMU(ctrl_path, n, start_values or {})
    try:
        ctrl.set_plant_outputs(outputs(q, v))
        ctrl.initialize(0.0)
        errors = []
        for k in range(round(t_end / h)):
            ctrl.set_plant_outputs(outputs(q, v))
            ctrl.do_step(k * h, h)
            tau = np.array(ctrl.get_u())  # KT = 1 N m/A, the controller's nominal K
            errors.append(np.array(ctrl.get_e()))
            for _ in range(sub):  # RK4, u held
                k1v = acc(q, v, tau)
                k2v = acc(q + 0.5 * dt * v, v + 0.5 * dt * k1v, tau)
                k3v = acc(q + 0.5 * dt * (v + 0.5 * dt * k1v), v + 0.5 * dt * k2v, tau)
                k4v = acc(q + dt * (v + 0.5 * dt * k2v), v + dt * k3v, tau)
                q, v = (q + dt * (v + dt / 6 * (k1v + k2v + k3v)),
                        v + dt / 6 * (k1v + 2 * k2v + 2 * k3v + k4v))
            if not (np.all(np.isfinite(q)) and np.all(np.abs(v) < 1e3)):
                raise Diverged(f"{name}: the plant diverged at t = {k * h:.3f} s", k * h)
    finally:
        ctrl.close()
    return np.array(errors), h


@pytest.mark.parametrize("name", list(PACKS))
def test_real_arm_converges_against_a_perturbed_pinocchio_plant(packed, name):
    """Every controller parameter at its default (issue 22: the circle of radius r centred
    on the tip measured at the first step, entered by the smooth start) against the true
    (longer, heavier, loaded) arm: converged, over the last second of 4 s the RMS error is
    below 5 % of r (the adaptation is slow on purpose, Γk, Γd of docs/robot-controller.md,
    so a residual of the model error remains), and it never exceeds r on the way (no
    divergence)."""
    urdf, _ = PACKS[name]
    e, h = _closed_loop(packed, name, urdf)
    md = read_model_description(str(packed / f"{name}Controller.fmu"))
    (radius,) = [float(v.start) for v in md.modelVariables if v.name == "circle_radius"]
    norm = np.linalg.norm(e, axis=1)
    late = np.sqrt(np.mean(norm[-round(1.0 / h):] ** 2))
    assert late < 0.05 * radius, (name, late, radius)
    assert norm.max() < radius, (name, norm.max(), radius)


def test_robot_json_records_the_chain(packed):
    """resources/robot.json holds the choices the FMU rebuilds its chain from (the locked
    joints' values written out) and the documentation says what was chosen."""
    with zipfile.ZipFile(packed / "UR5Controller.fmu") as z:
        robot = json.loads(z.read("resources/robot.json"))
        doc = z.read("documentation/index.html").decode()
    assert robot["version"] == 2 and robot["task"] == "xyz" and robot["tip"] == "wrist_1_link"
    assert robot["joints"] == ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint"]
    # wrist_1_joint moves wrist_1_link (on the path): locked; wrist_2 and beyond: off it.
    assert robot["lock"] == {"wrist_1_joint": 0.0}
    assert "wrist_2_joint" in doc and "Controlled joints" in doc
    with zipfile.ZipFile(packed / "PandaController.fmu") as z:
        robot = json.loads(z.read("resources/robot.json"))
    assert robot["lock"] == {"panda_joint3": 0.0, "panda_joint5": 0.0}
    with zipfile.ZipFile(packed / "PendulumController.fmu") as z:
        robot = json.loads(z.read("resources/robot.json"))
    assert robot["task"] == "yz" and robot["tip_offset"] == [0.0, 0.0, 0.2]


def _link(name, mass, inertia):
    return (f'<link name="{name}"><inertial><origin xyz="0 0 0"/><mass value="{mass}"/>'
            f'<inertia ixx="{inertia}" ixy="0" ixz="0" iyy="{inertia}" iyz="0" '
            f'izz="{inertia}"/></inertial></link>')


# A PUMA-like arm written the ROS-Industrial way: every link's mass at its origin (every
# nominal first moment 0), a light wrist.
ROSI = f"""<robot name="rosi"><link name="base_link"/>{_link("l1", 10, 0.3)}{_link("l2", 8, 0.2)}
{_link("l3", 1.0, 0.005)}<link name="tool0"/>
<joint name="j1" type="revolute"><parent link="base_link"/><child link="l1"/>
  <origin xyz="0 0 0.6"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="100" velocity="2"/></joint>
<joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
  <origin xyz="0 0.2 0"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="100" velocity="2"/></joint>
<joint name="j3" type="revolute"><parent link="l2"/><child link="l3"/>
  <origin xyz="0.43 0 0"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="100" velocity="2"/></joint>
<joint name="t" type="fixed"><parent link="l3"/><child link="tool0"/><origin xyz="0.25 0 0"/></joint>
</robot>"""


def test_gain_rule_for_zero_first_moments(tmp_path):
    """With every nominal first moment 0 the gain rule scales the first moments' Γd by a
    uniform rod along each link, 0.1 max_b m_b l_b / 2 (docs/robots-from-urdf.md), here
    0.1 * 8 kg * 0.43 m / 2: the default gains track the default circle on the nominal arm.
    The old fallback, a scale of 1 kg m (Γd 1 / (0.1 * 1.72)^2 = 34 times larger), diverges
    within half a second on the same loop: the test can tell the rules apart."""
    urdf = tmp_path / "rosi.urdf"
    urdf.write_text(ROSI)
    r = _pack(tmp_path, urdf, ["--tip", "tool0"], "Rosi")
    assert r.returncode == 0, r.stderr
    md = read_model_description(str(tmp_path / "RosiController.fmu"))
    starts = {v.name: v.start for v in md.modelVariables}
    assert all(float(starts[f"phi_d_hat0_first_moment[{i}]"]) == 0.0 for i in range(1, 7))
    (radius,) = [float(starts["circle_radius"])]
    e, h = _closed_loop(tmp_path, "Rosi", urdf, t_end=4.0, perturb=False)
    norm = np.linalg.norm(e, axis=1)
    late = np.sqrt(np.mean(norm[-round(1.0 / h):] ** 2))
    assert late < 0.05 * radius and norm.max() < radius, (late, norm.max(), radius)
    rod = 0.1 * 8 * 0.43 / 2
    old = {f"Gamma_d_first_moment[{i}]": float(starts[f"Gamma_d_first_moment[{i}]"]) / rod ** 2
           for i in range(1, 7)}
    with pytest.raises(Diverged) as diverged:
        _closed_loop(tmp_path, "Rosi", urdf, t_end=1.0, perturb=False, start_values=old)
    assert diverged.value.t < 0.5
