"""Joint-sweep tests over a source: set the arm up beside the base ball, sweep one joint, estimate.

One joint turns forward and back with the others held and the link between the ball and the base
ball; :func:`ballbar_lab.analysis.gear.estimate_gear` turns the lengths into that joint's transmission
error (harmonics and a model-free table) and backlash. :func:`joint_sweep` does the set-up
(aiming the joint's axis at the base ball with the other joints, probing where the base ball
really is) and the sweep; :func:`circle_joint_sweeps` sweeps each joint over the range a circle
test moves it, as :func:`ballbar_lab.procedures.contouring.find_u_zero` needs for gear
compensation. Like every procedure these compute only from the source's Runs (readings and
commanded angles) and the nominal model.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import combinations_with_replacement

import numpy as np

from .._checks import finite_array, positive
from ..analysis.compensation import circle_joint_angles
from ..errors import InputError, OutOfTravelError
from ..analysis.gear import GearEstimate, estimate_gear
from ..files.run import Run
from ..model.link import EXTENSION_KIT_MM, FIXTURE_LENGTH_MM, LinkSetting, Transducer, link_for
from ..model.wrist_geometry import circle_joints

__all__ = ["JointSweepTest", "joint_sweep", "circle_joint_sweeps"]


@dataclass(frozen=True, eq=False, repr=False)
class JointSweepTest:
    """A single-joint sweep with the base ball placed beside the joint axis, and its estimate."""

    joint: str
    run: Run
    estimate: GearEstimate
    base_ball_mm: np.ndarray
    placements_mm: tuple
    message: str

    def __repr__(self) -> str:
        return f"JointSweepTest({self.joint}, {len(self.run)} samples, {self.estimate!r})"


#: Share of the transducer travel a gear sweep may use (the rest: set-up error, the sine's end).
TRAVEL_FRACTION = 0.7


def _kit_lengths(kit=EXTENSION_KIT_MM, max_pieces=3):
    out = {FIXTURE_LENGTH_MM}
    for k in range(1, max_pieces + 1):
        for combo in combinations_with_replacement(sorted(kit), k):
            out.add(FIXTURE_LENGTH_MM + sum(kit[c] for c in combo))
    return np.array(sorted(out))


def _axis_batch(nominal, joint, poses):
    """Per pose: axis point in the ball's plane, axis direction (towards the ball's side), ball, lever."""
    k = nominal.joint_index(joint)
    chain = nominal.frames(poses)
    frames, last = chain[:, k], chain[:, -1]
    axis = frames[:, :3, 2] / np.linalg.norm(frames[:, :3, 2], axis=1)[:, None]
    origin = frames[:, :3, 3]
    ball = last[:, :3, :3] @ np.asarray(nominal.tool_mm) + last[:, :3, 3]
    along = np.einsum("ni,ni->n", ball - origin, axis)
    point = origin + along[:, None] * axis
    side = np.where(along < 0, -1.0, 1.0)
    return point, axis * side[:, None], ball, np.linalg.norm(ball - point, axis=1)


def _axis_geometry(nominal, joint, pose):
    """:func:`_axis_batch` for one pose."""
    point, axis, ball, rho = _axis_batch(nominal, joint, np.atleast_2d(pose))
    return point[0], axis[0], ball[0], float(rho[0])


def _set_up_batch(nominal, joint, poses, base, offset_mm, length_mm=None):
    """Where the base ball is against the wanted set-up, per pose: errors (along the lever,
    across it - D[, length - L]), lateral distance beside the ball's plane, length, lever."""
    point, axis, ball, rho = _axis_batch(nominal, joint, poses)
    radial = (ball - point) / rho[:, None]
    rel = base - point
    err = [np.einsum("ni,ni->n", rel, radial), np.einsum("ni,ni->n", rel, np.cross(axis, radial)) - offset_mm]
    length = np.linalg.norm(ball - base, axis=1)
    if length_mm is not None:
        err.append(length - length_mm)
    return np.stack(err, 1), np.einsum("ni,ni->n", rel, axis), length, rho


