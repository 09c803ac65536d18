"""The robustness study for every arm (issue 18, item 4) on small grids: its pose grids
against Pinocchio, its runs through the real sweep (ajfmu.sweep on Dask over ajfmu-run)
against one runner process, its metrics against the fmpy driver, and the module
structure (no import cycle between the study and its helpers)."""

import math
import subprocess
import sys

import numpy as np
import pytest

from ajfmu import robot_loops, robots, robustness, study_runs
from conftest import REPO


@pytest.mark.slow  # the pose rule on every robot's candidate grid: about 45 s
@pytest.mark.parametrize("name", sorted(robustness.study_robots()))
def test_arm_poses_are_in_range_and_away_from_singularities(name):
    """Every pose kept lies within the true arm's URDF limits, its x(0) is the true tip
    position (Pinocchio), and, where the plant is the nominal arm, σmin(J) >= the pose
    rule's ratio σmax(J) at the start for Pinocchio's Jacobian; the rule keeps some poses
    of every arm and leaves some out (tests/python/test_pose_rule.py checks the rule
    itself against closed forms)."""
    import pinocchio as pin

    from ajfmu import pose_rule

    robot = robots.ROBOTS[name]
    model = pin.buildModelFromUrdf(str(robot.plant_urdf))
    opts = list(robot.options)
    if "--joints" in opts:  # a sub-chain (UR5, Panda3): the other joints locked at 0
        assert "--lock" not in opts  # robots.txt locks at 0 only; else pass the values here
        keep = opts[opts.index("--joints") + 1].split(",")
        lock = [model.getJointId(n) for n in model.names[1:] if n not in keep]
        model = pin.buildReducedModel(model, lock, pin.neutral(model))
    data = model.createData()
    frame = model.getFrameId(robot.tip)
    m = len(robot.task)
    poses = robustness.arm_poses(name)
    total = robustness.ARM_POINTS[robot.n] ** robot.n
    assert 0 < len(poses) < total
    for _, q, x in poses:
        q = np.array(q)
        assert np.all(q >= model.lowerPositionLimit) and np.all(q <= model.upperPositionLimit)
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        j = pin.computeFrameJacobian(model, data, q, frame, pin.LOCAL_WORLD_ALIGNED)[:m]
        sv = np.linalg.svd(j, compute_uv=False)
        if robot.plant_urdf == robot.urdf:  # the rule judges the nominal arm
            assert sv.min() >= pose_rule.SINGULAR_RATIO * sv.max() * (1 - 1e-9)
        assert np.allclose(x, data.oMf[frame].translation[:m], atol=1e-12)


def test_arm_box_contains_the_true_offsets():
    """The robust setting's ϕ̂k box (rule: ϕ̂k(0) ± 50 %) contains the true arm's offsets
    (chain-eval's phi_k of the plant URDF, in the controller's order)."""
    for name, robot in robustness.study_robots().items():
        box = robustness.arm_box(robot.controller_fmu)
        true = robustness.chain_eval(robot.plant_urdf, robot.tip, robot.task,
                                     [[0.0] * robot.n], robot.options)["phi_k"]
        assert len(true) == len(box) // 2
        for i, v in enumerate(true, start=1):
            assert box[f"phi_k_min[{i}]"] <= v <= box[f"phi_k_max[{i}]"], (name, i, v, box)


@pytest.mark.slow
def test_arm_runs_through_the_sweep_equal_one_runner_and_fmpy(tmp_path):
    """Two Puma3 runs of the study (one pose, default and robust), 20 s: the rows of the
    Dask sweep equal those of one runner process (except wall time); the default run's
    |e(T)|, RMSE of the last quarter and peak |u| equal robots.simulate's (fmpy) to
    1e-12; the report section renders them."""
    robot = robots.ROBOTS["Puma3"]
    runs = robustness.arm_runs("Puma3")[:2]
    assert [r.id.split("|")[2] for r in runs] == ["default", "robust"]
    swept = study_runs.run_study(runs, robot.controller_fmu, robot.plant_fmu,
                                 tmp_path / "sweep", jobs=2, use_sweep=True)
    direct = study_runs.run_study(runs, robot.controller_fmu, robot.plant_fmu,
                                  tmp_path / "direct", use_sweep=False)
    for r in runs:
        a, b = swept[r.id], direct[r.id]
        assert a.keys() == b.keys()
        for k in a:
            same = (a[k] == b[k]) or (isinstance(a[k], float) and math.isnan(a[k])
                                      and math.isnan(b[k]))
            assert same, (r.id, k, a[k], b[k])
    # fmpy against the first default run the runner saw converge (issue 22's defaults make
    # some grid poses diverge: the study's content, not this comparison's)
    r = next(r for r in robustness.arm_runs("Puma3")[::2]
             if study_runs.run_study([r], robot.controller_fmu, robot.plant_fmu,
                                     tmp_path / r.id.replace("|", "_"),
                                     use_sweep=False)[r.id]["outcome"] != "diverged")
    fm = robot_loops.run("Puma3", r.controller, r.plant, h=r.h, t_end=r.t_end)
    s = study_runs.run_study([r], robot.controller_fmu, robot.plant_fmu,
                             tmp_path / "fmpy-case", use_sweep=False)[r.id]
    e = fm["e"]
    late = fm["t"] >= 0.75 * r.t_end - 1e-9
    assert s["outcome"] != "diverged"
    assert abs(s["err_final_m"] - np.linalg.norm(e[-1])) <= 1e-12 * np.linalg.norm(e[-1])
    rl = math.sqrt(np.mean(np.sum(e[late] ** 2, axis=1)))
    assert abs(s["rmse_late_m"] - rl) <= 1e-12 * rl, (s["rmse_late_m"], rl)
    peak = float(np.max(np.abs(fm["u"])))
    assert abs(s["peak_u_A"] - peak) <= 1e-12 * peak
    # the report's section from these rows
    rows = []
    for r in runs:
        s = dict(direct[r.id], h=r.h,
                 x0=" ".join(repr(v) for k, v in r.controller.items()
                             if k.startswith("circle_center[")),
                 theta0=" ".join(repr(v) for k, v in r.plant.items()
                                 if k.startswith("theta0[")))
        rows.append(s)
    path = tmp_path / "arms.csv"
    study_runs.write_summaries(rows, path)
    saved = robustness.FIG
    robustness.FIG = tmp_path
    try:
        text = robustness.arms_section(path)
    finally:
        robustness.FIG = saved
    assert "| Puma3 | default | 1 | 1 |" in text and "| Puma3 | robust | 1 | 1 |" in text
    assert (tmp_path / "arm_outcome_maps.png").is_file()


