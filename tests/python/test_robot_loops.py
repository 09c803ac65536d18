"""The closed loops of the robots in robots/robots.txt through fmpy, each robot's generated
controller and plant FMUs (python/ajfmu/robot_loops.py has the cases; scripts/robot-loops
writes their table and figure into docs/robot-loops.md):

- the paper's planar 2R through the general controller and plant: the paper's cases, RMSE
  against today's Table 1 of the paper FMUs (docs/results/table1.json);
- every robot with every parameter at its default (issue 22): the controller from the
  nominal description, the plant from a true arm 20 % off in phi_k and 50 % off in phi_d,
  the actuator gain changing 1 -> 1.6 -> 2.5, over the default experiment: converges to
  1 % of the circle's radius with |u| inside the URDF's limits.
"""

import xml.etree.ElementTree as ET

import numpy as np
import pytest

from ajfmu import robot_loops as loops
from ajfmu.robots import option as loops_option
from conftest import REPO

pytestmark = pytest.mark.slow  # the closed loops of every robot (module fixtures, minutes)


@pytest.fixture(scope="module")
def today():
    return loops.today_table1(REPO / "docs" / "results" / "table1.json")


@pytest.fixture(scope="module")
def spatial(tmp_path_factory):
    return {r["name"]: r for r in loops.default_runs(tmp_path_factory.mktemp("robot-defaults"))}


@pytest.fixture(scope="module")
def paper():
    return {(law, case): loops.paper_run(law, case) for law, case in loops.PAPER_RUNS}


@pytest.mark.parametrize("law, case", loops.PAPER_RUNS)
def test_paper_arm_through_the_general_code_is_close_to_table1(today, paper, law, case):
    """RMSE of the general Planar2R FMUs on the paper's case against today's Table 1 (the
    paper FMUs). Not within 1 %, and not expected to be: the general law adapts the five
    inertial parameters of the URDF, whose map T to the paper's [a1..a4] makes no diagonal
    Γd reproduce the paper's Γd = 0.001 I4 (robot_loops.paper_start_values); with the
    least-squares Γd the proposed law and (41) come within 0.4 % on x1 and 1.2 % on x2, and
    (42), whose u leans on ϕ̂d alone (no actuator adaptation in u), within 4.2 % / 1.6 %
    (docs/robot-loops.md). The bounds here are 1.5 % and 5 %; the kinematics, actuator
    adaptation and plant are the paper's to 1e-12 (test_robot_plant.py and the
    controller's step-by-step test with ϕ̂d frozen, src/models/robot_controller_tests.rs)."""
    r = paper[(law, case)]
    ref = np.asarray(today[r["run"]])
    bound = 0.05 if law == "42" else 0.015
    np.testing.assert_allclose(loops.rmse(r), ref, rtol=bound)


def urdf_limits(path, joints=None):
    """(effort, lower, upper) per moving joint of a URDF (only those named in `joints`, the
    packer's --joints, if given), read here with ElementTree (not through the project's
    reader)."""
    out = []
    for joint in ET.parse(path).getroot().iter("joint"):
        if joints is not None and joint.get("name") not in joints:
            continue
        if joint.get("type") in ("revolute", "prismatic", "continuous"):
            limit = joint.find("limit")
            out.append((float(limit.get("effort")), float(limit.get("lower")),
                        float(limit.get("upper"))))
    return out


@pytest.mark.slow
@pytest.mark.parametrize("name", list(loops.ROBOTS))
def test_default_pair_converges_within_its_limits(spatial, name):
    """Issue 22, item 5: every parameter at its default (the plant's KT change aside), the
    true arm 20 % off in phi_k and 50 % off in phi_d: at the end of the default experiment
    the tracking error is below 1 % of the circle's radius; |u| stays inside u_max, which is
    the URDF's effort over K = 1; the joints stay inside the URDF's limits; the reference
    is a circle of that radius centred on the true arm's start position; both FMUs have the
    same default experiment and its step passes the step-size check."""
    r = spatial[name]
    robot = loops.ROBOTS[name]
    radius = r["circle_radius"]
    assert radius > 0.0
    assert np.linalg.norm(r["e"][-1]) < 0.01 * radius, (np.linalg.norm(r["e"][-1]), radius)
    assert r["t"][-1] == pytest.approx(r["experiment"][1])
    assert r["plant_experiment"] == r["experiment"]
    assert r["h"] <= r["step_bound"]
    joints = loops_option(robot, "--joints")
    joints = joints.split(",") if joints else None
    limits = urdf_limits(robot.urdf, joints)
    np.testing.assert_array_equal(r["u_max"], [effort for effort, _, _ in limits])
    assert (np.abs(r["u"]) <= r["u_max"]).all()
    lower = np.array([lo for _, lo, _ in urdf_limits(robot.plant_urdf, joints)])
    upper = np.array([hi for _, _, hi in urdf_limits(robot.plant_urdf, joints)])
    assert (r["theta"] > lower).all() and (r["theta"] < upper).all()
    # xd = x - e is on the circle of that radius about x(0), once the smooth start is over.
    late = r["t"] > 1.0 + 1e-9
    distance = np.linalg.norm(r["xd"][late] - r["x"][0], axis=1)
    np.testing.assert_allclose(distance, radius, rtol=1e-9)


