"""The chain algorithms (src/chain, through target/release/chain-eval) against Pinocchio,
which reads the same URDFs: on random states of every robot in robots/, the tip position and
its Jacobian against the frame placement and the LOCAL_WORLD_ALIGNED frame Jacobian (linear
part), dJ/dt against the frame Jacobian time variation, M against crba, C against
computeCoriolisMatrix, g against computeGeneralizedGravity, inverse dynamics and the
Slotine-Li regressor Yd ϕd against rnea, forward dynamics against aba (with the URDF's viscous
friction taken off the torque), Yk ϕk against J ζ. Agreement to 1e-10 relative.
"""

import json
import subprocess
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from ajfmu.robots import Robot, pinocchio_model, reduced_model
from conftest import REPO

CHAIN_EVAL = REPO / "target" / "release" / "chain-eval"
TOL = 1e-10
STATES = 60

# Every robot shipped in robots/, with its tip link, task and controlled joints (None: every
# moving joint on the path; else Pinocchio's buildReducedModel locks the others).
ROBOTS = {
    "planar_2r_paper.urdf": ("tool", "xy", None),
    "puma560_3dof.urdf": ("wrist", "xyz", None),
    "scara_3dof.urdf": ("tool", "xyz", None),
    "ur5_robot.urdf": ("wrist_1_link", "xyz",
                       "shoulder_pan_joint,shoulder_lift_joint,elbow_joint"),
    "panda.urdf": ("panda_link5", "xyz", "panda_joint1,panda_joint2,panda_joint4"),
}


def test_every_robot_is_checked():
    assert sorted(p.name for p in (REPO / "robots").glob("*.urdf")) == sorted(ROBOTS)


def chain_eval(urdf, tip, task, states, extra=()):
    assert CHAIN_EVAL.is_file(), f"{CHAIN_EVAL} is missing: build with scripts/build-fmus"
    out = subprocess.run(
        [CHAIN_EVAL, "--urdf", urdf, "--tip", tip, "--task", task, *extra],
        input=json.dumps(states), capture_output=True, text=True, check=True)
    return json.loads(out.stdout)


def assert_close(ours, reference, what):
    ours, reference = np.asarray(ours, float), np.asarray(reference, float)
    assert ours.shape == reference.shape, what
    err = np.max(np.abs(ours - reference))
    scale = max(1.0, np.max(np.abs(reference)))
    assert err <= TOL * scale, f"{what}: max error {err:.3e} (scale {scale:.3e})\n{ours}\n{reference}"


def check_dynamics(model, data, ours, q, qd, qdd, tau, damping):
    """M against crba, C, g, inverse dynamics and Yd phi_d against rnea, forward dynamics
    against aba (the URDF's viscous friction taken off the torque)."""
    mass = pin.crba(model, data, q)
    assert_close(ours["M"], np.triu(mass) + np.triu(mass, 1).T, "M")
    assert_close(ours["C"], pin.computeCoriolisMatrix(model, data, q, qd), "C")
    assert_close(ours["g"], pin.computeGeneralizedGravity(model, data, q), "g")
    tau_ref = pin.rnea(model, data, q, qd, qdd)
    assert_close(ours["rnea"], tau_ref, "rnea")
    assert_close(ours["Yd_phi_d"], tau_ref, "Yd phi_d")
    assert_close(ours["aba"], pin.aba(model, data, q, qd, tau - damping * qd), "aba")


