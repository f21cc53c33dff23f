"""Inverse kinematics for the test paths: closed form for two parallel axes, numerical for the rest.

Closed form (:func:`planar_ik`): with every joint but two parallel ones (W and U) held, the ball
moves in a plane normal to their axes. In that plane, with ``S`` on the first axis, ``E`` on the
second and ``B`` the ball at the reference pose, ``u1 = E − S`` and ``u2 = B − E``::

    P − S = R(s1·q1) · (u1 + R(s2·q2) · u2)
    |P − S|² = l1² + l2² + 2·l1·l2·cos(beta0 + s2·q2)      (law of cosines, beta0 = ∠(u1, u2))

which gives ``q2`` on the branch of the reference pose, then ``q1`` from the direction of ``P − S``.
``s1``, ``s2`` = ±1 say whether each axis points along the plane normal.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._checks import finite_array
from ..errors import InputError, PlanError
from .robot import RobotModel


@dataclass(frozen=True)
class PlanarChain:
    """Geometry of two parallel axes of a model at a reference pose, in the plane of motion."""

    model: RobotModel
    joints: tuple
    reference_deg: np.ndarray       # (dof,) full pose with the two joints at 0
    normal: np.ndarray              # (3,) plane normal (along the first axis)
    basis: np.ndarray               # (2, 3) in-plane axes e1, e2 (e1 away from the robot, e2 up)
    shoulder_mm: np.ndarray         # (3,) S
    u1: np.ndarray                  # (2,) in plane coordinates
    u2: np.ndarray                  # (2,)
    signs: tuple                    # (s1, s2)
    plane_offset_mm: float          # normal coordinate of the ball's plane

    @classmethod
    def of(cls, model: RobotModel, joints=None, fixed_deg: dict | None = None) -> "PlanarChain":
        """The chain of ``joints`` (default: the model's shoulder/elbow roles) with the rest at ``fixed_deg``."""
        from .wrist_geometry import circle_joints

        joints = circle_joints(model) if joints is None else tuple(joints)
        i1, i2 = (model.joint_index(j) for j in joints)
        ref = np.zeros(model.dof)
        for j, v in (fixed_deg or {}).items():
            ref[model.joint_index(j)] = v
        ref[[i1, i2]] = 0.0
        frames = model.frames(ref)[0]
        # joint k turns about z of frames[k] (frames[0] is the base frame)
        z1, o1 = frames[i1, :3, 2], frames[i1, :3, 3]
        z2, o2 = frames[i2, :3, 2], frames[i2, :3, 3]
        if abs(abs(z1 @ z2) - 1.0) > 1e-9:
            raise InputError(f"joints {joints} are not parallel; planar_ik needs parallel axes")
        normal = z1 / np.linalg.norm(z1)
        up = np.array([0.0, 0.0, 1.0])
        e2 = up - (up @ normal) * normal
        if np.linalg.norm(e2) < 1e-9:
            raise InputError("the plane of motion is horizontal; no 'up' direction to plot against")
        e2 /= np.linalg.norm(e2)
        e1 = np.cross(normal, e2)
        ball = model.tool_position_mm(ref)
        basis = np.stack([e1, e2])
        to2d = lambda p: basis @ p  # noqa: E731 - tiny local projection
        # a turn about an axis shows in (e1, e2) coordinates with the sign of (e1 × e2)·axis
        in_plane = np.cross(e1, e2)
        s1 = float(np.sign(in_plane @ z1))
        s2 = float(np.sign(in_plane @ z2))
        return cls(model, tuple(joints), ref, normal, basis, o1, to2d(o2 - o1), to2d(ball - o2),
                   (s1, s2), float(normal @ ball))

    def forward_2d(self, q_deg) -> np.ndarray:
        """Ball position in plane coordinates ``(N, 2)`` relative to S for ``(N, 2)`` angles."""
        q = np.radians(np.atleast_2d(q_deg))
        r1 = _rot(self.signs[0] * q[:, 0])
        r2 = _rot(self.signs[1] * q[:, 1])
        return np.einsum("nij,nj->ni", r1, self.u1 + np.einsum("nij,j->ni", r2, self.u2))

    def to_plane(self, points_mm) -> np.ndarray:
        """3-D points ``(N, 3)`` -> plane coordinates ``(N, 2)`` relative to S.

        Written out rather than as a matrix product: BLAS may round a row differently with the
        number of rows, and each row's value should not depend on the block it is computed in.
        """
        d = np.atleast_2d(points_mm) - self.shoulder_mm
        b = self.basis
        return d[:, 0:1] * b[:, 0] + d[:, 1:2] * b[:, 1] + d[:, 2:3] * b[:, 2]

    def from_plane(self, xy_mm) -> np.ndarray:
        """Plane coordinates ``(N, 2)`` relative to S -> 3-D points on the ball's plane ``(N, 3)``."""
        xy = np.atleast_2d(xy_mm)
        offset = (self.plane_offset_mm - self.normal @ self.shoulder_mm) * self.normal
        return self.shoulder_mm + offset + xy @ self.basis


def _rot(angle_rad: np.ndarray) -> np.ndarray:
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    return np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)


