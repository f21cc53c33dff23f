"""Backlash on a circle: where each joint reverses, and the steps the deviation shows there.

Along a circle W and U each reverse direction twice (the paper's robot: 26.6°, 157.0°, 206.6°,
323.5°). The controller's commanded angles give those points exactly (sign changes of
``dq/dt``, from the inverse kinematics of the programmed path). A joint with backlash ``w`` lags
``w/2`` behind its motor while moving and holds still through a reversal, so its error changes
by ``w`` (sign of the motion before the reversal) within a short dead zone after it; the link
length then steps by that change times the joint's radial sensitivity ``u . J_j``.

Detection fits, in a window about each predicted reversal and for every candidate step position
near it, a local cubic plus a step with its own change of slope, and keeps the best position::

    dev(x) ~ c0 + c1 x + c2 x**2 + c3 x**3 + H(x - x_s) (h + g (x - x_s))     x in time order

A step is reported when ``|h| >= z_threshold * std(h)`` and ``|h| >= min_size_sigma * max(noise,
local rms)``, where the noise is the per-sample reading noise from second differences and the
local rms what the window's fit leaves (larger than the noise where, e.g., uncompensated gear
error is not a cubic), and when its sign is that of backlash (otherwise it is noted but not
reported). The size is then refined with the shape backlash gives a step (its dead zone).

Where a reversal cannot be looked at (too few samples in its window, or the record ends inside
it) :func:`find_step` raises :class:`~ballbar_lab.errors.FitError` saying so, and
:func:`backlash_steps` keeps that reason in the step's ``note`` (``looked=False``) instead of
dropping the reversal silently.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._checks import finite_array, positive, same_length
from .compensation import radial_sensitivity_mm_per_deg
from ..errors import FitError, InputError
from ..model.wrist_geometry import circle_joints

__all__ = ["reversal_angles", "noise_mm", "find_step", "BacklashStep", "BacklashResult", "backlash_steps"]


def _turning_points(x: np.ndarray) -> np.ndarray:
    """Fractional sample positions where a sampled smooth curve turns (parabola through 3 points)."""
    moving = np.flatnonzero(np.diff(x) != 0)
    if moving.size < 2:
        return np.zeros(0)
    d = np.sign(np.diff(x)[moving])
    flips = np.flatnonzero(d[1:] != d[:-1])
    out = []
    for f in flips:
        i = moving[f + 1]  # x[i] is the extreme sample (the step after it goes the other way)
        lo, hi = max(i - 1, 0), min(i + 1, x.size - 1)
        y0, y1, y2 = x[lo], x[i], x[hi]
        den = y0 - 2.0 * y1 + y2
        out.append(i + (0.5 * (y0 - y2) / den if den != 0 and hi - lo == 2 else 0.0))
    return np.array(out, dtype=float)


def reversal_angles(angle_deg, q_cmd_deg, joint_names, joints=None) -> dict:
    """Angles (deg) at which each joint's commanded angle reverses along a record.

    Parameters
    ----------
    angle_deg : (N,) array_like
        Angle of each sample, in time order.
    q_cmd_deg : (N, dof) array_like
        Commanded joint angles of the same samples.
    joint_names : sequence of str
        Names of the ``q_cmd_deg`` columns.
    joints : sequence of str, optional
        Joints to report (default: every one).

    Returns
    -------
    dict
        joint -> (k,) array of angles, in time order.

    Examples
    --------
    >>> th = np.arange(0.0, 360.0, 0.5)
    >>> q = np.c_[10 * np.sin(np.radians(th - 30.0)), th * 0]
    >>> print(np.round(reversal_angles(th, q, ("W", "U"))["W"], 3))
    [120. 300.]
    """
    angle = finite_array(angle_deg, "angle_deg", ndim=1)
    q = finite_array(q_cmd_deg, "q_cmd_deg", ndim=2)
    names = tuple(joint_names)
    if q.shape[1] != len(names):
        raise InputError(f"q_cmd_deg has {q.shape[1]} columns for {len(names)} joint names")
    same_length("angle_deg", angle, "q_cmd_deg", q)
    out = {}
    index = np.arange(angle.size, dtype=float)
    for j in (names if joints is None else joints):
        if j not in names:
            raise InputError(f"unknown joint {j!r}; joints are {names}")
        pos = _turning_points(q[:, names.index(j)])
        out[j] = np.interp(pos, index, angle)
    return out


def noise_mm(deviation_mm) -> float:
    """Per-sample noise of a record from its second differences (robust: median absolute)."""
    d = finite_array(deviation_mm, "deviation_mm", ndim=1, min_len=5)
    d2 = np.diff(d, 2)
    return float(1.4826 * np.median(np.abs(d2 - np.median(d2))) / np.sqrt(6.0))


def find_step(angle_deg, deviation_mm, at_deg: float, *, window_deg: float = 5.0,
              search_deg: float = 1.5, lead_deg: float = 0.5):
    """Best step near ``at_deg``: ``(angle_deg, size_mm, std_mm, local_rms_mm)``.

    Candidates run from ``lead_deg`` before to ``search_deg`` after ``at_deg`` in the direction
    of travel (the backlash dead zone delays the step); the fit window is ``window_deg`` each
    side.

    Raises
    ------
    FitError
        Why the step cannot be looked for: the record covers less than half the window on one
        side of ``at_deg``, or fewer than 16 samples (8 each side of every candidate) fall in
        the window.
    """
    angle = finite_array(angle_deg, "angle_deg", ndim=1)
    dev = finite_array(deviation_mm, "deviation_mm", ndim=1)
    same_length("angle_deg", angle, "deviation_mm", dev)
    window = positive(window_deg, "window_deg")
    step = np.diff(angle)
    travel = (np.sign(step.mean()) if step.size else 0.0) or 1.0  # one sample: no direction to read
    x = (angle - float(at_deg)) * travel
    inside = np.flatnonzero(np.abs(x) <= window)
    if inside.size < 16:
        raise FitError(f"{inside.size} samples within {window:g} deg of {at_deg:.1f} deg; a step fit needs "
                       "16 (8 each side): sample the circle more densely or widen window_deg")
    if x[inside].min() > -0.5 * window or x[inside].max() < 0.5 * window:
        side = "before" if x[inside].min() > -0.5 * window else "after"
        raise FitError(f"the record ends within {0.5 * window:g} deg {side} {at_deg:.1f} deg (the reversal); "
                       "run the circle on past it")
    xw, yw = x[inside], dev[inside]
    base = np.c_[np.ones_like(xw), xw / window, (xw / window) ** 2, (xw / window) ** 3]
    cand = np.sort(xw)
    cand = 0.5 * (cand[1:] + cand[:-1])
    cand = cand[(cand >= -lead_deg) & (cand <= search_deg)]
    best = None
    for xs in cand:
        after = xw > xs
        if after.sum() < 8 or (~after).sum() < 8:
            continue
        a = np.c_[base, after, after * (xw - xs) / window]
        ata = a.T @ a
        coef = np.linalg.solve(ata, a.T @ yw)
        res = yw - a @ coef
        rss = float(res @ res)
        if best is None or rss < best[0]:
            best = (rss, xs, coef, ata)
    if best is None:
        raise FitError(f"fewer than 8 samples on one side of every candidate step near {at_deg:.1f} deg; "
                       "sample the circle more densely")
    rss, xs, coef, ata = best
    s2 = rss / max(xw.size - 6, 1)
    std = float(np.sqrt(s2 * np.linalg.inv(ata)[4, 4]))
    return float(at_deg + xs * travel), float(coef[4]), std, float(np.sqrt(s2))


def _template_step(angle, dev, x, sens, turn, before, width, window_deg, iterations=4):
    """Refine a step with the shape backlash gives it: (size_mm, std_mm) of the full step.

    After the reversal the joint holds still until the motor has turned back by ``width``, so
    its error ramps from ``-before*w/2`` to ``+before*w/2`` with the commanded angle; the
    template is that ramp times the joint's radial sensitivity, fitted with a local cubic.
    """
    step = np.diff(angle)
    travel = (np.sign(step.mean()) if step.size else 0.0) or 1.0  # one sample: no direction to read
    xw = (angle - angle[turn]) * travel
    inside = np.flatnonzero(np.abs(xw) <= window_deg)
    xi = xw[inside] / window_deg
    base = np.c_[np.ones_like(xi), xi, xi ** 2, xi ** 3]
    after = inside > turn
    k0 = sens[turn]
    size, std = width * k0 * before, np.inf
    for _ in range(iterations):
        ramp = np.where(after, np.clip(np.abs(x[inside] - x[turn]) / width, 0.0, 1.0), 0.0)
        template = ramp * sens[inside] / k0           # 0 before, ~1 after the dead zone
        a = np.c_[base, template]
        ata = a.T @ a
        coef = np.linalg.solve(ata, a.T @ dev[inside])
        res = dev[inside] - a @ coef
        s2 = (res @ res) / max(inside.size - 5, 1)
        size, std = float(coef[4]), float(np.sqrt(s2 * np.linalg.inv(ata)[4, 4]))
        new = size / (k0 * before)
        if not new > 0:
            break
        converged = abs(new - width) <= 1e-3 * width
        width = new
        if converged:
            break
    return size, std


@dataclass(frozen=True)
class BacklashStep:
    """One predicted reversal of one joint and what the deviation shows there."""

    joint: str
    predicted_deg: float
    angle_deg: float
    size_um: float
    std_um: float
    width_deg: float
    sensitivity_mm_per_deg: float
    detected: bool
    note: str = ""
    looked: bool = True

    @property
    def z(self) -> float:
        return abs(self.size_um) / self.std_um if self.std_um > 0 else float("inf")


@dataclass(frozen=True, eq=False, repr=False)
class BacklashResult:
    """Steps at every predicted reversal; ``width_deg`` is the mean width per joint with a step."""

    steps: tuple
    noise_um: float
    width_deg: dict
    message: str

    @property
    def detected(self) -> tuple:
        return tuple(s for s in self.steps if s.detected)

    def __str__(self) -> str:
        rows = [f"{'joint':>6} {'predicted':>10} {'found':>8} {'step_um':>8} {'width_mdeg':>11} {'z':>6}  detected"]
        for s in self.steps:
            if not s.looked:
                rows.append(f"{s.joint:>6} {s.predicted_deg:10.2f} {'-':>8} {'-':>8} {'-':>11} {'-':>6}  "
                            f"not looked at: {s.note}")
                continue
            rows.append(f"{s.joint:>6} {s.predicted_deg:10.2f} {s.angle_deg:8.2f} {s.size_um:8.2f} "
                        f"{s.width_deg * 1000:11.3f} {s.z:6.1f}  {'yes' if s.detected else 'no'}"
                        + (f"  ({s.note})" if s.note else ""))
        rows.append(f"noise {self.noise_um:.3f} um per sample; {self.message}")
        return "\n".join(rows)

    def __repr__(self) -> str:
        found = ", ".join(f"{s.joint}@{s.angle_deg:.1f}: {s.size_um:.1f} um" for s in self.detected)
        return f"BacklashResult({found or 'no steps'}; noise {self.noise_um:.2f} um)"


def backlash_steps(angle_deg, deviation_mm, q_cmd_deg, nominal, centre_mm, *, joints=None,
                   window_deg: float = 5.0, search_deg: float = 1.5, min_size_sigma: float = 1.5,
                   z_threshold: float = 5.0, noise=None) -> BacklashResult:
    """Predict each joint's reversals along a circle and measure the step at each.

    Parameters
    ----------
    angle_deg : (N,) array_like
        Sample angles of the circle, time order (as synchronised).
    deviation_mm : (N,) array_like
        Radial deviation of the same samples (e.g. ``analyse_circle(...).deviation_mm``, or the
        deviation after gear compensation), mm.
    q_cmd_deg : (N, dof) array_like
        Commanded joint angles of the samples (the run's ``q_deg`` columns, or
        :func:`ballbar_lab.analysis.compensation.circle_joint_angles`).
    nominal : RobotModel
        The controller's model (for the radial sensitivity at each reversal).
    centre_mm : (3,) array_like
        Programmed circle centre, mm.
    joints : sequence of str
        Joints to examine.
    window_deg, search_deg : float
        Fit half-window and how far after the reversal a step may fall.
    min_size_sigma, z_threshold : float
        A reported step is at least ``min_size_sigma`` times the per-sample noise (or the local
        fit's rms, if larger) and ``z_threshold`` times its own standard error.
    noise : float, optional
        Per-sample noise in mm (default: from the second differences of ``deviation_mm``).

    Returns
    -------
    BacklashResult
        ``steps`` (one :class:`BacklashStep` per predicted reversal: predicted and found angle,
        size in µm, width in joint degrees = size / (sensitivity × direction), detected),
        ``noise_um``, ``width_deg`` {joint: mean width of its detected steps}, ``message``.

    Raises
    ------
    InputError
        Bad arrays or options.

    Examples
    --------
    >>> from ballbar_lab.model.errormodel import ErrorModel
    >>> from ballbar_lab.analysis.compensation import circle_joint_angles
    >>> from ballbar_lab.model.robot import fanuc_like
    >>> arm = fanuc_like()
    >>> centre = arm.tool_position_mm([0, 0, 0, 0, -90, 0])
    >>> angle = np.arange(-10.0, 360.0, 0.1)          # 10 deg of run-up: the play settles
    >>> q = circle_joint_angles(arm, angle, centre, 200.0, fixed_deg={"beta": -90.0})
    >>> ball = ErrorModel(backlash_deg={"U": 0.002}).ball_position_mm(arm, q)
    >>> on = angle >= 0
    >>> dev = np.linalg.norm(ball - centre, axis=1)[on] - 200.0
    >>> res = backlash_steps(angle[on], dev, q[on], arm, centre, noise=0.0003)
    >>> [(s.joint, round(s.predicted_deg, 1), round(s.width_deg * 1000, 2)) for s in res.detected]
    [('U', 32.7, 2.0), ('U', 212.7, 2.0)]
    """
    angle = finite_array(angle_deg, "angle_deg", ndim=1)
    dev = finite_array(deviation_mm, "deviation_mm", ndim=1, min_len=16)
    q = finite_array(q_cmd_deg, "q_cmd_deg", shape=(angle.size, nominal.dof))
    same_length("angle_deg", angle, "deviation_mm", dev)
    sigma = noise_mm(dev) if noise is None else positive(noise, "noise")
    if joints is None:
        joints = circle_joints(nominal)
    for j in joints:
        if j not in nominal.joint_names:
            raise InputError(f"joint {j!r} is not a joint of this robot ({', '.join(nominal.joint_names)}); "
                             "pass joints= with its names")
    sens = radial_sensitivity_mm_per_deg(nominal, q, centre_mm)
    index = np.arange(angle.size, dtype=float)
    steps, notes = [], []
    for j in joints:
        col = nominal.joint_index(j)
        x = q[:, col]
        for pos in _turning_points(x):
            predicted = float(np.interp(pos, index, angle))
            i = int(round(pos))
            before = np.sign(x[i] - x[max(i - 5, 0)]) or 1.0
            k = float(np.interp(pos, index, sens[:, col]))
            try:
                where, size, std, local_rms = find_step(angle, dev, predicted, window_deg=window_deg,
                                                        search_deg=search_deg)
            except FitError as why:
                steps.append(BacklashStep(j, predicted, float("nan"), 0.0, float("inf"), 0.0, k, False,
                                          str(why), looked=False))
                notes.append(f"{j} reversal at {predicted:.1f} deg not looked at: {why}")
                continue
            width = size / (k * before) if k != 0 else float("nan")
            if np.isfinite(width) and width > 0:
                size, std = _template_step(angle, dev, x, sens[:, col], i, before, width, window_deg)
                width = size / (k * before)
            # what the local model leaves (e.g. uncompensated gear error) raises the bar with the noise
            significant = abs(size) >= z_threshold * std and abs(size) >= min_size_sigma * max(sigma, local_rms)
            note = ""
            if significant and not width > 0:
                note = "significant step of the wrong sign for backlash"
            steps.append(BacklashStep(j, predicted, float(where), float(size * 1e3), float(std * 1e3),
                                      float(width) if np.isfinite(width) else 0.0, k,
                                      bool(significant and width > 0), note))
    widths = {}
    for j in joints:
        w = [s.width_deg for s in steps if s.joint == j and s.detected]
        if w:
            widths[j] = float(np.mean(w))
    n_det = sum(s.detected for s in steps)
    if not steps:
        notes.append(f"no reversal of {', '.join(joints)} along this record: nothing to look at")
    notes.insert(0, f"{n_det} of {len(steps)} predicted reversals show a backlash step")
    return BacklashResult(tuple(steps), sigma * 1e3, widths, "; ".join(notes))
