"""Synchronisation: find the circle in a series of link lengths and give each sample its angle.

The circle is found between its tangent entry and exit by :func:`find_contour` (the rule is in
:mod:`ballbar_lab.analysis.tangent`, docs/method.md §3). Angles are spread uniformly between the
refined tangent points::

    angle_i = start_deg + sign * sweep_deg * (i - start_exact) / (end_exact - start_exact)

:func:`synchronise` does this on a recorded Run and checks the contour against the planned sample
count when one is given.

Example
-------
>>> import numpy as np
>>> s = np.arange(-40.0, 41.0)
>>> L = np.concatenate([np.hypot(200.0, s[s < 0]), np.full(360, 200.0), np.hypot(200.0, s[s > 0])])
>>> c = find_contour(L, 200.0, slope_threshold_mm=0.002)
>>> assign_angles(c)[[0, -1]].round(3).tolist()
[0.0, 360.0]
"""

from __future__ import annotations

import numpy as np

from .._checks import positive
from ..errors import InputError, NoContourError
from ..files.run import Run
from .fit import fit_circle
from .tangent import SYNC_WINDOW_MM, Contour, find_contour, reading_noise_mm, slope_threshold_for

__all__ = ["Contour", "find_contour", "assign_angles", "synchronise", "slope_threshold_for",
           "reading_noise_mm", "PLANNED_SLOPE_FRACTION", "SYNC_WINDOW_MM"]

#: Slope threshold as a fraction of the path per sample (:func:`slope_threshold_for`) for
#: circles with a plan: the crossing falls 0.06 R before the tangent point, in the inner half of
#: the 2 mm window where the tangent-point refinement accepts it, and above the slope of 0.01 deg
#: of gear error with a period of a few degrees of joint travel (about 0.035 of the path per sample).
PLANNED_SLOPE_FRACTION = 0.06


def _direction_sign(direction) -> int:
    if direction in ("ccw", "CCW", 1, +1):
        return 1
    if direction in ("cw", "CW", -1):
        return -1
    raise InputError(f"direction must be 'ccw' (+1) or 'cw' (-1), got {direction!r}")


def assign_angles(contour: Contour, start_deg: float = 0.0, sweep_deg: float = 360.0,
                  direction="ccw") -> np.ndarray:
    """Angles (deg) of samples ``contour.start .. contour.end``, spread uniformly over the sweep.

    The tangent points ``start_exact`` and ``end_exact`` map to ``start_deg`` and
    ``start_deg ± sweep_deg`` (``direction`` "ccw" adds, "cw" subtracts).

    Examples
    --------
    >>> c = Contour(10, 14, 10.0, 14.0, 0.001)
    >>> assign_angles(c, sweep_deg=360.0).tolist()
    [0.0, 90.0, 180.0, 270.0, 360.0]
    """
    if not isinstance(contour, Contour):
        raise InputError(f"contour must be a Contour, got {type(contour).__name__}")
    sign = _direction_sign(direction)
    sweep = positive(sweep_deg, "sweep_deg")
    if not np.isfinite(start_deg):
        raise InputError(f"start_deg must be finite, got {start_deg!r}")
    span = contour.end_exact - contour.start_exact
    if span <= 0:
        raise InputError("contour spans no samples")
    i = np.arange(contour.start, contour.end + 1, dtype=float)
    return float(start_deg) + sign * sweep * (i - contour.start_exact) / span


def _vertex(length, approx, side, delta_mm, n_circle):
    """Tangent point at one end from the straight approach (side -1) or exit (+1) line alone.

    On a straight line run at ``delta_mm`` per sample, ``L_i^2 = delta^2 (i - j0)^2 + rho^2``:
    linear in (i, 1) once ``delta^2 i^2`` is taken off, so the tangent point (the line's point
    nearest the base ball) is ``j0 = -b / (2 delta^2)`` with ``b`` the slope. Uses the line's
    samples between 0.05 mm and 2 mm above the circle next to that end; None with fewer than 3.
    """
    i = np.arange(length.size, dtype=float)
    a = int(round(approx))
    on_circle = length[a + 3:a + 3 + n_circle] if side < 0 else length[max(a - 2 - n_circle, 0):a - 2]
    if on_circle.size < 3:
        return None
    rise = length - np.median(on_circle)
    near = (rise > 0.05) & (rise < 2.0)
    run = np.flatnonzero(near & ((i < a) if side < 0 else (i > a)))
    gaps = np.flatnonzero(np.diff(run) > 1)
    if gaps.size:  # only the contiguous stretch of the line next to this end
        run = run[gaps[-1] + 1:] if side < 0 else run[:gaps[0] + 1]
    if run.size < 3:
        return None
    y = length[run] ** 2 - delta_mm ** 2 * i[run] ** 2
    b = np.polyfit(i[run], y, 1)[0]
    return float(-b / (2.0 * delta_mm ** 2))