def _newton(residual, x0, *, tol=1e-9, max_iter=40, max_step_deg=10.0):
    """Solve ``residual(X (m, n)) -> (m, n)`` = 0 for one x by Newton with a forward-difference
    Jacobian (all columns in one batched call); None if it does not converge."""
    x = np.array(x0, dtype=float)
    n, h = x.size, 1e-6
    for _ in range(max_iter):
        batch = np.vstack([x, x + h * np.eye(n)])
        r = residual(batch)
        if np.abs(r[0]).max() < tol:
            return x
        jac = (r[1:] - r[0]).T / h
        step = np.linalg.lstsq(jac, -r[0], rcond=None)[0]
        big = np.abs(step).max()
        x = x + (step * (max_step_deg / big) if big > max_step_deg else step)
    return x if np.abs(residual(x[None])[0]).max() < tol else None


def _reachable_heights(nominal, joint, pose0, base, offset_mm, free, *, min_lateral_mm, max_length_mm,
                       min_lever_mm=300.0, max_tries=6):
    """(height, pose of the first two free joints): base-ball heights (up to ``max_tries``,
    shortest move first) at which that pose (grid over the first two ``free`` joints) sets the
    sweep up, or None: the residual of :func:`_set_up_batch` is linear in the base ball's height,
    so each pose has a best height; the poses that nearly fit (set-up and joint limits met) give
    them."""
    cols = [nominal.joint_index(j) for j in free[:2]]
    t, o = np.meshgrid(np.arange(-180.0, 180.0, 10.0), np.arange(-180.0, 180.0, 10.0), indexing="ij")
    poses = np.repeat(pose0[None], t.size, axis=0)
    poses[:, cols] = np.c_[t.ravel(), o.ravel()]
    point, axis, ball, rho = _axis_batch(nominal, joint, poses)
    radial = (ball - point) / rho[:, None]
    err = _set_up_batch(nominal, joint, poses, base, offset_mm)[0]
    slope = np.c_[radial[:, 2], np.cross(axis, radial)[:, 2]]  # d(err)/d(height)
    dz = -np.einsum("ni,ni->n", err, slope) / np.maximum(np.einsum("ni,ni->n", slope, slope), 1e-12)
    left = err + dz[:, None] * slope
    moved = base[None] + np.c_[np.zeros((len(dz), 2)), dz]
    lateral = np.einsum("ni,ni->n", moved - point, axis)
    length = np.linalg.norm(ball - moved, axis=1)
    limits = np.array([nominal.limits_deg[c] for c in cols])
    inside = np.all((poses[:, cols] >= limits[:, 0]) & (poses[:, cols] <= limits[:, 1]), axis=1)
    ok = inside & (lateral >= min_lateral_mm) & (length <= max_length_mm) & (rho >= min_lever_mm)
    # of the poses that nearly fit (Newton finishes them), the one needing the shortest move:
    # the operator misplaces a move by a share of it, and the gauge has only +-6 mm to spare
    near = ok & (np.einsum("ni,ni->n", left, left) < 30.0 ** 2)
    order = [i for i in np.argsort(np.where(near, np.abs(dz), np.inf)) if near[i]]
    return [(float(base[2] + dz[i]), poses[i, cols]) for i in order[:max_tries]]


def _posed(pose, cols, x) -> np.ndarray:
    """Poses ``(len(x), dof)``: ``pose`` with the joints ``cols`` (the first ``x.shape[1]``) set to ``x``."""
    out = np.repeat(pose[None], len(x), axis=0)
    out[:, cols[:x.shape[1]]] = x
    return out


def _in_limits(nominal, pose) -> bool:
    limits = np.array(nominal.limits_deg)
    return bool(np.all(pose >= limits[:, 0]) and np.all(pose <= limits[:, 1]))