def planar_ik(chain: PlanarChain, targets_mm) -> np.ndarray:
    """Full joint angles ``(N, dof)`` that put the ball on ``targets_mm`` ``(N, 3)`` (closed form).

    The targets' component along the axes is ignored (the ball cannot leave its plane); a target
    out of reach raises :class:`PlanError` naming the first such point.

    Examples
    --------
    >>> from ballbar_lab.model.robot import fanuc_like
    >>> arm = fanuc_like()
    >>> chain = PlanarChain.of(arm)
    >>> q = planar_ik(chain, [[1000.0, -100.0, 1250.0]])
    >>> arm.tool_position_mm(q).round(9).tolist()
    [[1000.0, -100.0, 1250.0]]
    """
    targets = finite_array(targets_mm, "targets_mm", shape=(None, 3))
    q = np.empty((targets.shape[0], chain.model.dof))
    q[:] = chain.reference_deg
    for k in range(0, targets.shape[0], IK_BLOCK):  # in blocks: the temporaries stay in cache
        _planar_ik(chain, targets[k:k + IK_BLOCK], k, q[k:k + IK_BLOCK])
    return q


#: Targets per block of :func:`planar_ik`: its temporaries stay under 64 KiB (see
#: :data:`~ballbar_lab.model.kinematics.POINT_BLOCK` for why that matters at 10**7 samples).
IK_BLOCK = 2048


def _planar_ik(chain: PlanarChain, targets: np.ndarray, first: int, out: np.ndarray) -> None:
    """The two joints' angles for ``targets`` (rows ``first``.. of the whole) into ``out``."""
    p = chain.to_plane(targets)
    l1, l2 = np.linalg.norm(chain.u1), np.linalg.norm(chain.u2)
    beta0 = np.arctan2(chain.u1[0] * chain.u2[1] - chain.u1[1] * chain.u2[0], chain.u1 @ chain.u2)
    r2 = np.einsum("ni,ni->n", p, p)
    cos_b = (r2 - l1 * l1 - l2 * l2) / (2 * l1 * l2)
    bad = np.flatnonzero(np.abs(cos_b) > 1.0)
    if bad.size:
        raise PlanError(f"target {first + bad[0]} at {np.sqrt(r2[bad[0]]):.3f} mm from the first axis is out of "
                        f"reach (reach {abs(l1 - l2):.3f}..{l1 + l2:.3f} mm)")
    branch = np.sign(beta0) if beta0 != 0 else 1.0
    beta = branch * np.arccos(cos_b)
    q2 = (beta - beta0) / chain.signs[1]
    q2 = (q2 + np.pi) % (2 * np.pi) - np.pi
    c, s = np.cos(chain.signs[1] * q2), np.sin(chain.signs[1] * q2)   # u2 turned by q2
    u1, u2 = chain.u1, chain.u2
    vx, vy = u1[0] + (c * u2[0] - s * u2[1]), u1[1] + (s * u2[0] + c * u2[1])
    q1 = (np.arctan2(p[:, 1], p[:, 0]) - np.arctan2(vy, vx)) / chain.signs[0]
    q1 = (q1 + np.pi) % (2 * np.pi) - np.pi
    i1, i2 = (chain.model.joint_index(j) for j in chain.joints)
    out[:, i1] = np.degrees(q1)
    out[:, i2] = np.degrees(q2)


def numeric_ik(model: RobotModel, targets_mm, q0_deg, moving=None, *,
               tol_mm: float = 1e-10, max_iter: int = 50) -> np.ndarray:
    """Joint angles ``(N, dof)`` putting the ball on ``targets_mm`` by damped Gauss–Newton.

    Only the ``moving`` joints change from ``q0_deg`` (one pose ``(dof,)`` or ``(N, dof)``); with more
    than three moving joints the step is the minimum-norm one. All targets iterate together.
    Raises :class:`PlanError` if some target does not converge to ``tol_mm``.
    """
    if moving is None:  # the base and the shoulder/elbow pair
        moving = (model.role("base"), model.role("shoulder"), model.role("elbow"))
    targets = finite_array(targets_mm, "targets_mm", shape=(None, 3))
    q = np.array(np.broadcast_to(finite_array(q0_deg, "q0_deg"), (targets.shape[0], model.dof)))
    cols = [model.joint_index(j) for j in moving]
    damping = 1e-9
    for _ in range(max_iter):
        err = targets - model.tool_position_mm(q)
        worst = np.max(np.linalg.norm(err, axis=1))
        if worst < tol_mm:
            return q
        jac = model.jacobian_mm_per_deg(q)[:, :, cols]                 # (N, 3, m)
        jt = np.transpose(jac, (0, 2, 1))
        if len(cols) >= 3:  # minimum-norm damped step: J^T (J J^T + λI)^-1 e
            step = np.einsum("nij,nj->ni", jt, np.linalg.solve(jac @ jt + damping * np.eye(3),
                                                                 err[..., None])[..., 0])
        else:  # least squares on the reachable subspace
            step = np.linalg.solve(jt @ jac + damping * np.eye(len(cols)),
                                   np.einsum("nij,nj->ni", jt, err)[..., None])[..., 0]
        q[:, cols] += step
    raise PlanError(f"numeric_ik did not converge: worst position error {worst:.3g} mm after "
                    f"{max_iter} iterations")