def _planned(length, contour, nominal, expected, start_deg, sweep_deg, direction, window_mm):
    """The contour checked against the planned ``expected`` sample intervals on the arc.

    Within a sample of the plan it stands. Otherwise both tangent points are found again from
    the approach and exit lines (:func:`_vertex`); if those agree with the plan they are used,
    else each of the sync's two ends is tried with the other placed from the plan, and the one
    whose polar points fit a circle best (smallest residual std) is kept.
    """
    if abs((contour.end_exact - contour.start_exact) - expected) <= 1.0:
        return contour
    delta = np.radians(sweep_deg) * nominal / expected     # path per sample, mm
    n_circle = int(expected / 36) + 3
    s0 = _vertex(length, contour.start_exact, -1, delta, n_circle)
    s1 = _vertex(length, contour.end_exact, +1, delta, n_circle)
    if s0 is not None and s1 is not None and abs(s1 - s0 - expected) <= 1.0:
        cands = [(s0, s1)]
    else:
        cands = [(a, a + expected) for a in (contour.start_exact, contour.end_exact - expected)]
    best = None
    for a, b in cands:
        if a < 0 or b > length.size - 1:
            continue
        c = Contour(int(round(a)), int(round(b)), float(a), float(b), contour.threshold_mm,
                    contour.message + "; tangent points checked against the planned sample count")
        th = np.radians(assign_angles(c, start_deg, sweep_deg, direction))
        r = length[c.start:c.end + 1]
        rms = float(np.std(fit_circle(np.c_[r * np.cos(th), r * np.sin(th)]).residuals_mm))
        if best is None or rms < best[0]:
            best = (rms, c)
    if best is not None:
        return best[1]
    span = contour.end_exact - contour.start_exact
    if span < 0.9 * expected:
        raise NoContourError(
            f"the contour found spans {span:.0f} of the planned {expected:.0f} samples "
            f"({contour.message}): the record stops short of the planned arc, or the set-up "
            f"offset or the shape leaves the sync window of {window_mm:g} mm about the nominal "
            "radius; record the whole circle, centre the base ball and repeat")
    return contour