def _aim(nominal, joint, pose0, base, offset_mm, free, *, min_lateral_mm, max_length_mm, min_lever_mm=300.0,
         start=None, start_length=None, near=None):
    """Pose (the ``free`` joints) putting the joint's axis ``offset_mm`` from the base ball, across
    the lever, with the base ball beside the arm on the ball's side, the ball clear of the axis
    and the link a kit length. Newton from ``start`` (a previous pose) if given, else from the
    best points of a coarse grid over the first two free joints (``near`` first, if given). With ``start`` (a previous
    pose, with its link ``start_length``) Newton first tries to keep that link.

    Returns (pose, link length) or None when no such pose exists.
    """
    cols = [nominal.joint_index(j) for j in free]
    poses_of = lambda x: _posed(pose0, cols, x)  # noqa: E731

    def usable(pose):
        _, lateral, length, rho = _set_up_batch(nominal, joint, pose[None], base, offset_mm)
        if not _in_limits(nominal, pose):
            return False
        return lateral[0] >= min_lateral_mm and length[0] <= max_length_mm + 100.0 and rho[0] >= min_lever_mm

    kit = _kit_lengths()
    kit = kit[kit <= max_length_mm]

    def finish(x2):
        length = _set_up_batch(nominal, joint, poses_of(x2[None]), base, offset_mm)[2][0]
        for target in kit[np.argsort(np.abs(kit - length))][:3]:
            x3 = _newton(lambda x: _set_up_batch(nominal, joint, poses_of(x), base, offset_mm, target)[0],
                         np.r_[x2, pose0[cols[2]]])
            if x3 is not None and usable(poses_of(x3[None])[0]):
                return poses_of(x3[None])[0], float(target)
        return None

    two = lambda x: _set_up_batch(nominal, joint, poses_of(x), base, offset_mm)[0]  # noqa: E731
    if start is not None:  # a small correction: keep the link, move the arm
        x = _newton(lambda y: _set_up_batch(nominal, joint, poses_of(y), base, offset_mm, start_length)[0],
                    start[cols])
        if x is not None and usable(poses_of(x[None])[0]):
            return poses_of(x[None])[0], float(start_length)
    t, o = np.meshgrid(np.arange(-180.0, 180.0, 10.0), np.arange(-90.0, 91.0, 10.0), indexing="ij")
    grid = np.c_[t.ravel(), o.ravel()]
    err, lateral, length, rho = _set_up_batch(nominal, joint, poses_of(grid), base, offset_mm)
    ok = (lateral >= min_lateral_mm) & (length <= max_length_mm + 100.0) & (rho >= min_lever_mm)
    cost = np.where(ok, np.einsum("ni,ni->n", err, err), np.inf)
    if near is not None:  # a pose known to nearly fit goes first
        grid, cost = np.vstack([near, grid]), np.r_[0.0, cost]
    found = []
    for i in np.argsort(cost, kind=None if near is None else "stable")[:4]:
        if not cost[i] < 300.0 ** 2:  # half a grid step misses by < 100 mm; this is hopeless
            break
        x = _newton(two, grid[i])
        if x is not None and usable(poses_of(x[None])[0]):
            found.append((_set_up_batch(nominal, joint, poses_of(x[None]), base, offset_mm)[2][0], x))
    for _, x in sorted(found, key=lambda c: c[0]):
        result = finish(x)
        if result is not None:
            return result
    return None


def _jogged(nominal, joint, pose, base, offset_mm, free, length_mm):
    """``pose`` with the ``free`` joints moved so that the ball is ``length_mm`` from the believed base
    ball (same axis offset), or None where no pose within the joint limits does it."""
    cols = [nominal.joint_index(j) for j in free]
    x = _newton(lambda y: _set_up_batch(nominal, joint, _posed(pose, cols, y), base, offset_mm, length_mm)[0],
                pose[cols])
    out = None if x is None else _posed(pose, cols, x[None])[0]
    return out if out is not None and _in_limits(nominal, out) else None


#: Jogs (mm along the link) tried when the link does not fit after a long base-ball move: the
#: 12 mm travel leaves about +-4 mm around a probe, so 6 mm steps leave no gap.
JOG_MM = (6.0, -6.0, 12.0, -12.0, 18.0, -18.0, 24.0, -24.0, 30.0, -30.0)


