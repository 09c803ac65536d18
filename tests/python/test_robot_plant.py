"""The generated plant FMUs (<name>Plant.fmu of every robot in robots/robots.txt, built by
scripts/build-fmus through `package-fmus --robot`), driven through fmpy:

- the motion against Pinocchio's: the same open-loop currents, KT schedule and RK4 sub-steps
  integrated in Python with `pin.aba` (viscous friction off the torque) on the URDF inside
  the FMU; x against the frame placement, x_dot against the frame Jacobian, tau = KT u;
- energy (Pinocchio's kinetic + potential) kept with u = 0 and no friction, gravity on;
- the paper's arm through the general plant against the paper plant FMU (PlanarArmPlant),
  open loop and in the closed loop of the paper's case 1 with the paper controller FMU;
- the true arms of robots/true/ (scripts/true-arms) against their nominal descriptions;
- the FMU contents (binaries renamed, resources, documentation) and the packer's refusals.
"""

import json
import math
import subprocess
import zipfile

import numpy as np
import pinocchio as pin
import pytest

from ajfmu import cases, cosim
from ajfmu.robot_loops import PAPER_PLANT_OFF
from ajfmu.robots import ROBOTS, RobotPlantFMU, pinocchio_model
from conftest import REPO

PACKER = REPO / "target" / "release" / "package-fmus"
CHAIN_EVAL = REPO / "target" / "release" / "chain-eval"


def robot_plant_fmu(robot):
    assert robot.plant_fmu.is_file(), f"{robot.plant_fmu} is missing: run scripts/build-fmus"
    return robot.plant_fmu


def _u(t, n):
    """A fixed, smooth current sequence exciting every joint."""
    return [0.6 * math.sin((2 + i) * t + i) + 0.2 * math.sin((7 + 3 * i) * t) for i in range(n)]


def _kt(n):
    """A KT schedule with both switches inside a step (midpoint rule)."""
    return ([1.2 + 0.1 * i for i in range(n)], [2.0 - 0.2 * i for i in range(n)],
            [0.8 + 0.3 * i for i in range(n)], 0.3003, 0.6003)


def _vec(name, values):
    return {f"{name}[{i + 1}]": float(v) for i, v in enumerate(values)}


def _start(robot, q0, v0, kt, extra=None):
    kt0, kt1, kt2, t1, t2 = kt
    sv = {**_vec("theta0", q0), **_vec("theta_dot0", v0), **_vec("KT0", kt0),
          **_vec("KT1", kt1), **_vec("KT2", kt2), "t_KT1": t1, "t_KT2": t2,
          "max_substep": 1e-4,
          # Open loop against Pinocchio's unconstrained ODE: the URDF's hard stops and rate
          # bounds (the plant's defaults, issue 22) off; test_hard_stop_... covers them.
          **_vec("theta_min", [-math.inf] * len(q0)), **_vec("theta_max", [math.inf] * len(q0)),
          **_vec("max_joint_rate", [1e4] * len(q0))}
    sv.update(extra or {})
    return sv


def _initial_state(robot):
    n = robot.n
    q0 = [0.4, -0.7, 0.9][:n]
    if robot.name == "Scara3":
        q0[2] = -0.1  # the quill (prismatic, m)
    if robot.name == "Panda3":
        q0[2] = -0.9  # panda_joint4 lies in [-3.07, -0.07]
    return q0, [0.5, -0.3, 0.2][:n]


def _pin_model(robot):
    return pinocchio_model(robot)  # the whole URDF, or Pinocchio's reduction to --joints


def _pin_rk4(model, data, q, v, tau, h, damping):
    def acc(q, v):
        return pin.aba(model, data, q, v, tau - damping * v)
    a1 = acc(q, v)
    q2, v2 = q + v * (h / 2), v + a1 * (h / 2)
    a2 = acc(q2, v2)
    q3, v3 = q + v2 * (h / 2), v + a2 * (h / 2)
    a3 = acc(q3, v3)
    q4, v4 = q + v3 * h, v + a3 * h
    a4 = acc(q4, v4)
    return q + (v + 2 * v2 + 2 * v3 + v4) * (h / 6), v + (a1 + 2 * a2 + 2 * a3 + a4) * (h / 6)