@pytest.mark.slow
def test_docs_table_is_current(today, paper, spatial):
    """docs/robot-loops.md holds the table that scripts/robot-loops writes from these runs,
    to its printed digits (the runs are deterministic)."""
    text = (REPO / "docs" / "robot-loops.md").read_text()
    table = loops.table(list(paper.values()), list(spatial.values()), today)
    assert table in text, "docs/robot-loops.md is out of date: run scripts/robot-loops"


# ---------------------------------------------------------------------------------------
# issue 22, item 5: "every real arm the packer accepts in its tests"
# ---------------------------------------------------------------------------------------

# Pendulum's URDF gives each joint <dynamics damping="0.05">, viscous friction the plant
# applies; the generated law adapts it as a dynamic parameter (d theta_dot_r in Yd,
# docs/robot-controller.md, "Joint friction"). Without that term the small default Kr of
# so light an arm (0.046 on joint 2) left a steady error of 4.7 % of the radius
# (docs/robot-loops.md, "Real arms"). Both runs must converge: with the URDF's friction,
# and with the plant's damping set to 0 (the controller's d_hat then starts wrong).
REAL_RUNS = {"KR16": ("KR16", {}), "Pendulum, no friction": ("Pendulum", "no friction"),
             "Pendulum": ("Pendulum", {})}


@pytest.fixture(scope="module")
def real(tmp_path_factory):
    arms = loops.real_arms()
    out = {}
    for label, (name, plant_sv) in REAL_RUNS.items():
        robot = arms[name]
        if plant_sv == "no friction":
            plant_sv = {f"damping[{i + 1}]": 0.0 for i in range(robot.n)}
        out[label] = loops.default_run(name, tmp_path_factory.mktemp(name), robot, plant_sv)
    return out


def check_real_arm(r):
    radius = r["circle_radius"]
    assert radius > 0.0
    assert r["t"][-1] == pytest.approx(r["experiment"][1])
    assert np.isfinite(r["u"]).all()
    # u_max 0: the URDF gives effort="0", read as no limit (the packer says so)
    limited = r["u_max"] > 0
    assert (np.abs(r["u"][:, limited]) <= r["u_max"][limited]).all()
    assert np.linalg.norm(r["e"][-1]) < 0.01 * radius, (np.linalg.norm(r["e"][-1]), radius)


@pytest.mark.slow
@pytest.mark.parametrize("label", ["KR16", "Pendulum, no friction"])
def test_real_arm_default_pair_converges(real, label):
    """The arms that tests/python/test_real_robots.py packs beyond UR5 and Panda3 (KUKA KR 16
    of rtb-data, the double pendulum of example-robot-data): the controller from the URDF
    as shipped, the plant from a copy perturbed as scripts/true-arms perturbs (offsets but
    the first / 1.2, masses and inertias / 1.5), KT 1 -> 1.6 -> 2.5, every other parameter
    at its default, over the default experiment: within 1 % of the radius at the end. The
    pendulum with its URDF's joint friction (issue 22's last gap) and without it."""
    check_real_arm(real[label])


@pytest.mark.slow
def test_pendulum_with_its_urdf_friction_converges(real):
    """The pendulum's controller adapts the URDF's joint friction (phi_d_hat_damping, started
    at the URDF's 0.05) and converges within 1 % of the radius; the estimate moves (it is
    adapted) and stays finite."""
    r = real["Pendulum"]
    check_real_arm(r)
    assert r["friction_start"] == [0.05, 0.05]
    assert np.isfinite(r["friction_end"]).all() and r["friction_end"] != r["friction_start"]