@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_chain_matches_pinocchio(name):
    tip, task, joints = ROBOTS[name]
    urdf = str(REPO / "robots" / name)
    extra = ("--joints", joints) if joints else ()
    robot = Robot(name, Path(urdf), tip, task, Path(urdf), extra)
    model, data, _ = pinocchio_model(robot)
    n = model.nv
    rng = np.random.default_rng(20260512)
    states = [
        {"q": rng.uniform(-np.pi, np.pi, n).tolist() if name != "scara_3dof.urdf"
         else np.r_[rng.uniform(-np.pi, np.pi, 2), rng.uniform(-0.2, 0.0)].tolist(),
         "qd": rng.uniform(-3, 3, n).tolist(),
         "qdd": rng.uniform(-10, 10, n).tolist(),
         "tau": rng.uniform(-20, 20, n).tolist()}
        for _ in range(STATES)]
    result = chain_eval(urdf, tip, task, states, extra)
    assert result["n"] == n
    assert result["joints"] == [model.names[i] for i in range(1, model.njoints)]
    frame = model.getFrameId(tip)
    m = len(task)
    damping = np.asarray(result["damping"])
    assert_close(damping, model.damping, "viscous friction")
    assert len(result["states"]) == STATES
    phi_d = np.asarray(result["phi_d"])
    # Our 10 parameters per body equal Pinocchio's (same order, about the joint frame).
    assert_close(phi_d, np.concatenate([model.inertias[i].toDynamicParameters()
                                        for i in range(1, model.njoints)]), "phi_d")
    for state, ours in zip(states, result["states"]):
        q, qd, qdd, tau = (np.asarray(state[k]) for k in ("q", "qd", "qdd", "tau"))
        pin.forwardKinematics(model, data, q, qd)
        pin.updateFramePlacements(model, data)
        tip_ref = data.oMf[frame].translation
        assert_close(ours["tip"], tip_ref, "tip position")
        assert_close(ours["x"], tip_ref[:m], "task position")
        j_ref = pin.computeFrameJacobian(model, data, q, frame, pin.LOCAL_WORLD_ALIGNED)[:3]
        assert_close(ours["J_tip"], j_ref, "tip Jacobian")
        assert_close(ours["J"], j_ref[:m], "task Jacobian")
        pin.computeJointJacobiansTimeVariation(model, data, q, qd)
        dj_ref = pin.getFrameJacobianTimeVariation(model, data, frame, pin.LOCAL_WORLD_ALIGNED)[:3]
        assert_close(ours["dJ_tip"], dj_ref, "dJ/dt")
        check_dynamics(model, data, ours, q, qd, qdd, tau, damping)
        assert_close(ours["Yk_phi_k_plus_J0_zeta"], j_ref[:m] @ qd, "Yk phi_k + J0 zeta")


@pytest.mark.parametrize("urdf, tip, task, needle", [
    ("tests/urdf/branch.urdf", "link1", "xy", "n = 1 moving joints"),
    ("tests/urdf/redundant_3r_planar.urdf", "tip", "xy", "n = 3 moving joints"),
    ("robots/puma560_3dof.urdf", "hand", "xyz", "tip link 'hand' is not in the description"),
])
def test_chain_eval_reports_bad_descriptions(urdf, tip, task, needle):
    out = subprocess.run([CHAIN_EVAL, "--urdf", REPO / urdf, "--tip", tip, "--task", task],
                         input="[]", capture_output=True, text=True)
    assert out.returncode == 1 and out.stdout == ""
    assert needle in out.stderr, out.stderr


