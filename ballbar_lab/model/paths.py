"""Test paths and sampling plans: circles with tangential approach and exit, joint moves.

Sampling (docs/method.md, Sampling and synchronisation)::

    T = 2·π·R·60 / F          contouring time [s], R link length [mm], F feed rate [mm/min]
    interval = T / N           and interval ≥ the counter's minimum read interval

A circle path runs along a tangent line into the start point, round the arc, and out along the
tangent at the end, at constant feed rate. Its points are in the base frame (mm).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._checks import finite_array, is_whole, positive
from ..errors import InputError, PlanError

# The circle test's held joints are the robot's: ``robot.roles.tool_down_deg``
# (:meth:`~ballbar_lab.model.robot.RobotModel.tool_down_deg`); its pair the shoulder/elbow roles.


@dataclass(frozen=True)
class SamplingPlan:
    """How often to read the gauge during one circle.

    Examples
    --------
    >>> plan = sampling_plan(200, 1000, 3600)
    >>> round(plan.contour_time_s, 3), round(plan.interval_s * 1e3, 2)
    (75.398, 20.94)
    """

    link_length_mm: float
    feedrate_mm_min: float
    n_samples: int
    contour_time_s: float
    interval_s: float
    min_read_interval_s: float

    @property
    def rate_hz(self) -> float:
        return 1.0 / self.interval_s


def sampling_plan(link_length_mm: float, feedrate_mm_min: float, n_samples: int,
                  min_read_interval_s: float = 1e-3) -> SamplingPlan:
    """Contouring time and sample interval for a circle; raises PlanError below the read interval."""
    radius = positive(link_length_mm, "link_length_mm")
    feed = positive(feedrate_mm_min, "feedrate_mm_min")
    if not is_whole(n_samples, 2):
        raise InputError(f"n_samples must be an integer ≥ 2, got {n_samples!r}")
    n = int(n_samples)
    contour_time = 2.0 * np.pi * radius * 60.0 / feed
    interval = contour_time / n
    if interval < min_read_interval_s:
        most = int(contour_time / min_read_interval_s)
        if most < 2:  # no sample count helps: the circle is over before two readings
            raise PlanError(f"feedrate_mm_min {feed:g} is too fast: one circle of {radius:g} mm lasts "
                            f"{contour_time * 1e3:.3g} ms, less than two read intervals of "
                            f"{min_read_interval_s * 1e3:.3f} ms; lower the feed rate")
        raise PlanError(f"sample interval {interval * 1e3:.3f} ms is below the minimum read interval "
                        f"{min_read_interval_s * 1e3:.3f} ms: lower the feed rate or take fewer samples "
                        f"(at most {most})")
    return SamplingPlan(radius, feed, n, contour_time, interval, float(min_read_interval_s))


@dataclass(frozen=True)
class CirclePath:
    """A circle about ``centre_mm`` in the plane spanned by ``basis`` (rows e1, e2), angles from e1
    towards e2; ``sweep_deg`` > 0 runs counter-clockwise (seen with e1 right and e2 up)."""

    centre_mm: np.ndarray
    radius_mm: float
    basis: np.ndarray
    start_deg: float = 0.0
    sweep_deg: float = 360.0
    approach_mm: float = 40.0

    def __post_init__(self):
        object.__setattr__(self, "centre_mm", finite_array(self.centre_mm, "centre_mm", shape=(3,)))
        basis = finite_array(self.basis, "basis", shape=(2, 3))
        if abs(basis[0] @ basis[1]) > 1e-9 or not np.allclose(np.linalg.norm(basis, axis=1), 1.0):
            raise InputError("basis rows must be orthonormal")
        object.__setattr__(self, "basis", basis)
        positive(self.radius_mm, "radius_mm")
        if self.sweep_deg == 0 or abs(self.sweep_deg) > 720:
            raise InputError(f"sweep_deg must be non-zero and within ±720, got {self.sweep_deg}")
        if self.approach_mm < 0:
            raise InputError(f"approach_mm must be ≥ 0, got {self.approach_mm}")

    @property
    def direction(self) -> str:
        return "ccw" if self.sweep_deg > 0 else "cw"

    @property
    def length_mm(self) -> float:
        return 2 * self.approach_mm + self.radius_mm * np.radians(abs(self.sweep_deg))

    def point_at(self, s_mm) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Points ``(N, 3)`` at path distance(s) ``s_mm`` from the start of the approach.

        Also returns the arc angle in degrees (NaN off the arc) and the segment code
        (0 approach, 1 arc, 2 exit).
        """
        s = np.atleast_1d(np.asarray(s_mm, dtype=float))
        arc_len = self.radius_mm * np.radians(abs(self.sweep_deg))
        sense = np.sign(self.sweep_deg)
        segment = np.where(s < self.approach_mm, 0, np.where(s <= self.approach_mm + arc_len, 1, 2))
        theta = np.radians(self.start_deg) + sense * np.clip(s - self.approach_mm, 0, arc_len) / self.radius_mm
        cos, sin = np.cos(theta), np.sin(theta)
        along = sense * np.where(segment == 0, s - self.approach_mm,
                                 np.where(segment == 2, s - self.approach_mm - arc_len, 0.0))
        x = self.radius_mm * cos - along * sin       # radial plus tangent, in the plane
        y = self.radius_mm * sin + along * cos
        angle = np.where(segment == 1, np.degrees(theta), np.nan)
        points = self.centre_mm + x[:, None] * self.basis[0] + y[:, None] * self.basis[1]
        return points, angle, segment


