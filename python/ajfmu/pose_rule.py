"""The start-pose rule of the robots' robustness study (issue 18, item 4): which start
poses ask the controller for a task the arm can do.

The generated controller's built-in reference is a circle centred on the start position
x(0) (`circle_center_source = start`, issue 22), xd = c + r (sin ψ a + cos ψ b), entered
from x(0) either by a jump (blend_time = 0) or by the smooth start's blend
x(0) + σ(t) (xd(t) - x(0)) with σ rising monotonically from 0 to 1 (src/trajectory.rs
TaskSmoothStart): every point the reference visits lies in the disc
D = {c + ρ (sin ψ a + cos ψ b) : 0 ≤ ρ ≤ r}. A start pose θ(0) is in the study's grid only
if the nominal arm (the controller's URDF: the model a user has before any run) can
follow the whole disc:

1. reachable: inverse kinematics continued from θ(0) along ANGLES rays of D, at LEVELS
   radii ρ = r k / LEVELS each (Newton on x(θ) = target from the previous radius'
   solution), converges to |x(θ) - target| ≤ IK_TOL at every point (it breaks down
   where the disc reaches a singular set: the workspace's boundary, where the disc leaves
   the workspace, or a singular surface inside it, where the path would fold);
2. away from singularities: σmin(J(θ)) ≥ SINGULAR_RATIO σmax(J(θ)) at every point of
   that path (the bound the study applied to the start pose alone before);
3. within the URDF's joint limits at every point of that path.

Along a ray the path is the lift of the ray through x(θ) from θ(0); while J stays
invertible (rule 2) that lift is unique, so the rule sees the joint path the arm has to
take, not some other inverse-kinematics branch. The rule reads only the nominal URDF and
the controller's circle (circle_radius, circle_axis_a, circle_axis_b of its model
description); it is decided before any simulation and never looks at a run.

For a planar 2R arm (links l1, l2) and a circle of radius r centred at distance d from the
base, rules 1-2 reduce to |l1 - l2| + m_in ≤ d - r and d + r ≤ l1 + l2 - m_out, the
margins m_in, m_out being where σmin/σmax of the 2R Jacobian falls to SINGULAR_RATIO
(tests/python/test_pose_rule.py checks the rule against that closed form).
"""

import dataclasses
import math

import numpy as np

SINGULAR_RATIO = 0.1  # σmin(J) ≥ 0.1 σmax(J) along the whole disc
ANGLES = 180  # rays of the disc (every 2°; 2.8 mm apart on a circle of 0.08 m)
LEVELS = 4  # radii per ray (0.02 m apart for r = 0.08 m)
IK_TOL = 1e-10  # m
IK_ITERATIONS = 30
IK_MAX_STEP = 0.3  # rad or m per Newton step: no jump to another branch


# The reasons a pose is left out, in the order the verdict names the first that applies.
START = "start near a singularity"  # σmin/σmax < SINGULAR_RATIO at θ(0) itself
BREAKS = "disc reaches a singular set"  # the inverse kinematics along a ray breaks down
LIMIT = "joint limit"  # the path leaves a joint's URDF range
NEAR = "disc near a singularity"  # σmin/σmax < SINGULAR_RATIO somewhere on the path
REASONS = (START, BREAKS, LIMIT, NEAR)


@dataclasses.dataclass
class Verdict:
    """The rule's verdict on one start pose."""
    kept: bool
    reason: str  # "" when kept, else the first of REASONS that applies
    start_ratio: float  # σmin/σmax of J at θ(0)
    min_ratio: float  # the smallest σmin/σmax of J along the path solved
    breaks: bool  # Newton failed on some ray: the disc reaches a singular set
    limit_joints: tuple  # the joints whose URDF range the path leaves
    points: int  # disc points solved


class NominalKinematics:
    """x(θ) and J(θ) of a robot's chain (the packer's sub-chain of robots.txt) from Pinocchio:
    task rows of the tip frame's position and of its LOCAL_WORLD_ALIGNED Jacobian."""

    def __init__(self, robot, urdf=None, scale=1.0):
        """`scale`: every joint's and the tip frame's offset (the translations of their
        placements) times `scale`, the arms 1 - U and 1 + U of the packer's default-circle
        rule (docs/robot-controller.md, "default circle"), up to the constant parts the
        packer's ϕk leaves out."""
        from ajfmu import robots
        for flag in ("--base", "--tip-offset"):
            if flag in robot.options:
                raise ValueError(f"{robot.name}: the pose rule does not model the packer "
                                 f"option {flag}")
        self.model, self.data, self.frame = robots.pinocchio_model(robot, urdf or robot.urdf)
        if scale != 1.0:
            for i in range(1, self.model.njoints):
                self.model.jointPlacements[i].translation = (
                    self.model.jointPlacements[i].translation * scale)
            for f in self.model.frames:
                f.placement.translation = f.placement.translation * scale
            self.data = self.model.createData()
        if self.model.nq != robot.n or len(robot.task) != robot.n:
            raise ValueError(f"{robot.name}: the pose rule needs n = m joint coordinates "
                             f"(nq = {self.model.nq}, task {robot.task})")
        self.rows = ["xyz".index(c) for c in robot.task]
        self.lower = np.array(self.model.lowerPositionLimit)
        self.upper = np.array(self.model.upperPositionLimit)
        self.joint_names = [self.model.names[j] for j in range(1, self.model.njoints)]

    def __call__(self, q):
        import pinocchio as pin
        j = pin.computeFrameJacobian(self.model, self.data, q, self.frame,
                                     pin.LOCAL_WORLD_ALIGNED)
        return self.data.oMf[self.frame].translation[self.rows].copy(), j[self.rows]