@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_plant_motion_matches_pinocchio(name):
    """1 s of open loop at h = 1e-3 s (10 RK4 sub-steps each): θ, θ̇, x, ẋ of the FMU equal
    Pinocchio's integration of the same ODE by the same scheme to 1e-11. Both evaluate θ̈
    to rounding (our CRBA + Cholesky vs Pinocchio's ABA, test_chain_pinocchio.py), so the
    trajectories differ by rounding grown over 1000 steps: measured at most 2e-14 (the
    PUMA); any modelling difference (a wrong sign, a missing friction or gravity term, a KT
    switch in the wrong step) shows as 1e-4 or more."""
    robot = ROBOTS[name]
    n, h, steps = robot.n, 1e-3, 1000
    q0, v0 = _initial_state(robot)
    kt = _kt(n)
    fmu = RobotPlantFMU(robot_plant_fmu(robot), n, _start(robot, q0, v0, kt))
    model, data, frame = _pin_model(robot)
    damping = np.asarray(model.damping)
    q, v = np.array(q0), np.array(v0)
    moved = 0.0
    try:
        fmu.initialize(0.0)
        for k in range(steps):
            t = k * h
            u = np.array(_u(t, n))
            mid = t + h / 2
            gain = np.array(kt[0] if mid < kt[3] else kt[1] if mid < kt[4] else kt[2])
            fmu.set_u(u)
            fmu.do_step(t, h)
            for _ in range(10):
                q, v = _pin_rk4(model, data, q, v, gain * u, h / 10, damping)
            y = np.array(fmu.outputs())
            np.testing.assert_allclose(y[:n], q, rtol=0, atol=1e-11, err_msg=f"theta, t = {t + h}")
            np.testing.assert_allclose(y[n:2 * n], v, rtol=0, atol=1e-11, err_msg="theta_dot")
            pin.forwardKinematics(model, data, q, v)
            pin.updateFramePlacements(model, data)
            x = data.oMf[frame].translation[:n]
            jac = pin.computeFrameJacobian(model, data, q, frame, pin.LOCAL_WORLD_ALIGNED)[:n]
            np.testing.assert_allclose(y[2 * n:3 * n], x, rtol=0, atol=1e-11, err_msg="x")
            np.testing.assert_allclose(y[3 * n:], jac @ v, rtol=0, atol=1e-11, err_msg="x_dot")
            np.testing.assert_allclose(fmu.get_tau(), gain * u, rtol=1e-14, atol=0)
            moved = max(moved, np.abs(q - q0).max())
    finally:
        fmu.close()
    assert moved > 0.05  # the arm moves


@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_plant_keeps_energy_without_input_and_friction(name):
    """u = 0, damping = 0, gravity on: kinetic + potential energy (Pinocchio's, of the
    FMU's θ, θ̇) is constant to the RK4 error, here < 1e-9 relative over 2 s at
    max_substep = 2.5e-5 s (RK4's energy error is O(h⁴) per unit time; a wrong term in C
    or g breaks the balance at order 1)."""
    robot = ROBOTS[name]
    n = robot.n
    q0, v0 = _initial_state(robot)
    v0 = [3 * x for x in v0]
    sv = _start(robot, q0, v0, _kt(n), {**_vec("damping", [0.0] * n), "max_substep": 2.5e-5})
    model, data, _ = _pin_model(robot)
    fmu = RobotPlantFMU(robot_plant_fmu(robot), n, sv)

    def energy(y):
        q, v = np.array(y[:n]), np.array(y[n:2 * n])
        return pin.computeKineticEnergy(model, data, q, v) + pin.computePotentialEnergy(
            model, data, q)

    try:
        fmu.initialize(0.0)
        y = fmu.outputs()
        e0 = energy(y)
        drift = 0.0
        h = 1e-3
        for k in range(2000):
            fmu.set_u([0.0] * n)
            fmu.do_step(k * h, h)
            y = fmu.outputs()
            drift = max(drift, abs(energy(y) - e0) / max(abs(e0), 1.0))
    finally:
        fmu.close()
    assert drift < 1e-9, drift
    assert np.abs(np.array(y[:n]) - q0).max() > 0.1  # the arm moved


PAPER_SV = {"theta_dot0[1]": 0.4, "theta_dot0[2]": -0.8, "theta0[1]": math.pi / 2,
            "theta0[2]": math.pi / 6,
            "KT0[1]": 1.2, "KT0[2]": 1.0, "KT1[1]": 2.0, "KT1[2]": 1.2,
            "KT2[1]": 4.0, "KT2[2]": 3.0, "t_KT1": 0.7003, "t_KT2": 1.4003,
            "max_substep": 1e-4}


def _paper_u(t):
    return (0.5 * math.sin(2 * t) + 0.2 * math.sin(7 * t),
            0.3 * math.cos(3 * t) - 0.1 * math.sin(11 * t))