def _seated_probe(source, joint, pose, length, link, probe_deg, jog_at, **move_kw):
    """The placement probe at ``pose``, or, when the link does not fit there (the base ball is more
    than the travel away from where it is believed, as after a long move), at the first pose
    jogged along the link by :data:`JOG_MM` where it does — as an operator jogs the arm until the
    bar seats. ``jog_at(length)`` gives the jogged pose or None. Returns (probe run, its pose, jog mm)."""
    k = source.nominal.joint_index(joint)
    tried = []
    for jog in (0.0, *JOG_MM):
        at = pose if jog == 0.0 else jog_at(length + jog)
        if at is None:
            continue
        try:
            return source.joint_move(at, joint, [at[k] - probe_deg, at[k] + probe_deg], link=link,
                                     **move_kw), at, jog
        except OutOfTravelError as exc:
            tried.append(f"{jog:+g} mm: {exc}")
    raise OutOfTravelError(f"the {joint} sweep's link does not seat within {max(JOG_MM):g} mm of the "
                           f"believed base ball; tried " + "; ".join(tried[:3])
                           + (f" (and {len(tried) - 3} more)" if len(tried) > 3 else ""))


def _locate_base(nominal, run, joint, pose):
    """Base-ball position from a sweep: ``L^2 - |p|^2 = -2 p.b + k`` (linear), b in the plane."""
    point, axis, _, _ = _axis_geometry(nominal, joint, pose)
    length = run.reading_mm + LinkSetting.from_dict(run.meta["link"]).length_offset_mm
    rel = nominal.tool_position_mm(run.q_deg) - point
    e1 = rel[0] - (rel[0] @ axis) * axis
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(axis, e1)
    p = np.c_[rel @ e1, rel @ e2]
    design = np.c_[-2.0 * p, np.ones(len(p))]
    b1, b2, k = np.linalg.lstsq(design, length ** 2 - (p ** 2).sum(1), rcond=None)[0]
    h = np.sqrt(max(k - b1 ** 2 - b2 ** 2, 0.0))
    return point + b1 * e1 + b2 * e2 + h * axis


