"""The link-length model: predicted length, its analytic Jacobian, and what the noise lets one see.

Every sample pairs commanded joint angles ``q`` with an absolute link length. The model predicts
that length from the nominal robot corrected by the free parameters::

    p(q)      = ball centre of the corrected arm (DH offsets + datum errors, geometry increments)
    b         = nominal base-ball centre + base-ball correction
    L_pred(q) = |p(q) − b| + link_length_mm                  (link_length_mm: constant length offset
                                                               of the link / extension calibration)

Every parameter is a *deviation from the nominal* robot, so the nominal values are all 0:

=============================  ==============================================================
name                            meaning (unit)
=============================  ==============================================================
``datum_deg.<joint>``           datum error, physical − commanded angle (deg)
``base_ball_mm.x`` (.y, .z)     base-ball centre − nominal centre, robot base frame (mm)
``link_length_mm``              true − nominal link length, the same for every sample (mm)
``a_mm.<j>``, ``d_mm.<j>``,     DH link-length / offset / twist errors of joint j (mm, deg)
``alpha_deg.<j>``
``beta_deg.<j>``                Hayati tilt of joint j's frame about its y axis (deg)
``tool_mm.x`` (.y, .z)          error of the ball centre in the flange frame (mm)
=============================  ==============================================================

With several runs a set-up name without a suffix is shared by every run (one base ball, one
link), and ``base_ball_mm.x@2`` or ``link_length_mm@0+1`` belong to the listed run indices only.

Identifiability (documented rule). The Jacobian columns are scaled so that one unit is the
parameter's bound ``max_std`` (default 0.1° for angles, 1 mm for lengths) and divided by the
noise σ. A parameter is *identifiable* when its predicted standard error,
``σ·sqrt([(JᵀJ)⁺]_kk)``, is at most its bound. Directions with a singular value below ``1e-9``
of the largest (column-normalised) are exact null directions; a parameter with any component
(> 1e-5) in one has an infinite standard error. A maximal set of the others that is
identifiable *when its partners are held at nominal* may be fitted as stand-ins, so that a fit's
residuals stay honest (of theta's datum and the base ball's x, y, which a fixed base ball makes
inseparable, two are fitted, none reported).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model import kinematics as kin
from ..model._linalg import r_factor
from ..errors import FitError, InputError
from ..model.robot import RobotModel

#: Default bounds on the standard error of an identifiable parameter, per unit.
MAX_STD = {"deg": 0.1, "mm": 1.0}
RCOND = 1e-9
_LEAK = 1e-10
_JOINT_KINDS = {"datum_deg": "offset_deg", "a_mm": "a_mm", "d_mm": "d_mm", "alpha_deg": "alpha_deg",
                "beta_deg": "beta_deg"}
_FRAME_KINDS = ("a_mm", "alpha_deg", "beta_deg", "tool_mm")   # these need the x, y axes / flange rotation
_AXES = {"x": 0, "y": 1, "z": 2}
_DEG = np.pi / 180.0
_BLOCK_POSES = 2048


@dataclass(frozen=True)
class Param:
    """One free parameter: ``kind`` (e.g. ``"datum_deg"``), joint index or axis, runs (None: all)."""

    name: str
    kind: str
    index: int
    runs: tuple | None
    unit: str


def parse_free(robot: RobotModel, free, n_runs: int = 1) -> list[Param]:
    """Check the ``free`` names against the model and the number of runs.

    Raises
    ------
    InputError
        Not a list of strings, empty, a name twice, an unknown name, or a run suffix that is
        malformed, out of ``0..n_runs-1`` or on a parameter that is not a set-up one.

    Examples
    --------
    >>> from ballbar_lab.model.robot import fanuc_like
    >>> [(p.kind, p.index, p.runs, p.unit) for p in parse_free(fanuc_like(),
    ...                                     ["datum_deg.U", "base_ball_mm.z@0+1"], n_runs=2)]
    [('datum_deg', 2, None, 'deg'), ('base_ball_mm', 2, (0, 1), 'mm')]
    """
    if isinstance(free, str) or not hasattr(free, "__iter__"):
        raise InputError(f"free must be a list of parameter names, got {free!r}")
    names = list(free)
    if not names:
        raise InputError("free must name at least one parameter")
    if len(set(names)) != len(names):
        raise InputError(f"free names a parameter twice: {names}")
    out = []
    for name in names:
        if not isinstance(name, str):
            raise InputError(f"free holds {name!r}; parameter names are strings")
        base, at, suffix = name.partition("@")
        kind, _, target = base.partition(".")
        runs = None
        if at:
            if kind not in ("base_ball_mm", "link_length_mm"):
                raise InputError(f"{name!r}: only base_ball_mm and link_length_mm take a run suffix")
            try:
                runs = tuple(sorted({int(k) for k in suffix.split("+")}))
            except ValueError:
                raise InputError(f"{name!r}: the run suffix must be indices joined by '+'") from None
            if runs[0] < 0 or runs[-1] >= n_runs:
                raise InputError(f"{name!r}: run index out of range 0..{n_runs - 1}")
        if kind in _JOINT_KINDS and target in robot.joint_names:
            out.append(Param(name, kind, robot.joint_index(target), None, kind.rsplit("_", 1)[1]))
        elif kind in ("base_ball_mm", "tool_mm") and target in _AXES:
            out.append(Param(name, kind, _AXES[target], runs, "mm"))
        elif kind == "link_length_mm" and not target:
            out.append(Param(name, kind, 0, runs, "mm"))
        else:
            raise InputError(
                f"unknown parameter {name!r}; use datum_deg.<joint>, a_mm.<joint>, d_mm.<joint>, "
                f"alpha_deg.<joint>, beta_deg.<joint> (joints {robot.joint_names}), base_ball_mm.x|y|z, tool_mm.x|y|z, "
                "link_length_mm (set-up names may end in @<run>[+<run>...])")
    return out


def _corrected(robot: RobotModel, params, x, balls):
    """The arm with the joint/tool increments, each run's base ball and length offset, and for
    each parameter the runs it belongs to (per run, not per sample: no N-sized arrays)."""
    n_runs = balls.shape[0]
    geometry, base, offset = {}, balls.copy(), np.zeros(n_runs)
    masks = [np.ones(n_runs, bool) if p.runs is None else np.isin(np.arange(n_runs), p.runs)
             for p in params]
    for p, v, m in zip(params, x, masks):
        if p.kind in _JOINT_KINDS or p.kind == "tool_mm":
            key = (f"{_JOINT_KINDS[p.kind]}.{robot.joint_names[p.index]}" if p.kind != "tool_mm"
                   else f"tool_mm.{'xyz'[p.index]}")
            geometry[key] = geometry.get(key, 0.0) + v
        elif p.kind == "base_ball_mm":
            base[m, p.index] += v
        else:
            offset[m] += v
    model = robot.with_parameters(geometry, add=True) if geometry else robot
    return model, base, offset, masks


def length_jacobian(robot: RobotModel, q_deg, base_ball_mm, params: list[Param], values=None,
                    run_index=None, *, out=None) -> tuple[np.ndarray, np.ndarray]:
    """Predicted lengths ``(N,)`` and their derivatives ``(N, p)`` per parameter unit (mm or deg).

    ``q_deg`` is ``(N, dof)``; ``base_ball_mm`` is ``(3,)`` or one nominal ball per run
    ``(R, 3)``, ``run_index (N,)`` says which run each sample belongs to; ``values (p,)`` are the
    parameter deviations (default 0); ``out`` (N, p), if given, receives the derivatives (a
    solver's buffer, reused between evaluations). Derivatives are analytic (``û`` the unit link direction,
    ``z_j``, ``o_j`` joint j's axis and origin, ``x_{j+1}`` the x axis of frame j+1)::

        datum j     û · (z_j × (p − o_j)) · π/180        a_mm j    û · x_{j+1}
        d_mm j      û · z_j                              alpha j   û · (x_{j+1} × (p − o_{j+1})) · π/180
        tool axis   û · R_flange[:, axis]                base axis −û_axis        link length   1

    Only a_mm, alpha_deg and tool_mm need the 4×4 frames; otherwise the joint axes suffice.

    Raises
    ------
    FitError
        The ball within 1 mm of the base ball (the link direction is undefined).

    Examples
    --------
    >>> from ballbar_lab.model.robot import fanuc_like
    >>> arm = fanuc_like()
    >>> params = parse_free(arm, ["datum_deg.U", "link_length_mm"])
    >>> length, jac = length_jacobian(arm, np.zeros((1, 6)), (850.0, -100.0, 900.0), params)
    >>> np.round(length, 3), np.round(jac, 4)       # ball (1000, -100, 1050): 150 mm across, 150 up
    (array([212.132]), array([[10.4901,  1.    ]]))
    >>> step = length_jacobian(arm, np.zeros((1, 6)), (850.0, -100.0, 900.0), params, [1e-6, 0])[0]
    >>> round(float((step - length)[0]) * 1e6, 3)    # the datum column against a small step
    10.49
    """
    q = np.asarray(q_deg, dtype=float)
    x = np.zeros(len(params)) if values is None else np.asarray(values, dtype=float)
    runs = np.zeros(q.shape[0], dtype=int) if run_index is None else np.asarray(run_index)
    balls = np.atleast_2d(np.asarray(base_ball_mm, dtype=float))
    model, base, offset, masks = _corrected(robot, params, x, balls)
    length = np.empty(q.shape[0])
    jac = np.empty((q.shape[0], len(params))) if out is None else out
    # Blocks of poses keep the (n, dof, 3) intermediates in cache: linear time, bounded memory.
    for lo in range(0, q.shape[0], _BLOCK_POSES):
        rows = slice(lo, lo + _BLOCK_POSES)
        run = runs[rows]
        length[rows], jac[rows] = _block(model, params, q[rows], base[run], [m[run] for m in masks])
        length[rows] += offset[run]
    return length, jac


def _block(model: RobotModel, params, q, base, masks):
    """Distances ``(n,)`` and Jacobian ``(n, p)`` of one block of poses (see length_jacobian)."""
    frames = None
    if any(p.kind in _FRAME_KINDS for p in params):
        frames = model.frames(q)
        z, o = frames[:, :-1, :3, 2], frames[:, :-1, :3, 3]
        ball = kin.tool_points(frames, np.asarray(model.tool_mm))
    else:
        z, o, ball = model.axes(q)
    link = ball - base
    distance = np.sqrt(np.einsum("ni,ni->n", link, link))
    if np.any(distance < 1.0):
        raise FitError("the ball comes within 1 mm of the base ball: check base_ball_mm and q_deg")
    u = link / distance[:, None]
    jac = np.empty((q.shape[0], len(params)))
    if any(p.kind == "datum_deg" for p in params):   # û · (z × (p − o)) = (p − o) · (û × z), all joints
        datum = np.einsum("nji,nji->nj", ball[:, None, :] - o, _cross(u[:, None, :], z)) * _DEG
    for k, (p, m) in enumerate(zip(params, masks)):
        j = p.index
        if p.kind == "base_ball_mm":
            jac[:, k] = -u[:, j] * m
            continue
        if p.kind == "link_length_mm":
            jac[:, k] = m
            continue
        if p.kind == "datum_deg":
            jac[:, k] = datum[:, j]
            continue
        if p.kind == "d_mm":
            col = z[:, j]
        elif p.kind == "a_mm":
            col = frames[:, j + 1, :3, 0]
        elif p.kind == "alpha_deg":
            col = _cross(frames[:, j + 1, :3, 0], ball - frames[:, j + 1, :3, 3]) * _DEG
        elif p.kind == "beta_deg":   # Hayati tilt: a turn about the y axis of frame j+1
            col = _cross(frames[:, j + 1, :3, 1], ball - frames[:, j + 1, :3, 3]) * _DEG
        else:   # tool_mm
            col = frames[:, -1, :3, j]
        jac[:, k] = np.einsum("ni,ni->n", u, col)
    return distance, jac


def _cross(a, b):
    """Cross product over the last axis (np.cross's axis juggling costs more than this)."""
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]
    out[..., 1] = a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]
    out[..., 2] = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return out