@pytest.mark.parametrize("h", [1e-3, 1e-4])
def test_paper_arm_general_plant_equals_paper_plant(plant_fmu, h):
    """robots/planar_2r_paper.urdf through the general plant against PlanarArmPlant.fmu,
    the same currents and KT schedule for 2 s: θ, θ̇, x, ẋ equal to 1e-12. Both integrate
    the same ODE by the same RK4 sub-steps; θ̈ differs only by rounding (the URDF's inertias
    give the paper's ϕd = [0.6278, 0.2875, 0.1162, 0.2013] to ~1e-16, docs/chain.md, and
    CRBA/RNEA agree with the closed forms to ~1e-15): measured 5e-15 (h = 1e-3) and 9e-15
    (h = 1e-4) over 2 s. The bound is 100 x that; a relative change of 1e-9 in one of the
    paper's parameters already moves θ by more."""
    # The paper plant has no joint limits: the URDF's hard stops and rate bounds (the
    # general plant's defaults, issue 22) off.
    general = RobotPlantFMU(robot_plant_fmu(ROBOTS["Planar2R"]), 2, {**PAPER_SV, **PAPER_PLANT_OFF})
    paper = cosim.FMUPlant(plant_fmu, PAPER_SV)
    try:
        for p in (general, paper):
            p.initialize(0.0)
        t = 0.0
        for _ in range(round(2.0 / h)):
            for p in (general, paper):
                p.set_u(_paper_u(t))
                p.do_step(t, h)
            t += h
            np.testing.assert_allclose(general.outputs(), paper.outputs(), rtol=0, atol=1e-12)
        assert abs(general.outputs()[1] - math.pi / 6) > 0.1  # the arm moved
    finally:
        general.close()
        paper.close()


