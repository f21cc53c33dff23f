"""Where the arm stands for the offset trammel: the base ball beside the roll axis, in the ball circle's plane.

The offset trammel (:func:`ballbar_lab.procedures.wrist.offset_procedure`) does not carry the
base ball by hand; the arm moves so that the centred base ball lies a distance D from the roll
axis at the axial place of the ball's circle. The shoulder/elbow pair does that on a wrist whose
roll axis is across the pair (the paper's arm, irb140, kr_class); where the roll axis is parallel
to the pair (the UR wrist) the pair only moves the axis sideways and the base joint joins it.
Poses outside the joint limits are not used.
"""

from __future__ import annotations

import numpy as np

from ..errors import PlanError
from ..model.robot import RobotModel
from ..model.wrist_geometry import circle_joints
from .trammel import _frame3

__all__ = ["offset_pose"]


def offset_pose(model: RobotModel, q_ref: np.ndarray, base_ball_mm: np.ndarray, distance_mm: float,
                 axial_mm: float) -> np.ndarray:
    """W, U (others as ``q_ref``) putting the base ball in frame 3 at axial ``axial_mm``, radius D.

    The pose of the offset trammel (:func:`ballbar_lab.procedures.wrist.offset_procedure`). Where the
    roll axis is parallel to the shoulder/elbow pair (the UR wrist) those two only move the axis
    sideways, never along itself; the base joint then joins them: turning the arm about the base
    axis slides the fixed base ball along the roll axis.
    """
    pair = circle_joints(model)
    for joints, starts in ((pair, _PAIR_STARTS),
                           ((model.role("base"), *pair), [(b, *p) for b in (0.0, 20.0, -20.0, 40.0, -40.0)
                                                          for p in _PAIR_STARTS])):
        q = _solve_offset_pose(model, q_ref, [model.joint_index(j) for j in joints], starts, base_ball_mm,
                               distance_mm, axial_mm)
        if q is not None:
            return q
    raise PlanError(f"no {' / '.join((model.role('base'), *pair))} pose puts the base ball {distance_mm:.1f} mm "
                    f"beside the {model.role('wrist_roll')} axis in the ball circle's plane within the joint limits: "
                    "the offset trammel does not fit this arm's reach")


_PAIR_STARTS = ((0.0, 0.0), (20.0, -20.0), (-20.0, 20.0), (30.0, 30.0), (-30.0, -30.0))


def _solve_offset_pose(model, q_ref, cols, starts, base_ball_mm, distance_mm, axial_mm):
    """Newton (least-norm steps) from each start; the solution inside the limits nearest ``q_ref``."""

    def f(q):
        o, R = _frame3(model, q)
        p = R.T @ (base_ball_mm - o)
        return np.array([p[2] - axial_mm, np.hypot(p[0], p[1]) - distance_mm])

    best = None
    for start in starts:
        q = np.array(q_ref, dtype=float)
        q[cols] += start
        for _ in range(40):
            r = f(q)
            if np.max(np.abs(r)) < 1e-9:
                break
            jac = np.empty((2, len(cols)))
            for k, c in enumerate(cols):
                dq = np.array(q)
                dq[c] += 1e-4
                jac[:, k] = (f(dq) - r) / 1e-4
            step = np.linalg.lstsq(jac, -r, rcond=None)[0]
            q[cols] += step * min(1.0, 10.0 / max(np.max(np.abs(step)), 1e-12))
        if np.max(np.abs(f(q))) < 1e-6:
            q[cols] = (q[cols] + 180.0) % 360.0 - 180.0
            if model.outside_limits(q[None]) is not None:
                continue
            cost = float(np.sum(np.abs(q[cols] - np.asarray(q_ref)[cols])))
            if best is None or cost < best[0]:
                best = (cost, q)
    return None if best is None else best[1]