def joint_sweep(source, joint: str, range_deg, base_ball_mm, *, free=None, sensitivity_mm_per_deg: float = 0.16,
                min_lateral_mm: float = 150.0, max_length_mm: float = 1000.0, speed_deg_s: float = 2.0,
                interval_s: float = 0.01, tolerance_mm: float = 0.5, max_placements: int = 4,
                probe_deg: float = 6.0, zero_change_deg: float = 0.0, **estimate_kw) -> JointSweepTest:
    """Set the arm up beside the base ball, sweep one joint forward and back, estimate its gear error.

    Set-up: with the other joints held the ball turns on a circle of radius ``rho`` about the
    joint's axis. A base ball ``D`` from that axis (across the lever) and ``h`` beside the ball's
    plane sees ``dL/dq = rho D sin(phi) / L``, so ``D = s L / rho`` gives the wanted sensitivity
    ``s`` (0.16 mm/deg: a 50 deg sweep changes the length by ~7 mm, inside the 12 mm travel, and
    0.005 deg of gear error shows as 0.8 µm); a longer sweep gets a smaller ``s``, so that the
    length change stays within 70 % of the travel (``TRAVEL_FRACTION``). Rather than carry the tripod to the joint (an
    operator misplaces a 700 mm move by many millimetres, which the 12 mm gauge cannot take),
    the robot aims the axis at the base ball with its ``free`` joints (default: theta, the other
    arm joint and beta, the latter setting the link to a kit length). When no pose can bring the
    axis there (W's axis is always at shoulder height) the base ball is moved straight down or
    up to the axis height: the error of that move lies across the link, so it changes the
    sensitivity but not the length. Where the lever never lies level there (a short arm whose
    shoulder axis sits low, an elbow whose axis stays above the base ball) the base ball goes to
    the height a grid of poses serves best instead; the probes correct what that move misses. Short probe sweeps then locate the base ball (a linear fit,
    as in gamma centring) and the set-up is corrected until within ``tolerance_mm``. A long move
    can miss by more than the travel (a few per cent of 400 mm is 8 mm): where the link does not
    seat for a probe, the arm is jogged along the link in 6 mm steps until it does
    (:data:`JOG_MM`), as an operator would.

    ``base_ball_mm`` is where the procedure believes the base ball is. The result's
    ``base_ball_mm`` is where it is believed to be afterwards.

    The gear turns with the physical shaft, so the estimate is keyed to the shaft's angle in the
    frame of a reference zero: the commanded angle plus ``zero_change_deg``, the change of this
    joint's zero applied since that reference (0 when the sweep runs at the reference zero, as
    :func:`~ballbar_lab.procedures.contouring.find_u_zero` runs it). A compensation then reads
    it at ``q + a`` for a circle run with the zero changed by ``a``.

    Examples
    --------
    >>> from ballbar_lab.model.errormodel import ErrorModel, GearError
    >>> from ballbar_lab.procedures.source import virtual_source
    >>> from ballbar_lab.virtual.simulate import default_base_ball_mm
    >>> errors = ErrorModel(gear={"U": GearError((72.0,), (0.005,), (30.0,))}, backlash_deg={"U": 0.0015})
    >>> t = joint_sweep(virtual_source(2, errors=errors), "U", (-24.0, 28.0), default_base_ball_mm(),
    ...                 speed_deg_s=4.0)
    >>> e = t.estimate
    >>> print(np.round(e.orders, 1), round(e.amplitude_deg[0] * 1000, 1), round(e.backlash_deg * 1000, 1))
    [72.] 5.0 1.4
    """
    nominal = source.nominal
    lo, hi = (float(v) for v in finite_array(range_deg, "range_deg", shape=(2,)))
    if not hi - lo >= 3.0:
        raise InputError(f"range_deg must span at least 3 deg, got {lo:g}..{hi:g}")
    k = nominal.joint_index(joint)
    if free is None:
        shoulder, elbow = circle_joints(nominal)
        other = elbow if joint == shoulder else shoulder
        free = (nominal.role("base"), other, nominal.role("wrist_bend"))
    pose0 = np.zeros(nominal.dof)
    for j, v in nominal.tool_down_deg().items():  # start from the circle test's wrist pose
        pose0[nominal.joint_index(j)] = v
    pose0[k] = 0.5 * (lo + hi)
    # a long sweep (an arm whose circle turns the joint ~100 deg) must still fit the travel: the
    # length changes by at most s * span, kept to TRAVEL_FRACTION of the travel
    s_mm_deg = min(positive(sensitivity_mm_per_deg, "sensitivity_mm_per_deg"),
                   TRAVEL_FRACTION * Transducer().travel_mm / (hi - lo))
    s = s_mm_deg * 180.0 / np.pi
    belief = finite_array(base_ball_mm, "base_ball_mm", shape=(3,)).copy()
    start = belief.copy()
    axis_z = _axis_geometry(nominal, joint, pose0)[0][2]
    opts = dict(min_lateral_mm=min_lateral_mm, max_length_mm=max_length_mm)

    def aim(base, offset, start=None, start_length=None):
        """(pose, length, base the pose is for): as the base ball is, else at the axis height,
        else at a height some pose reaches (an arm whose lever never lies level)."""
        aimed = _aim(nominal, joint, pose0, base, offset, free, start=start, start_length=start_length, **opts)
        if aimed is None:
            base = np.array([base[0], base[1], axis_z + offset])
            aimed = _aim(nominal, joint, pose0, base, offset, free, start=start, start_length=start_length,
                         **opts)
        if aimed is None:  # the axis never reaches that height: a height some pose can serve
            for height, near in _reachable_heights(nominal, joint, pose0, base, offset, free, **opts):
                there = np.array([base[0], base[1], height])
                aimed = _aim(nominal, joint, pose0, there, offset, free, start=start, start_length=start_length,
                             near=near, **opts)
                if aimed is not None:
                    base = there
                    break
        if aimed is None:
            raise InputError(f"no pose of {free} sets up a {joint} sweep at the base ball "
                             f"({np.round(base, 1).tolist()} mm)")
        return aimed[0], aimed[1], base

    offset = s * 900.0 / 700.0  # D for a typical link and lever; settled below
    pose = length = None
    for _ in range(6):
        pose, length, target = aim(belief, offset, pose, length)
        new = s * length / _axis_geometry(nominal, joint, pose)[3]
        if abs(new - offset) <= 0.05 * offset:
            break
        offset = new
    moved = bool(np.any(target != belief))
    if moved:  # the axis stays at shoulder height: bring the base ball to a height it serves (a vertical move)
        source.move_base_ball(target - belief)
        belief = target
    link = link_for(length)
    placements, jogs = [], []
    for _ in range(max_placements):
        probe, pose, jog = _seated_probe(
            source, joint, pose, length, link, probe_deg,
            lambda to, b=belief: _jogged(nominal, joint, pose, b, offset, free, to),
            speed_deg_s=speed_deg_s, interval_s=interval_s, procedure="joint_sweep", purpose="placement")
        if jog:
            jogs.append(jog)
        found = _locate_base(nominal, probe, joint, pose)
        placements.append(found - belief)
        if np.linalg.norm(found - belief) <= tolerance_mm:
            break
        belief = found
        if moved:  # restore the base ball's height against the axis: a short, accurate move
            step = np.array([0.0, 0.0, target[2] - belief[2]])
            source.move_base_ball(step)
            belief = belief + step
        pose, length, _ = aim(belief, offset, pose, length)
        link = link_for(length)
    else:
        raise InputError(f"the {joint} sweep set-up did not settle within {tolerance_mm} mm "
                         f"after {max_placements} probes")
    run = source.joint_move(pose, joint, [lo, hi, lo], link=link, speed_deg_s=speed_deg_s, interval_s=interval_s,
                            procedure="joint_sweep", purpose="gear", joint_range_deg=[lo, hi])
    lengths_mm = run.reading_mm + LinkSetting.from_dict(run.meta["link"]).length_offset_mm
    shaft_deg = run.column(f"q_deg.{joint}") + float(zero_change_deg)  # the reference zero's frame
    est = estimate_gear(shaft_deg, lengths_mm, joint=joint, **estimate_kw)
    if moved:  # put the base ball back where it was
        source.move_base_ball(start - belief)
        belief = start.copy()
    msg = (f"base ball {offset:.1f} mm off the {joint} axis, link {length:.3f} mm, pose "
           f"{', '.join(f'{j}={pose[nominal.joint_index(j)]:.2f}' for j in free)} deg, "
           f"{len(placements)} probe(s){f', base ball moved to height {target[2]:.1f} mm and back' if moved else ''}"
           f"{''.join(f', jogged {j:+g} mm along the link to seat it' for j in jogs)}; "
           f"{est.message}")
    return JointSweepTest(joint, run, est, belief, tuple(placements), msg)


