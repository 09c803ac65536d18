"""The closed loops of the robots in robots/robots.txt through fmpy, each robot's generated
controller and plant FMUs (python/ajfmu/robot_loops.py has the cases; scripts/robot-loops
writes their table and figure into docs/robot-loops.md):

- the paper's planar 2R through the general controller and plant: the paper's cases, RMSE
  against today's Table 1 of the paper FMUs (docs/results/table1.json);
- the PUMA 560's first three joints, nominal description 20 % off in phi_k and 50 % off in
  phi_d, gravity, a circle in a tilted plane, an actuator gain change: converges;
- the SCARA, the same margins, friction and gravity on the quill: converges.
"""

import numpy as np
import pytest

from ajfmu import robot_loops as loops
from conftest import REPO

pytestmark = pytest.mark.slow  # the closed loops of every robot (module fixtures, minutes)


@pytest.fixture(scope="module")
def today():
    return loops.today_table1(REPO / "docs" / "results" / "table1.json")


@pytest.fixture(scope="module")
def spatial():
    return {r["name"]: r for r in loops.spatial_runs()}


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


@pytest.mark.parametrize("name", ["Puma3", "Scara3"])
def test_spatial_arms_converge(spatial, name):
    """From |e(0)| = the circle's radius (the arm starts at the centre) the error falls: the
    RMSE over the last 5 s is below a tenth of |e(0)| and below the RMSE over 5-10 s (the
    loop has absorbed the KT change at 5 s and keeps absorbing the one at 13 s)."""
    r = spatial[name]
    e0 = np.linalg.norm(r["e"][0])
    assert e0 > 0.03  # it starts off the circle (at its centre)
    late = np.linalg.norm(loops.rmse(r, 15, 20))
    assert late < 0.1 * e0, (late, e0)
    assert late < np.linalg.norm(loops.rmse(r, 5, 10))
    assert np.linalg.norm(r["e"][-1]) < 0.1 * e0


def test_puma_circle_is_in_a_tilted_plane(spatial):
    """The PUMA's reference spans z: the plane is tilted (30 deg about x)."""
    xd = spatial["Puma3"]["xd"]
    assert np.ptp(xd[:, 2]) > 0.04 and np.ptp(xd[:, 1]) > 0.08


def test_docs_table_is_current(today, paper, spatial):
    """docs/robot-loops.md holds the table that scripts/robot-loops writes from these runs,
    to its printed digits (the runs are deterministic)."""
    text = (REPO / "docs" / "robot-loops.md").read_text()
    table = loops.table(list(paper.values()), [spatial["Puma3"], spatial["Scara3"]], today)
    assert table in text, "docs/robot-loops.md is out of date: run scripts/robot-loops"
