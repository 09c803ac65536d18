"""The start-pose rule of the robots' robustness study (ajfmu.pose_rule, issue 18 item 4)
against closed forms: the planar 2R arm's annulus (a circle of radius r centred at
distance d from the base is followed iff |l1 - l2| + m_in <= d - r and
d + r <= l1 + l2 - m_out, the margins where σmin/σmax of the 2R Jacobian falls to the
rule's bound) and the SCARA's quill stroke (a vertical circle of radius r from quill
position q3 stays in the stroke [lo, hi] iff lo + r <= q3 <= hi - r); and the study's grid
(every pose it keeps passes the rule; the rule leaves some out)."""

import math

import numpy as np
import pytest

from ajfmu import pose_rule, robots, robustness

# The paper's arm (Sec. 4.1; robots/planar_2r_paper.urdf): l1, l2, the tool lo at θo to
# link 2: the tip is l1 e(θ1) + l2e e(θ1 + θ2 + β), l2e = |(l2 + lo cos θo, lo sin θo)|.
L1, L2, LO, THO = 0.31, 0.35, 0.10, math.pi / 4
L2E = math.hypot(L2 + LO * math.cos(THO), LO * math.sin(THO))
BETA = math.atan2(LO * math.sin(THO), L2 + LO * math.cos(THO))


def ratio_2r(psi):
    """σmin/σmax of the 2R Jacobian at elbow angle ψ = θ2 + β (θ1 = 0: the singular
    values do not depend on θ1)."""
    j = np.array([[-L2E * math.sin(psi), -L2E * math.sin(psi)],
                  [L1 + L2E * math.cos(psi), L2E * math.cos(psi)]])
    sv = np.linalg.svd(j, compute_uv=False)
    return sv.min() / sv.max()


def reach(psi):
    return math.sqrt(L1 ** 2 + L2E ** 2 + 2 * L1 * L2E * math.cos(psi))


def annulus():
    """(R_in, R_out): the reaches between which σmin/σmax >= the rule's bound, from the
    closed form (bisection on ψ in [0, π], where the reach falls monotonically)."""
    psi = np.linspace(0, math.pi, 20001)
    ok = np.array([ratio_2r(p) >= pose_rule.SINGULAR_RATIO for p in psi])
    idx = np.flatnonzero(ok)
    assert np.all(np.diff(idx) == 1), "σ ratio >= bound on one interval of ψ"

    def above(p):
        return ratio_2r(p) >= pose_rule.SINGULAR_RATIO

    def edge(lo, hi):  # lo and hi on opposite sides of the bound
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            if above(mid) == above(lo):
                lo = mid
            else:
                hi = mid
        return 0.5 * (lo + hi)

    psi_out = edge(psi[idx[0] - 1], psi[idx[0]])
    psi_in = edge(psi[idx[-1]], psi[idx[-1] + 1])
    return reach(psi_in), reach(psi_out)


def test_planar_2r_rule_agrees_with_the_annulus():
    """On circles of radius r centred at distance d (both elbow branches, start θ1 = 0.3),
    the rule keeps exactly those with R_in <= d - r and d + r <= R_out (cases within 2 mm
    of an edge left out: the rule samples the disc); with m_in = R_in - |l1 - l2| > 0 and
    m_out = l1 + l2 - R_out > 0 the margins."""
    robot = robots.ROBOTS["Planar2R"]
    kin = pose_rule.NominalKinematics(robot)
    r_in, r_out = annulus()
    assert abs(L1 - L2E) < r_in < r_out < L1 + L2E
    verdicts = {True: 0, False: 0}
    for d in np.linspace(0.14, 0.72, 11):
        for r in (0.02, 0.06, 0.12):
            slack = min(d - r - r_in, r_out - d - r)
            if abs(d - r - r_in) < 2e-3 or abs(r_out - d - r) < 2e-3:
                continue
            psi0 = math.acos((d ** 2 - L1 ** 2 - L2E ** 2) / (2 * L1 * L2E))
            for elbow in (1, -1):
                q0 = np.array([0.3, elbow * psi0 - BETA])
                if abs(q0[1]) > 3.1:  # outside the URDF's joint range: not this test's case
                    continue
                x0, _ = kin(q0)
                assert abs(np.linalg.norm(x0) - d) < 1e-12
                v = pose_rule.check(kin, q0, r, [1.0, 0.0], [0.0, 1.0])
                assert v.kept == (slack > 0), (d, r, elbow, slack, v)
                # a circle left out is left out for the singular edge, whatever else
                assert v.kept or v.breaks or v.min_ratio < pose_rule.SINGULAR_RATIO, v
                verdicts[v.kept] += 1
    assert verdicts[True] >= 10 and verdicts[False] >= 10, verdicts


