"""Array core of the kinematics: standard Denavit–Hartenberg chains, vectorised over poses.

Every function here works on plain arrays (lengths in mm, angles in radians) so that the classes in
:mod:`ballbar_lab.model.robot` stay thin. A chain of ``n`` joints is four arrays of shape ``(n,)``
(``a``, ``alpha``, ``d``, ``offset``) and a tool point ``(3,)`` in the last frame. Joint angles come
as ``(N, n)``; nothing loops over the ``N`` poses in Python.

Standard DH, one row per joint, with the modified (Hayati) tilt ``beta_i`` about the new y axis::

    T_i = Rz(q_i + offset_i) · Tz(d_i) · Tx(a_i) · Rx(alpha_i) · Ry(beta_i)
    T   = T_1 · T_2 · ... · T_n,      p_tool = T · [tool, 1]

For two nearly parallel axes the standard table cannot represent a small tilt of the next axis
within the plane of the common normal without a huge ``d``; ``beta`` (default 0, so the plain DH
chain is unchanged) is that tilt (Hayati & Mirmirani's modified parameters).
"""

from __future__ import annotations

import numpy as np


def dh_transforms(q_rad: np.ndarray, a: np.ndarray, alpha: np.ndarray, d: np.ndarray,
                  offset: np.ndarray) -> np.ndarray:
    """Per-joint homogeneous transforms, shape ``(N, n, 4, 4)``, for joint angles ``(N, n)``."""
    theta = q_rad + offset
    ct, st = np.cos(theta), np.sin(theta)
    ca, sa = np.cos(alpha), np.sin(alpha)
    T = np.zeros(theta.shape + (4, 4))
    T[..., 0, 0] = ct
    T[..., 0, 1] = -st * ca
    T[..., 0, 2] = st * sa
    T[..., 0, 3] = a * ct
    T[..., 1, 0] = st
    T[..., 1, 1] = ct * ca
    T[..., 1, 2] = -ct * sa
    T[..., 1, 3] = a * st
    T[..., 2, 1] = sa
    T[..., 2, 2] = ca
    T[..., 2, 3] = d
    T[..., 3, 3] = 1.0
    return T


def _compose(q_rad: np.ndarray, a, alpha, d, offset, beta=None):
    """Yield the axes ``(x, y, z)`` and origin, each ``(N, 3)``, of frames 1..n in turn.

    Composes ``R_j = R_{j-1} · Rz(θ_j) · Rx(α_j) · Ry(β_j)`` column by column on ``(N, 3)``
    arrays, which is several times faster than stacking and multiplying ``(N, 4, 4)`` matrices.
    """
    theta = q_rad + offset
    ct, st = np.cos(theta), np.sin(theta)
    ca, sa = np.cos(alpha), np.sin(alpha)
    n_pose = theta.shape[0]
    eye = np.eye(3)
    c0, c1, c2 = (np.broadcast_to(eye[:, k], (n_pose, 3)) for k in range(3))
    p = np.zeros((n_pose, 3))
    for j in range(theta.shape[1]):  # loop over joints (≤ 6), never over poses
        cj, sj = ct[:, j, None], st[:, j, None]
        u = c0 * cj + c1 * sj
        v = c1 * cj - c0 * sj
        p = p + a[j] * u + d[j] * c2
        c0, c1, c2 = u, v * ca[j] + c2 * sa[j], c2 * ca[j] - v * sa[j]
        if beta is not None and beta[j] != 0.0:
            cb, sb = np.cos(beta[j]), np.sin(beta[j])
            c0, c2 = c0 * cb - c2 * sb, c0 * sb + c2 * cb
        yield c0, c1, c2, p


def chain_frames(q_rad: np.ndarray, a, alpha, d, offset, beta=None) -> np.ndarray:
    """Frames 0..n in the base frame, shape ``(N, n + 1, 4, 4)`` (frame 0 is the identity)."""
    n_pose, n_joint = q_rad.shape
    frames = np.zeros((n_pose, n_joint + 1, 4, 4))
    frames[:, :, 3, 3] = 1.0
    frames[:, 0, :3, :3] = np.eye(3)
    for j, (c0, c1, c2, p) in enumerate(_compose(q_rad, a, alpha, d, offset, beta)):
        f = frames[:, j + 1]
        f[:, :3, 0], f[:, :3, 1], f[:, :3, 2], f[:, :3, 3] = c0, c1, c2, p
    return frames


