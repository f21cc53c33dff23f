"""Synchronising real records: measured angles when there are positions, time stamps when there are times.

An imported record (``ballbar-lab import``) comes in two kinds:

* **positions** (points files): every sample already has its measured angle. With time stamps the
  angular speed ``|d angle / dt|`` separates motion from standstill; without them the angular
  step per sample does. Stationary stretches (speed below ``stationary_fraction`` of the 95th
  percentile speed for at least ``min_stop`` intervals) are cut off, and the contour is the
  longest moving stretch; when samples were cut, its best-fit plane and polar record are fitted
  again to the contour alone (standstills would weigh the plane towards their ends).
* **lengths** (time + length): the contour lies between the feed moves, found where the length
  changes faster than 20 times its noise allows over ``window_s`` (noise from the median
  absolute first difference), and near the set length. Its samples get angles from their **time
  stamps** (constant angular speed over the planned sweep), never from their sample numbers, so
  a logging gap or jitter does not bend the angles. A candidate whose length scatters no more
  than twice the noise is a stationary stretch and is refused as a contour.

Every result says which way it went (``method``) and what it cut (``message``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError, NoContourError

__all__ = ["RecordContour", "contour_of_record", "synchronise_record"]


@dataclass(frozen=True, eq=False)
class RecordContour:
    """The contour of a record: samples ``start..end`` (inclusive), their angles and how."""

    start: int
    end: int
    angle_deg: np.ndarray
    radius_mm: np.ndarray
    method: str
    stationary: tuple
    message: str

    def __repr__(self) -> str:
        return f"RecordContour({self.method}, samples {self.start}-{self.end}: {self.message})"


def _runs(mask: np.ndarray):
    """(start, end) inclusive index pairs of the True runs of ``mask``."""
    edges = np.diff(np.r_[0, mask.astype(int), 0])
    return list(zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1))


def _measured(angle, t, stationary_fraction, min_stop):
    step = np.abs(np.diff(angle))
    rate = step if t is None else step / np.maximum(np.diff(t), 1e-12)
    if rate.size == 0 or np.percentile(rate, 95) <= 0:
        raise NoContourError("the record is stationary: the measured angle does not change; "
                             "no contour to analyse")
    still = rate < stationary_fraction * np.percentile(rate, 95)
    stops = [(a, b) for a, b in _runs(still) if b - a + 1 >= min_stop]
    moving = np.ones(rate.size, dtype=bool)
    for a, b in stops:
        moving[a:b + 1] = False
    spans = [(a, b + 1) for a, b in _runs(moving)]           # interval runs -> sample ranges
    if not spans:
        raise NoContourError("the record is stationary throughout; no contour to analyse")
    start, end = max(spans, key=lambda ab: abs(angle[ab[1]] - angle[ab[0]]))
    where = [(f"{t[a]:.2f}-{t[b + 1]:.2f} s" if t is not None else f"samples {a}-{b + 1}") for a, b in stops]
    how = "measured angles" + (" (speed from time stamps)" if t is not None else " (step per sample)")
    return start, end, how, tuple(where)


def _from_times(t, length, set_length, sweep, start_deg, direction, window_s, near_mm, contour_s):
    dt = np.median(np.diff(t))
    if contour_s is not None:
        t0, t1 = contour_s
        idx = np.flatnonzero((t >= t0) & (t <= t1))
        if idx.size < 5:
            raise InputError(f"contour_s {t0:g}-{t1:g} s holds {idx.size} samples; widen it")
        a, b, stops, note = int(idx[0]), int(idx[-1]), (), "contour window given"
    else:
        noise = 1.4826 * np.median(np.abs(np.diff(length) - np.median(np.diff(length)))) / np.sqrt(2)
        k = max(2, int(round(window_s / max(dt, 1e-12))))
        if length.size <= k + 5:
            raise NoContourError(f"the record has {length.size} samples, too few to find a contour")
        slope = np.abs(length[k:] - length[:-k]) / np.maximum(t[k:] - t[:-k], 1e-12)
        limit = max(20.0 * noise * np.sqrt(2) / (k * dt), 0.05)
        feed = np.zeros(length.size, dtype=bool)
        for i in np.flatnonzero(slope > limit):
            feed[i:i + k + 1] = True
        pieces = [(a, b) for a, b in _runs(~feed) if b - a >= 4]
        still = lambda a, b: np.std(length[a:b + 1]) <= 2.0 * noise + 1e-12  # noqa: E731  (noise only)
        stops = tuple(f"{t[a]:.2f}-{t[b]:.2f} s" for a, b in pieces if still(a, b))
        near = [(a, b) for a, b in pieces if abs(np.median(length[a:b + 1]) - set_length) <= near_mm]
        if not near:
            raise NoContourError(f"no stretch of the record stays within {near_mm:g} mm of the set length "
                                 f"{set_length:.4f} mm; pass --set-length-mm or --contour-s START:END")
        a, b = max(near, key=lambda ab: t[ab[1]] - t[ab[0]])
        if still(a, b):
            raise NoContourError(f"the stretch {t[a]:.2f}-{t[b]:.2f} s is stationary (length scatter "
                                 f"{np.std(length[a:b + 1]) * 1000:.2f} um, at the noise level "
                                 f"{noise * 1000:.2f} um); it is not a contour - pass --contour-s "
                                 "START:END if the machine moved")
        lo, hi = length[a:b + 1].min() - 3 * noise, length[a:b + 1].max() + 3 * noise
        while a > 0 and lo <= length[a - 1] <= hi:
            a -= 1
        while b < length.size - 1 and lo <= length[b + 1] <= hi:
            b += 1
        note = f"feed moves faster than {limit:.3g} mm/s cut"
    sign = 1.0 if direction == "ccw" else -1.0
    angle = start_deg + sign * sweep * (t[a:b + 1] - t[a]) / (t[b] - t[a])
    gaps = int(np.sum(np.diff(t[a:b + 1]) > 3 * dt))
    how = "time stamps (constant angular speed over the planned sweep), not sample numbers"
    msg = f"{note}; contour {t[a]:.2f}-{t[b]:.2f} s" + (f"; {gaps} logging gap(s) bridged by time" if gaps else "")
    return a, b, angle, how, stops, msg


def contour_of_record(run, *, stationary_fraction: float = 0.05, min_stop: int = 3, window_s: float = 0.1,
                      near_mm: float = 0.5, contour_s=None) -> RecordContour:
    """Find the contour of an imported record and give its samples angles (see the module text).

    Parameters
    ----------
    run : Run
        An imported circle run: ``angle_deg`` + ``radius_mm`` (positions), or ``time_s`` +
        ``length_mm`` with the planned sweep in ``meta["imported"]`` (lengths).
    stationary_fraction, min_stop :
        Positions: a stationary interval moves slower than this fraction of the 95th-percentile
        speed; a stationary stretch has at least ``min_stop`` such intervals.
    window_s, near_mm :
        Lengths: the slope window, and how near the set length the contour must stay.
    contour_s : (float, float), optional
        Lengths: the contour's time window, instead of finding it.

    Raises
    ------
    NoContourError
        The record is stationary, or no stretch near the set length, or the only candidate is a
        stationary stretch.

    Examples
    --------
    >>> from ballbar_lab.files.run import Run
    >>> t = np.arange(0.0, 12.0, 0.5)
    >>> angle = np.r_[np.zeros(4), np.linspace(0.0, 90.0, 16), np.full(4, 90.0)]   # still, turn, still
    >>> run = Run.from_columns({"time_s": t, "angle_deg": angle, "radius_mm": np.full(t.size, 300.0)},
    ...                        procedure="circle", nominal_radius_mm=300.0, imported={"format": "points"})
    >>> c = contour_of_record(run)
    >>> c.method, c.start, c.end, c.stationary
    ('measured angles (speed from time stamps)', 4, 19, ('0.00-2.00 s', '9.50-11.50 s'))

    """
    meta = run.meta.get("imported", {})
    if run.angle_deg is not None and run.radius_mm is not None:
        angle, t = run.angle_deg, run.time_s
        start, end, how, stops = _measured(angle, t, stationary_fraction, min_stop)
        msg = (f"samples {start}-{end} of {len(run)}" + (f"; stationary {', '.join(stops)} cut" if stops else
                                                        "; no stationary stretch"))
        start, end = int(start), int(end)
        return RecordContour(start, end, angle[start:end + 1].copy(), run.radius_mm[start:end + 1].copy(),
                             how, stops, msg)
    if run.time_s is None or run.length_mm is None:
        raise InputError("a record needs angle_deg + radius_mm (positions) or time_s + length_mm "
                         "(lengths); import the file with ballbar-lab import")
    set_length = float(meta.get("set_length_mm", run.meta["nominal_radius_mm"]))
    a, b, angle, how, stops, msg = _from_times(
        run.time_s, run.length_mm, set_length, float(meta.get("sweep_deg", 360.0)),
        float(meta.get("start_deg", 0.0)), meta.get("direction", "ccw"), window_s, near_mm, contour_s)
    if stops:
        msg += f"; stationary {', '.join(stops)} not taken"
    return RecordContour(int(a), int(b), angle, run.length_mm[a:b + 1].copy(), how, stops, msg)


def synchronise_record(run, **kw):
    """The contour of an imported record as a synchronised circle Run (``sync`` in the sidecar)."""
    from ..files.run import Run

    c = contour_of_record(run, **kw)
    table = {name: values[c.start:c.end + 1] for name, values in run.arrays.items()}
    table["angle_deg"], table["radius_mm"] = c.angle_deg, c.radius_mm
    message = c.message
    if {"x_mm", "y_mm", "z_mm"} <= set(table) and c.end + 1 - c.start < len(run):
        _replane(table, run.meta.get("imported", {}).get("plane", {}))
        message += "; plane refitted to the contour"
    meta = dict(run.meta)
    meta["sync"] = {"method": c.method, "start": c.start, "end": c.end, "message": message}
    return Run(table, meta), c


def _replane(table, plane: dict) -> None:
    """Best-fit plane, in-plane axes (kept close to the import's) and polar record of the contour."""
    from ..files.points import polar_about

    p = np.column_stack([table["x_mm"], table["y_mm"], table["z_mm"]])
    mean = p.mean(axis=0)
    n = np.linalg.svd(p - mean, full_matrices=False)[2][2]
    old_e1 = np.asarray(plane.get("e1", [1.0, 0.0, 0.0]), dtype=float)
    old_e2 = np.asarray(plane.get("e2", [0.0, 1.0, 0.0]), dtype=float)
    e1 = old_e1 - (old_e1 @ n) * n
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(n, e1)
    if e2 @ old_e2 < 0:
        n, e2 = -n, -e2
    rel = p - mean
    q = np.c_[rel @ e1, rel @ e2]
    angle, radius, _ = polar_about(q)
    table["angle_deg"], table["radius_mm"] = angle, radius
    table["u_mm"], table["v_mm"], table["out_of_plane_mm"] = q[:, 0], q[:, 1], rel @ n