def pose_ik(model: RobotModel, position_mm, rotation, q0_deg, *, tol_mm: float = 1e-9,
            tol_rad: float = 1e-11, max_iter: int = 100) -> np.ndarray:
    """Joint angles ``(N, dof)`` putting the ball at ``position_mm`` with the flange turned to
    ``rotation``: the full position-and-orientation inverse, by damped Gauss–Newton.

    ``position_mm`` is ``(3,)`` or ``(N, 3)``; ``rotation`` the flange frame's axes in the base
    frame, ``(3, 3)`` or ``(N, 3, 3)`` (columns x, y, z); ``q0_deg`` the start, ``(dof,)`` or
    ``(N, dof)`` (the solution stays on its branch). Every joint moves; with more than six the
    step is the minimum-norm one. Model and cost per pose::

        e = [p* − p(q);  ½ Σ_c r_c(q) × r*_c]          (position mm; orientation, small-angle rad)
        Δq = Jᵀ (J Jᵀ + λ I)⁻¹ e,   J = [z_k × (p − o_k);  z_k]

    Raises :class:`PlanError` if some pose does not converge (out of reach, or a singularity).

    Examples
    --------
    >>> from ballbar_lab.model.robot import fanuc_like
    >>> arm = fanuc_like()
    >>> start = np.array([0.0, 10.0, -20.0, 5.0, -80.0, 0.0])
    >>> frame = arm.frames(start)[0, -1]
    >>> q = pose_ik(arm, arm.tool_position_mm(start) + [20.0, -30.0, 10.0], frame[:3, :3], start + 3.0)
    >>> moved = arm.frames(q)[0, -1]
    >>> bool(np.allclose(moved[:3, :3], frame[:3, :3], atol=1e-10))
    True
    >>> (arm.tool_position_mm(q) - arm.tool_position_mm(start)).round(9).tolist()
    [[20.0, -30.0, 10.0]]
    """
    target = np.atleast_2d(finite_array(position_mm, "position_mm"))
    if target.ndim != 2 or target.shape[1] != 3:
        raise InputError(f"position_mm must have shape (3,) or (N, 3), got {target.shape}")
    rot = finite_array(rotation, "rotation")
    rot = rot[None] if rot.ndim == 2 else rot
    if rot.shape[1:] != (3, 3):
        raise InputError(f"rotation must have shape (3, 3) or (N, 3, 3), got {rot.shape}")
    n = max(target.shape[0], rot.shape[0])
    q0 = finite_array(q0_deg, "q0_deg")
    try:
        target, rot = np.broadcast_to(target, (n, 3)), np.broadcast_to(rot, (n, 3, 3))
        q = np.array(np.broadcast_to(q0, (n, model.dof)))
    except ValueError:
        raise InputError("position_mm, rotation and q0_deg must have one pose each or the same "
                         "number of poses") from None
    tool = np.asarray(model.tool_mm)
    damping = 1e-10
    for _ in range(max_iter):
        frames = model.frames(q)
        last = frames[:, -1]
        p = last[:, :3, :3] @ tool + last[:, :3, 3]
        e_p = target - p
        e_o = 0.5 * np.cross(last[:, :3, :3], rot, axis=1).sum(2)
        worst_p, worst_o = np.abs(e_p).max(), np.abs(e_o).max()
        if worst_p < tol_mm and worst_o < tol_rad:
            return q
        z, o = frames[:, :-1, :3, 2], frames[:, :-1, :3, 3]
        jac = np.concatenate([np.cross(z, p[:, None, :] - o), z], axis=2).transpose(0, 2, 1)  # (N, 6, dof)
        err = np.concatenate([e_p, e_o * 1000.0], axis=1)        # orientation weighted as 1 rad ~ 1 m
        jac = jac * np.r_[np.ones(3), np.full(3, 1000.0)][None, :, None]
        jt = np.transpose(jac, (0, 2, 1))
        step = np.einsum("nij,nj->ni", jt, np.linalg.solve(jac @ jt + damping * np.eye(6),
                                                             err[..., None])[..., 0])
        size = np.abs(step).max(axis=1, keepdims=True)
        q += np.degrees(step * np.minimum(1.0, 0.2 / np.maximum(size, 1e-300)))   # ≤ 0.2 rad a step
    raise PlanError(f"pose_ik did not converge: worst position error {worst_p:.3g} mm, orientation "
                    f"{np.degrees(worst_o):.3g} deg after {max_iter} iterations")