#: Poses per block of :meth:`RobotModel.tool_position_mm`: the dozen (block, 3) and (block, 6)
#: temporaries of :func:`chain_point` stay in cache, so the time per pose does not grow with N.
#: They also stay under 64 KiB, which glibc's allocator reuses from its heap; once a record's
#: arrays pass its 32 MiB mmap ceiling it no longer adapts, and larger block temporaries are
#: handed back to the kernel and faulted in again at every block (at 10**7 poses, 8192-pose
#: blocks took 7.9 s of CPU against 5.2 s for these, 2.8 s against 0.15 s in the kernel).
POINT_BLOCK = 1024


def chain_point(q_rad: np.ndarray, a, alpha, d, offset, tool: np.ndarray, beta=None) -> np.ndarray:
    """Tool point ``(N, 3)`` in the base frame without storing the intermediate frames."""
    for c0, c1, c2, p in _compose(q_rad, a, alpha, d, offset, beta):
        pass
    return p + c0 * tool[0] + c1 * tool[1] + c2 * tool[2]


def joint_axes(q_rad: np.ndarray, a, alpha, d, offset, tool: np.ndarray, beta=None):
    """Axis directions and origins of the joints, and the tool point, without 4×4 frames.

    Returns ``z (N, n, 3)`` and ``o (N, n, 3)`` — joint ``k`` turns about ``z[:, k]`` through
    ``o[:, k]`` — and the tool point ``(N, 3)``.
    """
    n_pose, n_joint = q_rad.shape
    z = np.empty((n_pose, n_joint, 3))
    o = np.empty((n_pose, n_joint, 3))
    z[:, 0], o[:, 0] = (0.0, 0.0, 1.0), 0.0
    for j, (c0, c1, c2, p) in enumerate(_compose(q_rad, a, alpha, d, offset, beta)):
        if j + 1 < n_joint:
            z[:, j + 1], o[:, j + 1] = c2, p
    return z, o, p + c0 * tool[0] + c1 * tool[1] + c2 * tool[2]


def axes_jacobian(z: np.ndarray, o: np.ndarray, point: np.ndarray) -> np.ndarray:
    """d point / d q for revolute joints from their axes, ``(N, 3, n)`` in mm per radian."""
    return np.transpose(np.cross(z, point[:, None, :] - o), (0, 2, 1))


def tool_points(frames: np.ndarray, tool: np.ndarray) -> np.ndarray:
    """Tool point in the base frame, ``(N, 3)``, from frames ``(N, n + 1, 4, 4)``."""
    last = frames[:, -1]
    return last[:, :3, :3] @ tool + last[:, :3, 3]


def play_operator(x: np.ndarray, width: float, initial: float | None = None) -> np.ndarray:
    """Backlash (play) hysteresis: ``y_k = clip(y_{k-1}, x_k − w/2, x_k + w/2)``.

    The output lags the input by half the width while the input moves, and stays still for a full
    width after each reversal. Vectorised over monotonic stretches; loops only over reversals.
    ``initial`` is the output before the first sample (default: as if arriving moving forward).
    """
    x = np.asarray(x, dtype=float)
    half = 0.5 * width
    if half == 0.0 or x.size == 0:
        return x.copy()
    y = np.empty_like(x)
    prev = x[0] - half if initial is None else float(initial)
    step = np.diff(x)
    direction = np.sign(step)
    # stretches between direction changes (zero steps belong to the current stretch)
    nonzero = np.flatnonzero(direction)
    breaks = [0]
    if nonzero.size:
        d = direction[nonzero]
        changes = nonzero[1:][d[1:] != d[:-1]]
        breaks.extend(int(c) + 1 for c in changes)
    breaks.append(x.size)
    for lo, hi in zip(breaks[:-1], breaks[1:]):
        seg = x[lo:hi]
        # in a monotonic stretch the clip reduces to a max (rising) or a min (falling); the step
        # into the stretch already has the stretch's direction
        if seg[-1] < x[max(lo - 1, 0)]:
            out = np.minimum(prev, seg + half)
        else:
            out = np.maximum(prev, seg - half)
        y[lo:hi] = out
        prev = out[-1]
    return y