@dataclass(frozen=True)
class Identifiability:
    """Which parameters the data determine (see the module's rule), from one Jacobian."""

    identifiable: tuple          # indices into the parameter list
    fitted: tuple                # identifiable + stand-ins (indices)
    std_over_bound: np.ndarray   # predicted std / bound per parameter (inf: not determined)
    groups: tuple                # tuples of names sharing an exact null direction


def identifiability(jac, params: list[Param], noise_mm: float, max_std: dict | None = None
                    ) -> Identifiability:
    """Apply the identifiability rule to a Jacobian ``(N, p)`` at noise ``noise_mm``.

    ``max_std`` gives the bound per unit (default :data:`MAX_STD`). Stand-ins are chosen greedily
    in the order of ``params``.

    Examples
    --------
    >>> from ballbar_lab.model.robot import fanuc_like
    >>> arm = fanuc_like()
    >>> params = parse_free(arm, ["link_length_mm", "base_ball_mm.x", "base_ball_mm.y"])
    >>> jac = np.array([[1.0, -1.0, 0.0], [1.0, -1.0, 0.0], [1.0, -1.0, 0.0]])
    >>> info = identifiability(jac, params, 2e-4)   # x and the link pull the same way; y nothing
    >>> info.identifiable, info.fitted, info.groups
    ((), (0,), (('link_length_mm', 'base_ball_mm.x'),))
    """
    bounds = np.array([(max_std or MAX_STD)[p.unit] for p in params])
    a = np.asarray(jac, dtype=float) * (bounds / noise_mm)
    norms = np.linalg.norm(a, axis=0)
    live = norms > 1e-10 * max(norms.max(), 1e-300)   # below: no first-order effect at all
    ratio = np.full(len(params), np.inf)
    groups, r = [], None
    if live.any():
        r = r_factor(a)                    # A = QR: R has A's singular values and vectors
        r = np.vstack([r, np.zeros((a.shape[1] - r.shape[0], a.shape[1]))])  # N < p: pad
        _, s, vt = np.linalg.svd(r[:, live] / norms[live])
        null = s < RCOND * s[0]
        var = (vt[~null] ** 2 / s[~null, None] ** 2).sum(0) / norms[live] ** 2
        var[(vt[null] ** 2).sum(0) > _LEAK] = np.inf
        ratio[live] = np.sqrt(var)
        groups = _null_groups(vt[null], [p.name for p, ok in zip(params, live) if ok])
    identifiable = [k for k in range(len(params)) if ratio[k] <= 1.0]
    fitted = list(identifiable)
    for k in range(len(params)):   # greedy stand-ins, in the order the user listed them
        if k in fitted or not live[k]:
            continue
        trial = sorted(fitted + [k])
        if _subset_std_over_bound(r[:, trial]).max() <= 1.0:
            fitted = trial
    return Identifiability(tuple(identifiable), tuple(sorted(fitted)), ratio, tuple(groups))


def _null_groups(null_vt: np.ndarray, names: list) -> list:
    """Names linked through the null space (|projector| > 1e-8), as connected groups."""
    proj = null_vt.T @ null_vt
    linked = np.abs(proj) > 1e-8
    groups, seen = [], set()
    for k in range(len(names)):
        if k in seen or not linked[k, k]:
            continue
        todo, members = [k], set()
        while todo:
            i = todo.pop()
            if i not in members:
                members.add(i)
                todo.extend(np.flatnonzero(linked[i]).tolist())
        seen |= members
        groups.append(tuple(names[i] for i in sorted(members)))
    return groups


def _subset_std_over_bound(cols: np.ndarray) -> np.ndarray:
    norms = np.linalg.norm(cols, axis=0)
    _, s, vt = np.linalg.svd(cols / norms, full_matrices=False)
    if s[-1] <= RCOND * s[0]:
        return np.full(cols.shape[1], np.inf)
    return np.sqrt((vt ** 2 / s[:, None] ** 2).sum(0)) / norms