def synchronise(run: Run, slope_threshold_mm: float, nominal_mm: float | None = None, *,
                window_mm: float = SYNC_WINDOW_MM, start_deg: float = 0.0, sweep_deg: float = 360.0,
                direction="ccw", length_offset_mm: float | None = None,
                expected_samples: float | None = None, trim_deg: float = 0.0,
                **find_options) -> Run:
    """Turn a recorded run into a synchronised circle Run (``angle_deg``, ``radius_mm``).

    The radius is the absolute link length: the run's ``length_mm`` column, or
    ``reading_mm + length_offset_mm`` (the offset ``L - r`` of the link setting; taken from the
    sidecar's ``link`` entry when not given). ``nominal_mm``
    defaults to the sidecar's ``nominal_radius_mm``. ``time_s`` and ``q_deg.*`` columns of the
    circle samples are kept; the sidecar gains ``"sync"`` with the contour found.

    With ``expected_samples`` (the planned sample intervals on the arc, ``N |sweep| / 360`` for
    N samples per turn) a contour more than a sample off the plan is re-found from the approach
    and exit lines, or placed from the plan at the end that fits a circle best::

        L_i^2 - delta^2 i^2 = b i + c   on a tangent line (delta = path per sample)
        tangent point j0 = -b / (2 delta^2)
        choice: min std(|p_i - c| - R) of the geometric circle fit to the polar points

    A tangent point read from the lengths is uncertain by about ``dev'(0) / delta`` samples (a
    few for an ellipse of 1 mm), so ``trim_deg > 0`` drops the samples less than ``trim_deg``
    from either tangent point (``trim_deg = 0`` keeps the contour as found).

    Raises
    ------
    InputError
        No length column and no offset, no nominal radius, bad ``expected_samples`` or
        ``trim_deg``.
    NoContourError
        See :func:`find_contour`; also with ``expected_samples`` when the contour is far (over
        10 %) shorter than planned and the plan cannot place it within the record.

    Examples
    --------
    >>> s = np.arange(-40.0, 41.0)
    >>> L = np.concatenate([np.hypot(200.0, s[s < 0]), np.full(360, 200.0), np.hypot(200.0, s[s > 0])])
    >>> raw = Run.from_columns({"time_s": np.arange(L.size) * 0.01, "reading_mm": L - 190.0},
    ...                        procedure="raw", nominal_radius_mm=200.0)
    >>> c = synchronise(raw, 0.002, length_offset_mm=190.0, expected_samples=359.0, trim_deg=2.0)
    >>> len(c), c.meta["sync"]["start"], round(float(c.angle_deg[0]), 2)
    (356, 40, 2.01)
    """
    if not isinstance(run, Run):
        raise InputError(f"run must be a Run, got {type(run).__name__}")
    if length_offset_mm is None and run.length_mm is None and run.reading_mm is not None \
            and isinstance(run.meta.get("link"), dict):
        from ..model.link import LinkSetting  # the sidecar's link setting: L = reading + offset
        length_offset_mm = LinkSetting.from_dict(run.meta["link"]).length_offset_mm
    if run.length_mm is not None and length_offset_mm is None:
        length = run.length_mm
    elif run.reading_mm is not None and length_offset_mm is not None:
        length = run.reading_mm + float(length_offset_mm)
    else:
        raise InputError("synchronise needs a run with a length_mm column, or reading_mm and "
                         "length_offset_mm (or a 'link' setting in the sidecar); columns: "
                         f"{run.columns}")
    if nominal_mm is None:
        nominal_mm = run.meta.get("nominal_radius_mm")
        if nominal_mm is None:
            raise InputError("give nominal_mm, or a run whose sidecar has nominal_radius_mm")
    sweep = positive(sweep_deg, "sweep_deg")
    trim = float(trim_deg)
    if not np.isfinite(trim) or trim < 0 or 2.0 * trim >= sweep:
        raise InputError(f"trim_deg must be ≥ 0 and less than half the sweep ({sweep:g} deg), "
                         f"got {trim_deg!r}")
    contour = find_contour(length, nominal_mm, slope_threshold_mm, window_mm, **find_options)
    if expected_samples is not None:
        expected = positive(expected_samples, "expected_samples")
        contour = _planned(length, contour, float(nominal_mm), expected, start_deg, sweep,
                           direction, float(window_mm))
    angle = assign_angles(contour, start_deg, sweep, direction)
    rows = np.arange(contour.start, contour.end + 1)
    if trim > 0:   # angles run from the tangent points: cut those within trim of either
        turned = _direction_sign(direction) * (angle - float(start_deg))
        keep = (turned >= trim) & (turned <= sweep - trim)
        angle, rows = angle[keep], rows[keep]
    columns = {"angle_deg": angle, "radius_mm": length[rows]}
    for name in run.columns:
        if name == "time_s" or name.startswith("q_deg."):
            columns[name] = run.column(name)[rows]
    meta = dict(run.meta, procedure="circle", nominal_radius_mm=float(nominal_mm))
    meta["sync"] = {"start": contour.start, "end": contour.end,
                    "start_exact": contour.start_exact, "end_exact": contour.end_exact,
                    "slope_threshold_mm": contour.threshold_mm, "window_mm": float(window_mm),
                    "start_deg": float(start_deg), "sweep_deg": sweep, "trim_deg": trim,
                    "expected_samples": None if expected_samples is None else float(expected_samples),
                    "direction": "ccw" if _direction_sign(direction) > 0 else "cw",
                    "source_samples": len(run), "message": contour.message}
    return Run.from_columns(columns, **meta)