def check(kin, q0, radius, axis_a, axis_b, angles=ANGLES, levels=LEVELS):
    """The rule (module doc) on start pose q0 for the circle (radius, axis_a, axis_b)
    centred on the nominal arm's x(q0). Newton runs on every ray at once, radius by
    radius (a ray whose Newton does not converge stops there)."""
    q0 = np.asarray(q0, dtype=float)
    a, b = np.asarray(axis_a, dtype=float), np.asarray(axis_b, dtype=float)
    c, j0 = kin(q0)
    psi = 2 * np.pi * np.arange(angles) / angles
    directions = np.outer(np.sin(psi), a) + np.outer(np.cos(psi), b)
    q = np.tile(q0, (angles, 1))
    alive = np.ones(angles, dtype=bool)
    min_ratio = ratio(j0[None])[0]
    limits = set()
    points = 0
    n = len(q0)
    for level in range(1, levels + 1):
        target = c + radius * level / levels * directions
        todo = alive.copy()
        jac = np.zeros((angles, n, n))
        for _ in range(IK_ITERATIONS):
            idx = np.flatnonzero(todo)
            if not len(idx):
                break
            x = np.empty((len(idx), n))
            for row, i in enumerate(idx):
                x[row], jac[i] = kin(q[i])
            e = target[idx] - x
            done = np.linalg.norm(e, axis=1) <= IK_TOL
            todo[idx[done]] = False
            rest, e = idx[~done], e[~done]
            if not len(rest):
                break
            try:
                dq = np.linalg.solve(jac[rest], e[..., None])[..., 0]
            except np.linalg.LinAlgError:  # a singular J: those rays stop here
                ok = np.abs(np.linalg.det(jac[rest])) > 0
                todo[rest[~ok]] = False
                alive[rest[~ok]] = False
                rest, e = rest[ok], e[ok]
                dq = np.linalg.solve(jac[rest], e[..., None])[..., 0]
            big = np.max(np.abs(dq), axis=1, keepdims=True)
            q[rest] += dq * np.minimum(1.0, IK_MAX_STEP / np.maximum(big, 1e-300))
        alive &= ~todo  # not converged within IK_ITERATIONS: unreachable from this ray
        idx = np.flatnonzero(alive)
        points += len(idx)
        if len(idx):
            min_ratio = min(min_ratio, ratio(jac[idx]).min())
            out = (q[idx] < kin.lower) | (q[idx] > kin.upper)
            limits.update(kin.joint_names[i] for i in np.flatnonzero(out.any(axis=0)))
    start_ratio = float(ratio(j0[None])[0])
    breaks = not alive.all()
    reason = next((r for r, bad in ((START, start_ratio < SINGULAR_RATIO),
                                    (BREAKS, breaks), (LIMIT, bool(limits)),
                                    (NEAR, min_ratio < SINGULAR_RATIO)) if bad), "")
    return Verdict(not reason, reason, start_ratio, float(min_ratio), breaks,
                   tuple(sorted(limits)), points)


def ratio(j):
    """σmin/σmax of each matrix of a stack."""
    sv = np.linalg.svd(j, compute_uv=False)
    return sv.min(axis=-1) / sv.max(axis=-1)


def controller_circle(controller_fmu):
    """(radius, axis_a, axis_b) of a generated controller's built-in reference: the start
    values of its model description."""
    from ajfmu.cosim import load_fmu
    starts = {v.name: float(v.start) for v in load_fmu(controller_fmu)[1].modelVariables
              if v.start is not None and v.type == "Real"}

    def vec(name):
        out, i = [], 1
        while f"{name}[{i}]" in starts:
            out.append(starts[f"{name}[{i}]"])
            i += 1
        return np.array(out)

    return starts["circle_radius"], vec("circle_axis_a"), vec("circle_axis_b")