def test_no_import_cycle_between_the_study_and_its_helpers():
    """step_modes and online_twin take the shared settings from ajfmu.robust_settings, not
    from ajfmu.robustness; gamma_k_probe is a command over robustness, which never imports
    it back."""
    code = ("import sys; import ajfmu.step_modes, ajfmu.online_twin, ajfmu.robust_settings; "
            "assert 'ajfmu.robustness' not in sys.modules, sorted(sys.modules)")
    p = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True,
                       text=True, env={"PYTHONPATH": str(REPO / "python")})
    assert p.returncode == 0, p.stderr
    assert "gamma_k_probe import" not in (REPO / "python" / "ajfmu" / "robustness.py").read_text()
    assert "import gamma_k_probe" not in (REPO / "python" / "ajfmu" / "robustness.py").read_text()
    src = (REPO / "python" / "ajfmu" / "step_modes.py").read_text()
    assert "from ajfmu import robustness" not in src


def test_generated_controller_has_the_remedies_off_by_default_and_refuses_bad_ones(tmp_path):
    """Puma3Controller.fmu (the generated family, src/models/robot_controller.rs): both
    remedies start at 0 (off) in its model description; a negative value is refused at
    fmi2ExitInitializationMode with an error naming the parameter; through the runner, one
    second from a start pose with the remedies on differs from the same with them off
    (they reach the generated law) and neither diverges."""
    from fmpy import read_model_description
    from fmpy.fmi1 import FMICallException
    from fmu_helpers import Recorder, open_fmu

    robot = robots.ROBOTS["Puma3"]
    starts = {v.name: v.start for v in read_model_description(robot.controller_fmu).modelVariables}
    assert float(starts["det_J_hat_min"]) == 0.0 and float(starts["kinematic_normalisation"]) == 0.0
    for name in ("det_J_hat_min", "kinematic_normalisation"):
        log = Recorder()
        c, _ = open_fmu(robot.controller_fmu, "controller", {name: -1.0}, log)
        with pytest.raises(FMICallException):
            c.exitInitializationMode()
        errors = "\n".join(m for s, cat, m in log.messages if cat == "logStatusError")
        assert name in errors and ">= 0" in errors, errors
        c.freeInstance()
    k, q, x = robustness.first_arm_pose("Puma3")
    plant = dict(zip(robots.vector_names("theta0", 3), q))
    on = {"det_J_hat_min": 1e-3, "kinematic_normalisation": 0.5}
    runs = [study_runs.Run("off", 1e-3, 1.0, {}, plant), study_runs.Run("on", 1e-3, 1.0, on, plant)]
    res = study_runs.run_study(runs, robot.controller_fmu, robot.plant_fmu,
                               tmp_path, use_sweep=False)
    assert res["off"]["outcome"] != "diverged" and res["on"]["outcome"] != "diverged"
    assert res["on"]["rmse_x1_m"] != res["off"]["rmse_x1_m"]


def test_the_default_step_setting_takes_its_gain_from_the_robust_rule():
    """robust_gk_norm_h0.1ms (docs/robustness.md, "One remedy, by the same rule"): the
    same rule as the robust setting's n (robust_settings.robust_n at 1 ms), applied at the
    paper controller's default step 0.1 ms; every other start value as robust_gk_norm."""
    from ajfmu import remedy_study
    from ajfmu import robust_settings as rs
    for case in (1, 2):
        assert remedy_study.gain_n(case, rs.H_ROBUST) == rs.robust_n(case)
        n = remedy_study.gain_n(case, 1e-4)
        kt = rs.KT_MAX[case]
        assert rs.step_bound([3.5 * n] * 2, kt) >= rs.MARGIN * 1e-4
        assert rs.step_bound([3.5 * (n + 1)] * 2, kt) < rs.MARGIN * 1e-4
        for law in ("22", "42"):
            base = remedy_study.runs_of("robust_gk_norm", [case], (law,))
            fast = remedy_study.runs_of("robust_gk_norm_h0.1ms", [case], (law,))
            assert len(fast) == len(base) == 400
            assert {r.h for r in fast} == {1e-4} and {r.h for r in base} == {rs.H_ROBUST}
            gain = ({"Kr[1]": 3.5 * n, "Kr[2]": 3.5 * n} if law == "42"
                    else {"phi_a_hat0[1]": 1.0 - n, "phi_a_hat0[2]": 1.0 - n})
            for b, f in zip(base, fast):
                assert f.controller == {**b.controller, **gain}
                assert f.plant == b.plant
