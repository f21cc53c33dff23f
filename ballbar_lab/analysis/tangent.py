"""Find the circle in a series of link lengths: tangent entry, circle, tangent exit.

The robot enters and leaves the circle along tangent lines (docs/method.md §3), so near each
tangent point the link length ``L`` approaches the radius quadratically and the per-sample slope
goes linearly to zero. On the circle the slope is only noise, shape and small backlash steps. The
rule::

    ignore samples until |L_j - nominal| <= window_mm                       (first such: i0)
    sigma = reading noise per sample (given, or from the second differences of the readings)
    m = max(smooth, ceil(4 sqrt(2) sigma / threshold))      chord length: chord noise <= threshold/4
    s_j = (L_{j+m} - L_j) / m          chord slope over m samples, at x_j = j + m/2
    entry: first j >= i0 with |s_j| < threshold for `hold` consecutive chords        -> j_in
    exit:  first j > j_in with |s_j| > threshold for `hold` consecutive chords       -> j_out
    a flat segment is the circle only if the lengths fall into it (a tangent approach) or it
    starts at the window's edge, and they rise out of it, it ends at the window's edge or the
    record ends; of several such segments take the longest
    refine each crossing: fit L_i**2 = a + b i + c i**2 (exact on a straight line at any
    sampling density) to the samples on the tangent line next to it, inside the window (those
    before sample j_in - 1, or from j_out + m to where the path stops or turns), and take the
    vertex -b / (2 c) as the tangent point; it must lie after j_in - 1 (before j_out + m), where
    the chords show the path still (already) moving. Fit once more with the line's samples up
    to 2 m from that vertex (they are still on the line; the nearer ones fix the vertex best).
    start and end are the samples nearest the vertices. Without a usable fit (an abrupt,
    non-tangent approach) start = j_in and end = j_out + m - 1 (the last sample before the rise).

The chord length grows with the sampling density, so the rule holds from 10**3 to 10**7 samples
per turn: :func:`slope_threshold_for` scales with the path per sample, and the chord noise
``sigma sqrt(2) / m`` is kept below a quarter of it. A robot standing still inside the window
is flat too, but nothing falls into it from a tangent line and rises out of it, so it is never
taken as the circle. A backlash step of height h raises at most m consecutive chords, by h / m,
so with ``hold > m`` it never ends the contour.

The vertex of a tangent line is the point of the line nearest the base ball: with the base ball
``e`` (mm) off the circle centre along the line it lies ``e / delta`` samples from the true
tangent point (``delta`` the path per sample).

Example
-------
>>> import numpy as np
>>> s = np.arange(-40.0, 41.0)                        # approach along the tangent, mm
>>> approach = np.hypot(200.0, s[s < 0])    # the length falls to the radius
>>> circle = np.full(360, 200.0)
>>> exit_ = np.hypot(200.0, s[s > 0])
>>> L = np.concatenate([approach, circle, exit_])
>>> c = find_contour(L, 200.0, slope_threshold_mm=0.002)
>>> c.start, c.end, c.n_samples
(40, 399, 360)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._checks import finite_array, is_whole, positive
from ..errors import InputError, NoContourError
from ..model._linalg import tall_svd
from ._runs import Holds, false_runs, first_false, last_false, true_runs

#: Readings within this of the nominal length are looked at for the contour (mm).
SYNC_WINDOW_MM = 2.0
_NOISE_SAMPLES = 2 ** 17   # second differences used to estimate the reading noise (a partition of more leaves the cache)
_CHUNK = 1 << 16           # samples per chunk of the slope pass (its temporaries stay in cache)


@dataclass(frozen=True)
class Contour:
    """Where the circle lies in a series: samples ``start`` .. ``end`` inclusive.

    ``start_exact`` and ``end_exact`` are the fractional sample positions of the tangent points
    (equal to start/end when no refinement was possible); ``message`` says how they were found.
    """

    start: int
    end: int
    start_exact: float
    end_exact: float
    threshold_mm: float
    message: str = ""

    @property
    def n_samples(self) -> int:
        return self.end - self.start + 1

    def __repr__(self):
        return (f"Contour(start={self.start}, end={self.end}, n_samples={self.n_samples}, "
                f"exact=({self.start_exact:.2f}, {self.end_exact:.2f}))")


def slope_threshold_for(nominal_mm: float, n_samples: int, fraction: float = 0.03) -> float:
    """A slope threshold (mm per sample) for a circle of ``n_samples`` samples per turn.

    Along the tangent line the slope at a distance ``s`` from the tangent point is ``s·δ/R``
    with ``δ = 2πR/N`` the path per sample; so is every shape feature on the circle, so a
    threshold proportional to ``δ`` works at any sampling density. The default puts the crossing
    ``0.03·R`` before the tangent point, above the slopes of gear and datum effects of a few
    hundredths of a degree; the tangent-point refinement then removes the offset. Below the
    reading noise, :func:`find_contour` lengthens its chords until their noise is a quarter of
    the threshold (its noise floor), so the threshold needs no floor of its own.

    >>> round(slope_threshold_for(200.0, 3600), 4)
    0.0105
    >>> round(slope_threshold_for(200.0, 10 ** 7) * 1e6, 1)       # nm per sample
    3.8
    """
    radius = positive(nominal_mm, "nominal_mm")
    if not is_whole(n_samples, 2):
        raise InputError(f"n_samples must be an integer ≥ 2, got {n_samples!r}")
    return float(fraction) * 2.0 * np.pi * radius / float(n_samples)


def reading_noise_mm(reading_mm) -> float:
    """Reading noise per sample (mm rms) from the second differences of a series.

    ``sigma**2 = mean(d2**2) / 6`` with ``d2_j = L_{j+2} - 2 L_{j+1} + L_j`` over the series (at
    most 2**17 evenly spread, about 0.2 % relative error; the largest 1 % dropped: backlash steps
    and turns). Smooth motion adds its curvature ``δ²/R`` per sample, which only matters where the chords are short anyway.

    >>> rng = np.random.default_rng(0)
    >>> round(reading_noise_mm(200.0 + rng.normal(0.0, 2e-4, 100_000)) * 1e3, 2)
    0.2
    """
    r = np.asarray(reading_mm, dtype=float)
    step = max(1, (r.size - 2) // _NOISE_SAMPLES)
    d2 = r[2::step] - 2.0 * r[1:-1:step] + r[:-2:step]   # samples j = 0, step, 2 step, ...
    if d2.size == 0:
        return 0.0
    sq = d2 * d2
    sq = sq[sq <= np.quantile(sq, 0.99)]
    return float(np.sqrt(sq.mean() / 6.0))


def _chords(r: np.ndarray, m: int, lo: int, hi: int) -> np.ndarray:
    """Slopes per sample of the chords ``j`` in lo..hi-1: ``(r[j + m] - r[j]) / m``."""
    hi = min(hi, r.size - m)
    return (r[lo + m:hi + m] - r[lo:hi]) / m


def _masks(r, nominal, window, m, thr):
    """``near`` (N,): within the window; ``flat`` (N - m,): chord j flatter than the threshold
    with both ends near. Built a cache-sized chunk at a time: no N-sized temporaries (a record
    may hold 10**7 samples)."""
    n = r.size
    near = np.empty(n, dtype=bool)
    flat = np.empty(n - m, dtype=bool)
    for lo in range(0, n, _CHUNK):
        off = r[lo:lo + _CHUNK] - nominal
        np.less_equal(np.abs(off, out=off), window, out=near[lo:lo + _CHUNK])
    for lo in range(0, n - m, _CHUNK):
        chord = _chords(r, m, lo, lo + _CHUNK)
        part = flat[lo:lo + chord.size]
        np.less(np.abs(chord, out=chord), thr, out=part)
        part &= near[lo:lo + chord.size]
        part &= near[lo + m:lo + m + chord.size]
    return near, flat


def _inside(near, m, j) -> bool:
    """Both ends of chord j within the window."""
    return bool(near[j] and near[j + m])


def _first_outside(near, m, j):
    """The first chord i >= j with an end outside the window, or None."""
    first_end = first_false(near, j, near.size - m)
    last_end = first_false(near, j + m, near.size)
    found = [i for i in (first_end, None if last_end is None else last_end - m) if i is not None]
    return min(found, default=None)


def _vertex(length: np.ndarray, lo: int, hi: int, low: float, high: float):
    """Vertex of ``L_i**2 = a + b i + c i**2`` fitted to samples lo..hi-1; None if unusable
    (fewer than 4 samples, not convex, or the vertex outside ``[low, high]``)."""
    if hi - lo < 4:
        return None
    mid, half = 0.5 * (lo + hi - 1), max(0.5 * (hi - 1 - lo), 1.0)
    x = (np.arange(lo, hi) - mid) / half
    y = length[lo:hi] ** 2
    y0 = y.mean()
    design = np.column_stack([np.ones_like(x), x, x * x])
    uty, s, vt = tall_svd(design, y - y0)
    if s[-1] <= 1e-12 * s[0]:
        return None
    _, b, c = vt.T @ (uty / s)
    if not c > 0:
        return None
    root = mid - half * b / (2.0 * c)
    if not np.isfinite(root) or not low <= root <= high:
        return None
    return float(root)


def _check_options(smooth, hold, min_samples, fit_samples, noise_mm):
    for name, value in (("smooth", smooth), ("hold", hold), ("min_samples", min_samples),
                        ("fit_samples", 3 if fit_samples is None else fit_samples)):
        if not is_whole(value, 1):
            raise InputError(f"{name} must be a positive integer, got {value!r}")
    if noise_mm is not None and not (np.isfinite(noise_mm) and noise_mm >= 0):
        raise InputError(f"noise_mm must be a finite number ≥ 0 (mm rms), got {noise_mm!r}")


def find_contour(reading_mm, nominal_mm: float, slope_threshold_mm: float,
                 window_mm: float = SYNC_WINDOW_MM, *, smooth: int = 4, hold: int = 6,
                 fit_samples: int | None = None, min_samples: int = 10,
                 noise_mm: float | None = None) -> Contour:
    """Locate the circle between a tangent entry and a tangent exit (see the module's rule).

    Parameters
    ----------
    reading_mm : array_like, shape (N,)
        Absolute link lengths (or another radial value comparable with ``nominal_mm``), mm.
    nominal_mm : float
        Nominal circle radius, mm.
    slope_threshold_mm : float
        Slope (change per sample, mm) below which the path is on the circle: below the slope
        the tangent path reaches a few samples from the tangent point
        (:func:`slope_threshold_for`). The chords lengthen to keep their noise below it.
    window_mm : float
        Samples farther than this from ``nominal_mm`` are ignored (docs/method.md §3: 2 mm).
    smooth, hold, min_samples : int
        Shortest chord m, consecutive chords needed to change state (``hold`` is raised to
        ``m + 2`` with longer chords, to ride over backlash steps), and the fewest samples a
        contour may have.
    fit_samples : int or None
        Samples used to refine a tangent point (None: all on the tangent line inside the
        window, which averages the noise best).
    noise_mm : float or None
        Reading noise per sample, mm rms (None: :func:`reading_noise_mm` of the readings).

    Returns
    -------
    Contour

    Raises
    ------
    InputError
        Bad arguments.
    NoContourError
        The readings never come within the window, never settle below the threshold, settle
        only where the robot stands still, the threshold is below what the noise allows, or
        the circle found is shorter than ``min_samples``.
    """
    r = finite_array(reading_mm, "reading_mm", ndim=1)
    nominal = positive(nominal_mm, "nominal_mm")
    thr = positive(slope_threshold_mm, "slope_threshold_mm")
    window = positive(window_mm, "window_mm")
    _check_options(smooth, hold, min_samples, fit_samples, noise_mm)
    sigma = reading_noise_mm(r) if noise_mm is None else float(noise_mm)
    m = max(int(smooth), int(np.ceil(4.0 * np.sqrt(2.0) * sigma / thr)))
    hold = max(int(hold), m + 2) if m > smooth else int(hold)
    if r.size < m + hold + 2:
        raise NoContourError(f"only {r.size} readings: too few to find a contour "
                             f"(need more than {m + hold + 1} with chords of {m} samples)")
    if m > r.size // 20:
        raise NoContourError(
            f"slope_threshold_mm={thr:g} is below what the reading noise ({sigma * 1e3:.3g} um "
            f"rms) allows: chords of {m} samples would be needed; pass a larger threshold "
            "(slope_threshold_for) or noise_mm")
    near, flat = _masks(r, nominal, window, m, thr)
    if not near.any():
        closest = float(np.min(np.abs(r - nominal)))
        raise NoContourError(f"the readings never come within window_mm={window:g} of the "
                             f"nominal {nominal:g} mm (closest {closest:.3f} mm away): wrong "
                             "nominal radius, link setting or reading offset?")
    i0 = int(np.argmax(near))
    runs = true_runs(flat)
    entries = Holds(*runs, hold)                        # j with flat[j:j + hold] all true
    exits = Holds(*false_runs(*runs, flat.size), hold)  # ... all false
    if entries.first(i0) is None:
        raise NoContourError(f"the slope never stays below slope_threshold_mm={thr:g} for "
                             f"{hold} chords within the window: no circle in the readings, or "
                             "the threshold is below the noise")
    segments, p = [], i0
    while True:   # flat segments: an entry and the next exit
        j_a = entries.first(p)
        if j_a is None:
            break
        j_b = exits.first(j_a + 1)
        segments.append((j_a, j_b))
        if j_b is None:
            break
        p = j_b
    # The circle is entered from falling lengths or from outside the window, and left by rising
    # ones, out of the window or at the end of the record; a robot standing still inside the
    # window is flat with neither.
    circles = [(a, b) for a, b in segments
               if a > 0 and (_chords(r, m, max(a - hold, 0), a).mean() < 0
                             or not _inside(near, m, a - 1))
               and (b is None or _chords(r, m, b, b + hold).mean() > 0 or not _inside(near, m, b))]
    if not circles:
        raise NoContourError(
            f"the readings settle below slope_threshold_mm={thr:g} in {len(segments)} stretch(es), "
            "but none is entered from a tangent approach (falling lengths) and left by a tangent "
            "exit (rising lengths): the robot stands still there; record the whole circle with "
            "its approach and exit")
    j_in, j_out = max(circles, key=lambda ab: (ab[1] if ab[1] is not None else r.size) - ab[0])
    notes = [] if len(segments) == 1 else [
        f"longest of {len(segments)} flat segments"
        + (f" ({len(segments) - len(circles)} where the robot stands still)"
           if len(circles) < len(segments) else "")]
    if m > smooth:
        notes.append(f"chords of {m} samples for {sigma * 1e3:.3g} um reading noise")
    span = r.size if fit_samples is None else int(fit_samples)

    # Entry: chord j_in - 1 is steep, so the tangent point lies after sample j_in - 1, and the
    # samples up to there, back to where the series entered the window or the robot stood
    # still, are on the approach line.
    before = max(j_in - 1, 0)
    # the line starts after the last i < before with near[i] and near[i + 1] not both true
    out = last_false(near, 0, before + 1) if before else None
    first = 0 if out is None else min(out, before - 1) + 1
    still = entries.last(before)   # where the path stood still before
    if still is not None:
        first = max(first, still + hold + m)
    lo = max(first, j_in - 1 - span)
    root = _vertex(r, lo, j_in, j_in - 1.0, j_in + (j_in - lo))
    if root is not None:   # again with the line's samples up to 2 chords before the vertex
        again = _vertex(r, lo, max(j_in, int(root) - 2 * m), j_in - 1.0, j_in + (j_in - lo))
        root = root if again is None else again
    if root is None:
        start_exact = float(j_in)
        notes.append("entry not tangent-refined")
    else:
        start_exact = root
    start = int(round(start_exact))

    if j_out is None:
        end_exact = float(r.size - 1)
        notes.append("no exit found: the contour runs to the end of the record")
    else:
        # Exit: chord j_out rises, so the tangent point lies before sample j_out + m. The fit
        # stops where the path stops or turns (`hold` flat chords, or leaving the window).
        stop = entries.first(j_out)
        leave = _first_outside(near, m, j_out)
        jf = min([r.size] + [j for j in (stop, leave) if j is not None])
        hi = min(jf, j_out + m + span)
        low = j_out - (hi - j_out)
        root = _vertex(r, j_out + m, hi, low, float(j_out + m))
        if root is not None:
            again = _vertex(r, min(j_out + m, int(root) + 2 * m + 1), hi, low, float(j_out + m))
            root = root if again is None else again
        if root is None:
            end_exact = float(min(j_out + m - 1, r.size - 1))
            notes.append("exit not tangent-refined")
        else:
            end_exact = min(root, float(r.size - 1))
    end = int(round(end_exact))
    if end - start + 1 < min_samples:
        raise NoContourError(f"the contour found has {end - start + 1} samples "
                             f"({start}..{end}), fewer than min_samples={min_samples}")
    return Contour(start, end, float(start_exact), float(end_exact), thr,
                   "; ".join(notes) or "entry and exit refined on the tangent lines")