def _sub_chain_cases():
    """Sub-chains of real descriptions (issue 19): (id, urdf, tip, task, joints, lock)."""
    import sysconfig
    from pathlib import Path

    erd = Path(sysconfig.get_paths()["purelib"]) / "cmeel.prefix" / "share" / \
        "example-robot-data" / "robots"
    return [
        ("ur5", erd / "ur_description/urdf/ur5_robot.urdf", "wrist_1_link", "xyz",
         ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint"], {"wrist_1_joint": 0.4}),
        ("panda", erd / "panda_description/urdf/panda.urdf", "panda_link5", "xyz",
         ["panda_joint1", "panda_joint2", "panda_joint4"], {"panda_joint3": -0.3}),
        ("pendulum-yz", erd / "double_pendulum_description/urdf/double_pendulum.urdf", "link2",
         "yz", ["joint1", "joint2"], {}),
        ("branch", REPO / "tests/urdf/branch.urdf", "link2", "xy", ["shoulder", "elbow"], {}),
    ]


@pytest.mark.parametrize("case", _sub_chain_cases(), ids=lambda c: c[0])
def test_sub_chain_matches_pinocchios_reduced_model(case):
    """A sub-chain (joints off the path and locked ones merged) against Pinocchio's
    buildReducedModel of the whole URDF with the same joints locked at the same values (the
    default rule off the path: 0, or the middle of the limits where 0 lies outside them):
    the 10 parameters per body, tip, Jacobian rows of the task, M, g."""
    _, urdf, tip, task, joints, lock = case
    assert urdf.is_file(), f"{urdf}: pip install -r requirements.txt (example-robot-data)"
    red = reduced_model(pin.buildModelFromUrdf(str(urdf)), joints, lock)
    data = red.createData()
    args = ["--joints", ",".join(joints)]
    if lock:
        args += ["--lock", ",".join(f"{k}={v}" for k, v in lock.items())]
    rng = np.random.default_rng(19)
    n = len(joints)
    states = [{"q": rng.uniform(-1.5, 1.5, n).tolist(), "qd": rng.uniform(-2, 2, n).tolist(),
               "qdd": [0.0] * n, "tau": [0.0] * n} for _ in range(10)]
    out = subprocess.run([CHAIN_EVAL, "--urdf", urdf, "--tip", tip, "--task", task, *args],
                         input=json.dumps(states), capture_output=True, text=True, check=True)
    result = json.loads(out.stdout)
    assert result["joints"] == joints
    assert_close(np.asarray(result["phi_d"]),
                 np.concatenate([red.inertias[i].toDynamicParameters()
                                 for i in range(1, red.njoints)]), "phi_d")
    rows = {"xy": [0, 1], "xz": [0, 2], "yz": [1, 2], "xyz": [0, 1, 2]}[task]
    frame = red.getFrameId(tip)
    for state, ours in zip(states, result["states"]):
        q = np.asarray(state["q"])
        pin.forwardKinematics(red, data, q)
        pin.updateFramePlacements(red, data)
        assert_close(ours["x"], data.oMf[frame].translation[rows], "task position")
        j = pin.computeFrameJacobian(red, data, q, frame, pin.LOCAL_WORLD_ALIGNED)[:3]
        assert_close(ours["J"], j[rows], "task Jacobian")
        mass = pin.crba(red, data, q)
        assert_close(ours["M"], np.triu(mass) + np.triu(mass, 1).T, "M")
        assert_close(ours["g"], pin.computeGeneralizedGravity(red, data, q), "g")


# Issue 20: the whole 6- and 7-joint arms of robots/ (as example-robot-data ships them), read
# with `chain-eval --any-dof`: besides the quantities above, the angular rows of the frame
# Jacobian and their time variation (src/pose.rs), the last body's rotation and the 3-row
# kinematic regressor of the tip position that a pose task adapts.
WHOLE_ARMS = {
    "ur5": ("ur5_robot.urdf", "wrist_3_link"),
    "panda": ("panda.urdf", "panda_link7"),
}


@pytest.mark.parametrize("arm", sorted(WHOLE_ARMS))
def test_whole_six_and_seven_joint_arms_match_pinocchio(arm):
    name, tip = WHOLE_ARMS[arm]
    urdf = str(REPO / "robots" / name)
    full = pin.buildModelFromUrdf(urdf)
    rng = np.random.default_rng(20)
    probe = chain_eval(urdf, tip, "xyz", [], ("--any-dof",))
    model = reduced_model(full, probe["joints"])
    data = model.createData()
    n = model.nv
    assert probe["n"] == n == {"ur5": 6, "panda": 7}[arm]
    assert probe["joints"] == [model.names[i] for i in range(1, model.njoints)]
    assert_close(np.asarray(probe["phi_d"]),
                 np.concatenate([model.inertias[i].toDynamicParameters()
                                 for i in range(1, model.njoints)]), "phi_d")
    states = [{"q": rng.uniform(-np.pi, np.pi, n).tolist(), "qd": rng.uniform(-3, 3, n).tolist(),
               "qdd": rng.uniform(-10, 10, n).tolist(), "tau": rng.uniform(-20, 20, n).tolist()}
              for _ in range(20)]
    result = chain_eval(urdf, tip, "xyz", states, ("--any-dof",))
    damping = np.asarray(result["damping"])
    frame = model.getFrameId(tip)
    last = model.njoints - 1
    for state, ours in zip(states, result["states"]):
        q, qd, qdd, tau = (np.asarray(state[k]) for k in ("q", "qd", "qdd", "tau"))
        assert "J" not in ours and "x" not in ours  # no square task for n > 3
        pin.forwardKinematics(model, data, q, qd)
        pin.updateFramePlacements(model, data)
        assert_close(ours["tip"], data.oMf[frame].translation, "tip position")
        assert_close(ours["R_last"], data.oMi[last].rotation, "last body's rotation")
        j6 = pin.computeFrameJacobian(model, data, q, frame, pin.LOCAL_WORLD_ALIGNED)
        assert_close(ours["J_tip"], j6[:3], "linear rows of the frame Jacobian")
        assert_close(ours["J_omega"], j6[3:], "angular rows of the frame Jacobian")
        pin.computeJointJacobiansTimeVariation(model, data, q, qd)
        dj6 = pin.getFrameJacobianTimeVariation(model, data, frame, pin.LOCAL_WORLD_ALIGNED)
        assert_close(ours["dJ_tip"], dj6[:3], "dJv/dt")
        assert_close(ours["dJ_omega"], dj6[3:], "dJw/dt")
        check_dynamics(model, data, ours, q, qd, qdd, tau, damping)
        assert_close(ours["Yk3_phi_k_plus_J0_zeta"], j6[:3] @ qd, "Yk phi_k + J0 zeta (3 rows)")