@pytest.mark.slow
def test_paper_case1_closed_loop_through_general_plant(controller_fmu,
                                                       case1_fmu_controller_fmu_plant):
    """The paper's case 1 (controller FMU, h = 1e-4 s, 20 s) with the general plant of the
    paper's arm instead of PlanarArmPlant: the same x to 1e-12 m and the same RMSE to 1e-10
    relative (measured 3e-16 and 2e-16: the plants agree to rounding, test above, and the
    closed loop is stable, so rounding differences do not grow). This is the paper's case
    through the general plant; Table 1 through the general controller is
    test_robot_loops.py's."""
    csv, psv = cases.start_values("proposed", 1)
    psv = {k: v for k, v in psv.items() if not k.startswith(("phi_d", "l1", "l2", "lo", "theta_o"))}
    psv.update(PAPER_PLANT_OFF)
    ctrl = cosim.FMUController(controller_fmu, csv)
    plant = RobotPlantFMU(robot_plant_fmu(ROBOTS["Planar2R"]), 2, psv)
    try:
        r = cosim.simulate(ctrl, plant, circle=cases.circle_from(csv))
    finally:
        ctrl.close()
        plant.close()
    ref = case1_fmu_controller_fmu_plant
    assert ref["diverged_at"] is None
    np.testing.assert_allclose(r["x"], ref["x"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(cosim.rmse(r), cosim.rmse(ref), rtol=1e-10)


def _chain_eval(urdf, tip, task):
    out = subprocess.run([CHAIN_EVAL, "--urdf", urdf, "--tip", tip, "--task", task],
                         input="[]", capture_output=True, text=True, check=True)
    return json.loads(out.stdout)


@pytest.mark.parametrize("name", ["Puma3", "Scara3"])
def test_true_arms_are_the_nominal_ones_off_by_the_issues_margins(name):
    """robots/true/<arm>.urdf (scripts/true-arms): the nominal description's ϕk is 1.2 x
    the true arm's (20 % off), its masses 1.5 x (50 % off), and its ϕd 1.5 x where no
    massive link is fixed at a scaled offset (all bodies of the PUMA); the files are what
    the script writes."""
    robot = ROBOTS[name]
    subprocess.run([REPO / "scripts" / "true-arms", "--check"], check=True)
    nominal = _chain_eval(robot.urdf, robot.tip, robot.task)
    true = _chain_eval(robot.plant_urdf, robot.tip, robot.task)
    assert nominal["phi_k_names"] == true["phi_k_names"]
    np.testing.assert_allclose(nominal["phi_k"], 1.2 * np.array(true["phi_k"]), rtol=1e-14)
    phi_d, phi_d_true = np.array(nominal["phi_d"]), np.array(true["phi_d"])
    np.testing.assert_allclose(phi_d[::10], 1.5 * phi_d_true[::10], rtol=1e-14)  # masses
    if name == "Puma3":
        np.testing.assert_allclose(phi_d, 1.5 * phi_d_true, rtol=1e-13, atol=1e-15)


@pytest.mark.shipped  # binaries/win64
@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_plant_fmu_contents(name):
    robot = ROBOTS[name]
    with zipfile.ZipFile(robot_plant_fmu(robot)) as z:
        names = set(z.namelist())
        ident = f"{name}Plant"
        for f in (f"binaries/linux64/{ident}.so", f"binaries/win64/{ident}.dll",
                  "resources/robot.urdf", "resources/robot.json", "documentation/index.html",
                  "documentation/licenses/LICENSE-MIT", "documentation/licenses/THIRD-PARTY.txt"):
            assert f in names, f
        assert z.read("resources/robot.urdf") == robot.plant_urdf.read_bytes()
        md = z.read("modelDescription.xml").decode()
        assert f'modelIdentifier="{ident}"' in md
        assert "theta0[{}]".format(robot.n) in md
        assert f"theta0[{robot.n + 1}]" not in md


BAD = [
    ("tests/urdf/loop.urdf", "link2", "xy", "link 'link2' closes a loop"),
    ("tests/urdf/branch.urdf", "link1", "xy", "n = 1 moving joints"),
    ("tests/urdf/spherical.urdf", "link2", "xy", "joint 'elbow' has type 'spherical'"),
    ("tests/urdf/redundant_3r_planar.urdf", "tip", "xy", "n = 3 moving joints"),
    ("tests/urdf/zero_mass.urdf", "tip", "xy", "link2"),
    ("tests/urdf/bad_inertia.urdf", "tip", "xy", "link2"),
    ("robots/puma560_3dof.urdf", "hand", "xyz", "tip link 'hand' is not in the description"),
    ("tests/urdf/malformed.urdf", "l1", "xy", "malformed URDF"),
]


def _pack(tmp_path, *args):
    assert PACKER.is_file(), f"{PACKER} is missing: run scripts/build-fmus"
    out = tmp_path / "fmu"
    r = subprocess.run([PACKER, *map(str, args), "--out", out, "--platforms", "linux64"],
                       capture_output=True, text=True, cwd=REPO)
    return r, out


@pytest.mark.parametrize("urdf, tip, task, needle", BAD, ids=[b[0].split("/")[-1] for b in BAD])
def test_packer_refuses_bad_descriptions(tmp_path, urdf, tip, task, needle):
    r, out = _pack(tmp_path, "--robot", REPO / urdf, "--tip", tip, "--task", task,
                   "--name", "Bad")
    assert r.returncode != 0
    assert needle in r.stderr, r.stderr
    assert not out.exists() or not list(out.iterdir())


def test_packer_refuses_a_structural_mismatch(tmp_path):
    true = tmp_path / "true.urdf"
    true.write_text((REPO / "robots" / "puma560_3dof.urdf").read_text().replace(
        '<joint name="elbow" type="revolute">', '<joint name="elbow" type="prismatic">'))
    r, out = _pack(tmp_path, "--robot", REPO / "robots" / "puma560_3dof.urdf", "--tip", "wrist",
                   "--task", "xyz", "--name", "Bad", "--plant-robot", true)
    assert r.returncode != 0
    assert "joint 'elbow' is revolute in the nominal description and prismatic" in r.stderr, \
        r.stderr
    assert not out.exists() or not list(out.iterdir())


def test_hard_stop_holds_the_joint_at_its_urdf_limit():
    """Issue 22: the plant's default position limits are the URDF's <limit lower upper>
    (read here with ElementTree), enforced as a hard stop: a PUMA shoulder driven down by a
    constant current reaches its lower limit, stays exactly there with a rate >= 0 (no
    motion into the stop), while the other joints move freely; theta0 outside the limits is
    refused at exit-init."""
    import xml.etree.ElementTree as ET

    robot = ROBOTS["Puma3"]
    limits = [(float(j.find("limit").get("lower")), float(j.find("limit").get("upper")))
              for j in ET.parse(robot.plant_urdf).getroot().iter("joint")
              if j.get("type") == "revolute"]
    fmu = RobotPlantFMU(robot_plant_fmu(robot), 3, {**_vec("theta0", [0.3, -1.8, 0.5])})
    at_stop = 0
    try:
        fmu.initialize(0.0)
        for k in range(1000):
            fmu.set_u([0.0, -20.0, 0.0])
            fmu.do_step(k * 1e-3, 1e-3)
            y = fmu.outputs()
            assert y[1] >= limits[1][0]
            if y[1] == limits[1][0]:
                at_stop += 1
                assert y[4] >= 0.0
    finally:
        fmu.close()
    assert at_stop > 100, at_stop  # it reached the stop and stayed
    with pytest.raises(Exception, match="ExitInitializationMode"):
        bad = RobotPlantFMU(robot_plant_fmu(robot), 3, _vec("theta0", [0.0, -2.0, 0.0]))
        try:
            bad.initialize(0.0)
        finally:
            bad.close()
