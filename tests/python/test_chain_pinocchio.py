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

import numpy as np
import pinocchio as pin
import pytest

from conftest import REPO

CHAIN_EVAL = REPO / "target" / "release" / "chain-eval"
TOL = 1e-10
STATES = 60

# Every robot shipped in robots/, with its tip link and task.
ROBOTS = {
    "planar_2r_paper.urdf": ("tool", "xy"),
    "puma560_3dof.urdf": ("wrist", "xyz"),
    "scara_3dof.urdf": ("tool", "xyz"),
}


def test_every_robot_is_checked():
    assert sorted(p.name for p in (REPO / "robots").glob("*.urdf")) == sorted(ROBOTS)


def chain_eval(urdf, tip, task, states):
    assert CHAIN_EVAL.is_file(), f"{CHAIN_EVAL} is missing: build with scripts/build-fmus"
    out = subprocess.run(
        [CHAIN_EVAL, "--urdf", urdf, "--tip", tip, "--task", task],
        input=json.dumps(states), capture_output=True, text=True, check=True)
    return json.loads(out.stdout)


def assert_close(ours, reference, what):
    ours, reference = np.asarray(ours, float), np.asarray(reference, float)
    assert ours.shape == reference.shape, what
    err = np.max(np.abs(ours - reference))
    scale = max(1.0, np.max(np.abs(reference)))
    assert err <= TOL * scale, f"{what}: max error {err:.3e} (scale {scale:.3e})\n{ours}\n{reference}"


@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_chain_matches_pinocchio(name):
    tip, task = ROBOTS[name]
    urdf = str(REPO / "robots" / name)
    model = pin.buildModelFromUrdf(urdf)
    data = model.createData()
    n = model.nv
    rng = np.random.default_rng(20260512)
    states = [
        {"q": rng.uniform(-np.pi, np.pi, n).tolist() if name != "scara_3dof.urdf"
         else np.r_[rng.uniform(-np.pi, np.pi, 2), rng.uniform(-0.2, 0.0)].tolist(),
         "qd": rng.uniform(-3, 3, n).tolist(),
         "qdd": rng.uniform(-10, 10, n).tolist(),
         "tau": rng.uniform(-20, 20, n).tolist()}
        for _ in range(STATES)]
    result = chain_eval(urdf, tip, task, states)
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
        mass = pin.crba(model, data, q)
        mass = np.triu(mass) + np.triu(mass, 1).T
        assert_close(ours["M"], mass, "M")
        assert_close(ours["C"], pin.computeCoriolisMatrix(model, data, q, qd), "C")
        assert_close(ours["g"], pin.computeGeneralizedGravity(model, data, q), "g")
        tau_ref = pin.rnea(model, data, q, qd, qdd)
        assert_close(ours["rnea"], tau_ref, "rnea")
        assert_close(ours["Yd_phi_d"], tau_ref, "Yd phi_d")
        assert_close(ours["aba"], pin.aba(model, data, q, qd, tau - damping * qd), "aba")
        assert_close(ours["Yk_phi_k_plus_J0_zeta"], j_ref[:m] @ qd, "Yk phi_k + J0 zeta")


@pytest.mark.parametrize("urdf, tip, task, needle", [
    ("tests/urdf/branch.urdf", "link2", "xy", "link 'link1' branches"),
    ("tests/urdf/redundant_3r_planar.urdf", "tip", "xy", "n = 3 moving joints"),
    ("robots/puma560_3dof.urdf", "hand", "xyz", "tip link 'hand' is not in the description"),
])
def test_chain_eval_reports_bad_descriptions(urdf, tip, task, needle):
    out = subprocess.run([CHAIN_EVAL, "--urdf", REPO / urdf, "--tip", tip, "--task", task],
                         input="[]", capture_output=True, text=True)
    assert out.returncode == 1 and out.stdout == ""
    assert needle in out.stderr, out.stderr