def test_scara_quill_rule_agrees_with_the_stroke():
    """Scara3's controller circle is vertical (circle_axis_a = z): from a well-conditioned
    (θ1, θ2) the rule keeps a quill start q3 iff lo + r <= q3 <= hi - r, and names the
    quill when it does not."""
    robot = robots.ROBOTS["Scara3"]
    kin = pose_rule.NominalKinematics(robot)
    radius, a, b = pose_rule.controller_circle(robot.controller_fmu)
    assert np.allclose(np.abs(a), [0, 0, 1])
    lo, hi = kin.lower[2], kin.upper[2]
    for q3 in np.linspace(lo + 0.005, hi - 0.005, 9):
        if min(abs(q3 - lo - radius), abs(hi - radius - q3)) < 2e-3:
            continue
        v = pose_rule.check(kin, [0.2, 1.4, q3], radius, a, b)
        inside = lo + radius <= q3 <= hi - radius
        assert v.kept == inside, (q3, v)
        assert v.reason == ("" if inside else pose_rule.LIMIT)
        assert v.limit_joints == (() if inside else ("quill",))


def test_study_grid_keeps_only_poses_the_rule_passes():
    """The robots' study grid (robustness.arm_poses) for the 2-joint arm: every pose kept
    passes the rule on the nominal arm (its start included), every pose left out fails it
    for a stated reason, and the rule leaves out some (Planar2R's annulus: starts within
    one circle radius of its edges)."""
    verdicts = robustness.arm_pose_verdicts("Planar2R")
    kept = robustness.arm_poses("Planar2R")
    assert len(verdicts) == robustness.ARM_POINTS[2] ** 2
    assert 0 < len(kept) < len(verdicts)
    for k, q, x, v, _ in verdicts:
        assert v.kept == (v.reason == "")
        assert v.reason in ("",) + pose_rule.REASONS
        if v.kept:
            assert v.min_ratio >= pose_rule.SINGULAR_RATIO and v.start_ratio >= v.min_ratio
            assert v.points == pose_rule.ANGLES * pose_rule.LEVELS
    assert [k for k, *_ in kept] == [k for k, q, x, v, _ in verdicts if v.kept]


def test_scaled_arm_is_the_2r_closed_form_with_scaled_links():
    """The arms of the three-arm rule (offsets x (1 -/+ U)): Planar2R scaled by s is the
    2R arm with links s l1 and s l2e (tip and Jacobian), and the three-arm grid is the part
    of the nominal grid that both scaled arms pass."""
    robot = robots.ROBOTS["Planar2R"]
    for s in (0.7, 1.3):
        kin = pose_rule.NominalKinematics(robot, scale=s)
        for q in ([0.3, 1.0], [-2.0, -0.4], [1.1, 2.9]):
            t1, t12 = q[0], q[0] + q[1] + BETA
            x = s * np.array([L1 * math.cos(t1) + L2E * math.cos(t12),
                              L1 * math.sin(t1) + L2E * math.sin(t12)])
            j = s * np.array([[-L1 * math.sin(t1) - L2E * math.sin(t12), -L2E * math.sin(t12)],
                              [L1 * math.cos(t1) + L2E * math.cos(t12), L2E * math.cos(t12)]])
            xk, jk = kin(np.array(q))
            assert np.allclose(xk, x, atol=1e-12) and np.allclose(jk, j, atol=1e-12)
    nominal = robustness.arm_poses("Planar2R")
    scaled = robustness.arm_pose_scaled_verdicts("Planar2R")
    saved = robustness.ARM_POSE_RULE["rule"]
    robustness.ARM_POSE_RULE["rule"] = "three-arms"
    try:
        three = robustness.arm_poses("Planar2R")
        assert robustness.arms_dir().name.endswith("-three-arms")
    finally:
        robustness.ARM_POSE_RULE["rule"] = saved
    assert three == [p for p in nominal if all(v.kept for v in scaled[p[0]])]
    assert 0 < len(three) < len(nominal)


@pytest.mark.parametrize("bad", ["--base", "--tip-offset"])
def test_rule_refuses_a_sub_chain_it_does_not_model(bad):
    robot = robots.ROBOTS["Planar2R"]
    odd = robots.Robot(robot.name, robot.urdf, robot.tip, robot.task, robot.plant_urdf,
                       (bad, "x"))
    with pytest.raises(ValueError, match=bad):
        pose_rule.NominalKinematics(odd)