def circle_path(centre_mm, radius_mm: float, basis, *, start_deg: float = 0.0, sweep_deg: float = 360.0,
                approach_mm: float = 40.0) -> CirclePath:
    """A circle test path with tangential approach and exit lines of ``approach_mm`` each."""
    return CirclePath(np.asarray(centre_mm, dtype=float), float(radius_mm), np.asarray(basis, dtype=float),
                      float(start_deg), float(sweep_deg), float(approach_mm))


def timed_path(path: CirclePath, plan: SamplingPlan, *, dwell_s: float = 0.5):
    """Time stamps and path points sampled at the plan's interval, robot moving at the plan's feed.

    The recording starts ``dwell_s`` before the robot moves and ends ``dwell_s`` after it stops.
    Returns ``time_s (N,)``, ``points_mm (N, 3)``, ``angle_deg (N,)`` (NaN off the arc), ``segment (N,)``.
    """
    speed = plan.feedrate_mm_min / 60.0
    total = path.length_mm / speed + 2 * dwell_s
    n = int(np.floor(total / plan.interval_s)) + 1
    t = np.arange(n, dtype=float)
    t *= plan.interval_s
    points, angle, segment = np.empty((n, 3)), np.empty(n), np.empty(n, dtype=int)
    for k in range(0, n, PATH_BLOCK):  # in blocks: the temporaries of point_at stay in cache
        s = np.clip((t[k:k + PATH_BLOCK] - dwell_s) * speed, 0.0, path.length_mm)
        points[k:k + PATH_BLOCK], angle[k:k + PATH_BLOCK], segment[k:k + PATH_BLOCK] = path.point_at(s)
    return t, points, angle, segment


#: Samples per block of :func:`timed_path`: its temporaries stay under 64 KiB (see
#: :data:`~ballbar_lab.model.kinematics.POINT_BLOCK` for why that matters at 10**7 samples).
PATH_BLOCK = 2048


def joint_move(q_start_deg, joint_index: int, angles_deg, *, speed_deg_s: float, interval_s: float,
               dwell_s: float = 0.5) -> tuple[np.ndarray, np.ndarray]:
    """A single-joint move through ``angles_deg`` waypoints at constant speed, sampled in time.

    Used for gamma turns and joint sweeps. Returns ``time_s (N,)`` and commanded ``q_deg (N, dof)``.
    """
    q0 = finite_array(q_start_deg, "q_start_deg", ndim=1)
    way = finite_array(angles_deg, "angles_deg", ndim=1, min_len=2)
    positive(speed_deg_s, "speed_deg_s")
    positive(interval_s, "interval_s")
    if not 0 <= joint_index < q0.size:
        raise InputError(f"joint_index {joint_index} is not a joint of a {q0.size}-joint pose")
    travel = np.concatenate([[0.0], np.cumsum(np.abs(np.diff(way)))])
    if travel[-1] == 0:
        raise PlanError("angles_deg must move the joint")
    total = travel[-1] / speed_deg_s + 2 * dwell_s
    t = np.arange(int(np.floor(total / interval_s)) + 1) * interval_s
    moved = np.clip((t - dwell_s) * speed_deg_s, 0.0, travel[-1])
    q = np.tile(q0, (t.size, 1))
    q[:, joint_index] = np.interp(moved, travel, way)
    return t, q