def circle_joint_sweeps(source, centre_mm, radius_mm: float = 200.0, *, joints=None,
                        fixed_deg=None, margin_deg: float = 3.0, **sweep_kw) -> dict:
    """:func:`joint_sweep` of each of ``joints`` over the range a circle test moves it.

    The range is that of the programmed circle about ``centre_mm`` (the controller's IK with the
    other joints at ``fixed_deg``), widened by ``margin_deg`` at both ends. The sweeps run in
    the order given, each starting from where the previous one left its belief of the base
    ball. Returns ``{joint: JointSweepTest}``; ``sweep_kw`` goes to :func:`joint_sweep`.
    """
    nominal = source.nominal
    centre = finite_array(centre_mm, "centre_mm", shape=(3,))
    angle = np.arange(0.0, 360.0, 1.0)
    joints = circle_joints(nominal)[::-1] if joints is None else joints  # elbow first
    fixed = nominal.tool_down_deg() if fixed_deg is None else dict(fixed_deg)
    q_circle = circle_joint_angles(nominal, angle, centre, radius_mm, joints=circle_joints(nominal), fixed_deg=fixed)
    belief, out = centre.copy(), {}
    for j in joints:
        col = nominal.joint_index(j)
        range_deg = (q_circle[:, col].min() - margin_deg, q_circle[:, col].max() + margin_deg)
        out[j] = joint_sweep(source, j, range_deg, belief, **sweep_kw)
        belief = out[j].base_ball_mm
    return out
