"""Analysis of circle data: least-squares circle, error band, shape, and the U-axis zero sweep.

A synchronised circle is a polar record about the base ball: ``angle_deg`` in the circle's own
plane coordinates (x away from the robot, z up; angle from e1 towards e2) and ``radius_mm``, the
measured link length. The set-up (centring) error is the first harmonic of that record; it is
removed in software by the least-squares circle (LSC), and everything else is read about the LSC
centre (docs/method.md, "Circle analysis").

The U-axis sweep lives in :mod:`ballbar_lab.analysis.usweep` and is re-exported here.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._checks import finite_array, is_whole, positive, same_length
from ..errors import FitError, InputError
from .fit import fit_circle
from .polar import (CIRCLE_CONDITION_LIMIT, SHAPE_CONDITION_LIMIT, Harmonics, design_condition,
                    shape_harmonics)
from .usweep import SweepWarning, UAxisSweep, u_axis_sweep  # noqa: F401  (re-exported)

__all__ = ["CircleAnalysis", "analyse_circle", "analyse_run", "arc_span_deg", "quadrant_wording",
           "UAxisSweep", "SweepWarning", "u_axis_sweep"]


def _frozen(a, copy: bool = True) -> np.ndarray:
    """Read-only float array; ``copy=False`` freezes an array made here in place."""
    a = np.array(a, dtype=float, copy=True if copy else None)
    a.flags.writeable = False
    return a


def arc_span_deg(angle_deg) -> float:
    """Angular span covered by the samples: 360 minus the largest gap between them.

    A full circle sampled every 0.1° gives 359.9; an arc from 10° to 100° gives 90.
    """
    a = np.mod(finite_array(angle_deg, "angle_deg", ndim=1), 360.0)
    if a.size < 2:
        return 0.0
    # A record's angles run one way, wrapping at most a few times: a merge sort of those few
    # sorted runs is linear, where quicksort is N log N.
    falls = np.count_nonzero(a[1:] < a[:-1])
    if falls > 0.5 * a.size:   # clockwise: the same runs, reversed
        a = a[::-1]
        falls = a.size - 1 - falls - np.count_nonzero(a[1:] == a[:-1])
    a = np.sort(a, kind="stable" if falls <= 64 else "quicksort")
    gaps = np.diff(np.r_[a, a[0] + 360.0])
    return float(360.0 - gaps.max())


def quadrant_wording(long_axis_deg: float, tolerance_deg: float = 2.5) -> str:
    """Where a long diameter at ``long_axis_deg`` (in [0, 180)) lies, in the paper's words."""
    d = float(long_axis_deg) % 180.0
    if min(d, 180.0 - d) <= tolerance_deg:
        return "along the x axis"
    if abs(d - 90.0) <= tolerance_deg:
        return "along the z axis"
    return "across the 1st and 3rd quadrants" if d < 90.0 else "across the 2nd and 4th quadrants"


@dataclass(frozen=True, eq=False, repr=False)
class CircleAnalysis:
    """One circle or arc about its least-squares centre.

    ``deviation_mm`` is the radial deviation from the *nominal* circle measured about the LSC
    centre (ISO 230-4's F with a least-squares centre): ``|p - c_lsc| - nominal``;
    ``residuals_mm`` is the same about the LSC itself (``deviation - radius_error``). The band is
    the same for both. ``lsc_angle_deg`` is each sample's angle seen from the LSC centre, the
    abscissa of the harmonics. ``shape_order`` is the highest harmonic order the arc separates
    (:func:`~ballbar_lab.analysis.polar.separable_order`); below 2 the shape terms
    (``second_harmonic_mm``, ``long_axis_deg``) are None, ``quadrants`` says why, and
    ``harmonics`` holds only the separable orders (None when not even order 1 is).
    """

    nominal_radius_mm: float
    angle_deg: np.ndarray
    radius_mm: np.ndarray
    lsc_centre_mm: np.ndarray
    lsc_radius_mm: float
    lsc_angle_deg: np.ndarray
    deviation_mm: np.ndarray
    residuals_mm: np.ndarray
    band_mm: float
    max_deviation_mm: float
    min_deviation_mm: float
    angle_of_max_deg: float
    angle_of_min_deg: float
    harmonics: Harmonics | None
    second_harmonic_mm: float | None
    long_axis_deg: float | None
    quadrants: str
    arc_span_deg: float
    full_circle: bool
    shape_order: int
    message: str

    @property
    def radius_error_mm(self) -> float:
        """LSC radius minus nominal radius (mm)."""
        return self.lsc_radius_mm - self.nominal_radius_mm

    @property
    def set_up_offset_mm(self) -> float:
        """Distance of the LSC centre from the polar origin (the base ball), mm."""
        return float(np.hypot(*self.lsc_centre_mm))

    @property
    def n_samples(self) -> int:
        return int(self.deviation_mm.size)

    def __repr__(self) -> str:
        cx, cz = self.lsc_centre_mm
        axis = "n/a" if self.long_axis_deg is None else f"{self.long_axis_deg:.1f}"
        return (f"CircleAnalysis(lsc_radius_mm={self.lsc_radius_mm:.4f}, lsc_centre_mm=({cx:.4f}, "
                f"{cz:.4f}), band_mm={self.band_mm:.4f}, long_axis_deg={axis}, "
                f"arc_deg={self.arc_span_deg:.1f}, n={self.n_samples})")


def _check_arc(span, r) -> None:
    # An arc whose sagitta is lost in the scatter of the radii does not determine a circle.
    sagitta = float(np.mean(r)) * (1.0 - np.cos(np.radians(min(span, 180.0)) / 2.0))
    if span < 1.0 or sagitta < 10.0 * float(np.std(r)):
        raise FitError(f"an arc of {span:.3g} deg (sagitta {sagitta:.3g} mm, radius scatter "
                       f"{float(np.std(r)):.3g} mm) does not determine a circle: record a longer arc")


def analyse_circle(angle_deg, radius_mm, nominal_radius_mm, *, max_order: int = 8) -> CircleAnalysis:
    """Least-squares circle, radial deviation, error band and (where the arc allows) shape.

    Model and cost::

        p_i = r_i (cos theta_i, sin theta_i)                 polar record about the base ball
        (c, R) = argmin sum (|p_i - c| - R)**2               geometric least-squares circle
        deviation_i = |p_i - c| - R_nominal                  radial deviation about the LSC centre
        band = max(deviation) - min(deviation)
        deviation(phi) ~ sum_k A_k cos(k (phi - phi_k))      harmonics, phi = angle seen from c

    The long diameter of the ellipse-like shape is ``phi_2`` folded into [0, 180). Harmonics are
    fitted only up to the order the arc separates: the condition number of the harmonic design
    at the sample angles must stay at or below 10 (:func:`~ballbar_lab.analysis.polar.separable_order`,
    docs/importers.md "Partial arcs"). On a full circle that is ``max_order``; an arc shorter than
    about 210 deg gets no ellipse and no long axis (a circle-only analysis, said in ``message``);
    an arc the circle itself cannot be fitted to (condition of orders 0-1 above 1000, about 14 deg)
    is refused.

    Parameters
    ----------
    angle_deg : (N,) array_like
        Angles of the samples in the circle's plane coordinates, degrees (any start, may run
        beyond 360 or backwards).
    radius_mm : (N,) array_like
        Measured radius (absolute link length) of each sample, mm.
    nominal_radius_mm : float
        Programmed radius, mm.
    max_order : int
        Highest harmonic order fitted on a full circle (default 8).

    Returns
    -------
    CircleAnalysis

    Raises
    ------
    InputError
        Bad arrays, unequal lengths, fewer than 5 samples, non-positive radius or nominal.
    FitError
        The samples do not determine a circle (all at one angle, or an arc too short).

    Examples
    --------
    >>> th = np.arange(0.0, 360.0, 1.0)
    >>> r = 200.01 + 0.003 * np.cos(2 * np.radians(th - 135.0)) + 0.05 * np.cos(np.radians(th - 30.0))
    >>> a = analyse_circle(th, r, 200.0)
    >>> print(round(a.lsc_radius_mm, 4), round(a.band_mm * 1000, 1), round(a.long_axis_deg, 1))
    200.01 6.0 135.0
    >>> a.quadrants
    'across the 2nd and 4th quadrants'
    >>> arc = analyse_circle(np.arange(0.0, 61.0, 12.0), np.full(6, 200.0), 200.0)
    >>> round(arc.arc_span_deg, 1), arc.long_axis_deg, arc.quadrants
    (60.0, None, 'not determined: a 60.0 deg arc cannot separate the ellipse from the circle')
    """
    th_deg = finite_array(angle_deg, "angle_deg", ndim=1)
    r = finite_array(radius_mm, "radius_mm", ndim=1)
    same_length("angle_deg", th_deg, "radius_mm", r)
    nominal = positive(nominal_radius_mm, "nominal_radius_mm")
    if th_deg.size < 5:
        raise InputError(f"angle_deg needs at least 5 samples, got {th_deg.size}")
    if np.any(r <= 0):
        raise InputError("radius_mm must be positive lengths")
    if not is_whole(max_order, 2):
        raise InputError(f"max_order must be an integer >= 2, got {max_order!r}")
    span = arc_span_deg(th_deg)
    circle_cond = design_condition(th_deg, 1)
    if circle_cond > CIRCLE_CONDITION_LIMIT:
        raise FitError(f"a {span:.2f} deg arc of {th_deg.size} samples cannot determine a circle "
                       f"(condition {circle_cond:.3g} > {CIRCLE_CONDITION_LIMIT:g}); measure an arc of "
                       "about 15 deg or more")
    _check_arc(span, r)
    # Few N-length arrays at a time (a run may hold 10**7 samples): built and reused in place.
    points = np.empty((th_deg.size, 2))
    th = np.radians(th_deg)
    np.multiply(r, np.cos(th), out=points[:, 0])
    np.sin(th, out=th)
    np.multiply(r, th, out=points[:, 1])
    del th
    fit = fit_circle(points, "geometric")
    centre, lsc_radius, fit_message = fit.centre_mm, float(fit.radius_mm), fit.message
    del fit   # its residuals are recomputed below about the same centre
    points -= centre
    dist = np.hypot(points[:, 0], points[:, 1])
    phi = np.arctan2(points[:, 1], points[:, 0])
    del points
    np.degrees(phi, out=phi)
    dev = dist - nominal
    dist -= lsc_radius   # now the residuals about the LSC
    full = span >= 355.0
    notes = [f"LSC {fit_message}"]
    order, h = shape_harmonics(phi, dev, int(max_order))   # separable_order, then harmonics
    if order >= 2:
        k2 = h.orders.index(2)
        second, long_axis = float(h.amplitude_mm[k2]), float(h.phase_deg[k2] % 180.0)
        quadrants = quadrant_wording(long_axis)
        if order < max_order:
            notes.append(f"arc of {span:.1f} deg: harmonics to order {order} only (design condition "
                         f"<= {SHAPE_CONDITION_LIMIT:g})")
    else:
        second = long_axis = None
        quadrants = f"not determined: a {span:.1f} deg arc cannot separate the ellipse from the circle"
        notes.append(f"arc of {span:.1f} deg: circle only - ellipse, long axis and harmonics left out "
                     f"(design condition of order 2 above {SHAPE_CONDITION_LIMIT:g})")
    i_max, i_min = int(np.argmax(dev)), int(np.argmin(dev))
    band = float(dev[i_max] - dev[i_min])
    return CircleAnalysis(
        nominal_radius_mm=nominal, angle_deg=_frozen(th_deg), radius_mm=_frozen(r),
        lsc_centre_mm=_frozen(centre), lsc_radius_mm=lsc_radius,
        lsc_angle_deg=_frozen(phi, copy=False), deviation_mm=_frozen(dev, copy=False),
        residuals_mm=_frozen(dist, copy=False), band_mm=band,
        max_deviation_mm=float(dev[i_max]), min_deviation_mm=float(dev[i_min]),
        angle_of_max_deg=float(th_deg[i_max]), angle_of_min_deg=float(th_deg[i_min]),
        harmonics=h, second_harmonic_mm=second, long_axis_deg=long_axis, quadrants=quadrants,
        arc_span_deg=span, full_circle=full, shape_order=int(order), message="; ".join(notes))


def analyse_run(run, **kw) -> CircleAnalysis:
    """:func:`analyse_circle` of a synchronised circle Run (columns ``angle_deg``, ``radius_mm``)."""
    if getattr(run, "angle_deg", None) is None or getattr(run, "radius_mm", None) is None:
        raise InputError("analyse_run needs a synchronised circle Run with angle_deg and radius_mm "
                         "(synchronise raw readings first)")
    return analyse_circle(run.angle_deg, run.radius_mm, run.meta["nominal_radius_mm"], **kw)
