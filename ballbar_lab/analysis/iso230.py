"""ISO 230-4 evaluation of circular tests: circular deviation G, radial deviation F, hysteresis H.

Definitions (ISO 230-4, applied to a robot's W–U circle about the base ball)::

    G   circular deviation: the smallest radial separation of two concentric circles enclosing
        the actual path, their centre taken either at the least-squares circle (G_LSC) or where
        that separation is smallest (minimum zone, G_MZ <= G_LSC)
    F   radial deviation: actual minus nominal radius, the nominal path centred either at the
        LSC centre (default) or at the device centre (the base ball, no software centring);
        reported as F_max (largest) and F_min (smallest, usually negative)
    H   circular hysteresis: the largest radial difference between a clockwise and a
        counter-clockwise path of the same circle, both read about one common centre
    G(b) bidirectional circular deviation: G of the two paths taken together

The standard also asks for the conditions of the test to be reported with the values: the
nominal radius, the contouring feed, the contouring direction, the plane and the position of
the centre in the working zone, the start of data capture, and how the data were evaluated
(centre used, compensation, number of points). For a robot this module adds the moving joints
and the held ones. :attr:`Iso230Result.items` carries them, :meth:`Iso230Result.report` prints.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .._checks import finite_array, positive, same_length
from .contour import arc_span_deg
from ..errors import InputError
from .fit import fit_circle, minimum_zone_circle

__all__ = ["Iso230Result", "iso230_4", "iso230_4_run", "Hysteresis", "circular_hysteresis"]


def _polar_points(angle_deg, radius_mm, what=""):
    th = finite_array(angle_deg, f"angle{what}_deg", ndim=1)
    r = finite_array(radius_mm, f"radius{what}_mm", ndim=1)
    same_length(f"angle{what}_deg", th, f"radius{what}_mm", r)
    if th.size < 5:
        raise InputError(f"angle{what}_deg needs at least 5 samples, got {th.size}")
    if np.any(r <= 0):
        raise InputError(f"radius{what}_mm must be positive lengths")
    p = np.empty((th.size, 2))   # built in place: a run may hold 10**7 samples
    t = np.radians(th)
    np.multiply(r, np.cos(t), out=p[:, 0])
    np.sin(t, out=t)
    np.multiply(r, t, out=p[:, 1])
    return th, p


_CHUNK = 1 << 16


def _distance_range(p, centre):
    """(min, max) of ``|p_i - centre|``, a cache-sized chunk of rows at a time (no N-sized copy)."""
    lo, hi = np.inf, -np.inf
    for a in range(0, p.shape[0], _CHUNK):
        block = p[a:a + _CHUNK]
        d = np.hypot(block[:, 0] - centre[0], block[:, 1] - centre[1])
        lo, hi = min(lo, d.min()), max(hi, d.max())
    return float(lo), float(hi)


@dataclass(frozen=True, eq=False, repr=False)
class Iso230Result:
    """ISO 230-4 values of one circular path (mm) and the reporting items."""

    nominal_radius_mm: float
    circular_deviation_lsc_mm: float
    circular_deviation_mz_mm: float
    radial_deviation_max_mm: float
    radial_deviation_min_mm: float
    mean_radial_deviation_mm: float
    f_centre: str
    lsc_centre_mm: np.ndarray
    lsc_radius_mm: float
    mz_centre_mm: np.ndarray
    mz_inner_radius_mm: float
    mz_outer_radius_mm: float
    n_samples: int
    arc_span_deg: float
    items: dict = field(default_factory=dict)
    message: str = ""

    def report(self) -> str:
        """The values with the test conditions, one per line (µm for deviations)."""
        um = 1000.0
        lines = ["ISO 230-4 circular test"]
        lines += [f"  {k}: {v}" for k, v in self.items.items()]
        lines += [f"  circular deviation G (LSC centre): {self.circular_deviation_lsc_mm * um:.2f} um",
                  f"  circular deviation G (minimum zone): {self.circular_deviation_mz_mm * um:.2f} um",
                  f"  radial deviation F max / min ({self.f_centre} centre): "
                  f"{self.radial_deviation_max_mm * um:+.2f} / {self.radial_deviation_min_mm * um:+.2f} um",
                  f"  mean radial deviation (LSC radius - nominal): {self.mean_radial_deviation_mm * um:+.2f} um"]
        return "\n".join(lines)

    def __repr__(self) -> str:
        um = 1000.0
        return (f"Iso230Result(G_lsc={self.circular_deviation_lsc_mm * um:.2f} um, G_mz="
                f"{self.circular_deviation_mz_mm * um:.2f} um, F_max={self.radial_deviation_max_mm * um:+.2f} um, "
                f"F_min={self.radial_deviation_min_mm * um:+.2f} um, n={self.n_samples})")


def iso230_4(angle_deg, radius_mm, nominal_radius_mm, *, f_centre: str = "lsc", feed_mm_min=None,
             direction=None, plane=None, centre_position_mm=None, start_deg=None, joints=None,
             held_deg=None, compensation: str = "none", notes: str = "") -> Iso230Result:
    """ISO 230-4 circular deviation and radial deviation of one circular path.

    Model and cost::

        p_i = r_i (cos theta_i, sin theta_i)                  polar record about the base ball
        c_LSC = argmin sum (|p_i - c| - R)**2                  least-squares circle
        c_MZ  = argmin max_i |p_i - c| - min_i |p_i - c|       minimum zone
        G_X   = max_i |p_i - c_X| - min_i |p_i - c_X|
        F_i   = |p_i - c_F| - R_nominal,  c_F = c_LSC ("lsc") or 0 ("device")

    Parameters
    ----------
    angle_deg, radius_mm : (N,) array_like
        The synchronised path (degrees in the circle's plane coordinates; link length, mm).
    nominal_radius_mm : float
        Programmed radius.
    f_centre : {"lsc", "device"}
        Centre of the nominal path for F.
    feed_mm_min, direction, plane, centre_position_mm, start_deg, joints, held_deg,
    compensation, notes :
        Test conditions to report (any that are None are reported as "not given").

    Returns
    -------
    Iso230Result
        ``circular_deviation_lsc_mm``, ``circular_deviation_mz_mm``, ``radial_deviation_max_mm``,
        ``radial_deviation_min_mm``, ``mean_radial_deviation_mm``, centres and radii, ``items``
        (reporting items), ``message``; :meth:`~Iso230Result.report` prints them.

    Raises
    ------
    InputError
        Bad arrays, unknown ``f_centre``.
    FitError
        The samples do not determine a circle.

    Examples
    --------
    >>> th = np.arange(0.0, 360.0, 1.0)
    >>> r = 200.002 + 0.003 * np.cos(np.radians(3 * th))          # 6 um three-lobed path
    >>> res = iso230_4(th, r, 200.0, feed_mm_min=1000, direction="ccw")
    >>> print(round(res.circular_deviation_lsc_mm * 1e3, 3), round(res.circular_deviation_mz_mm * 1e3, 3),
    ...       round(res.radial_deviation_max_mm * 1e3, 3), round(res.radial_deviation_min_mm * 1e3, 3))
    6.0 6.0 5.0 -1.0
    """
    if f_centre not in ("lsc", "device"):
        raise InputError(f"f_centre must be 'lsc' or 'device', got {f_centre!r}")
    th, p = _polar_points(angle_deg, radius_mm)
    nominal = positive(nominal_radius_mm, "nominal_radius_mm")
    lsc = fit_circle(p, "geometric")
    mz = minimum_zone_circle(p)
    d_lsc = _distance_range(p, lsc.centre_mm)
    d_mz = _distance_range(p, mz.centre_mm)
    d_f = d_lsc if f_centre == "lsc" else _distance_range(p, (0.0, 0.0))
    span = arc_span_deg(th)

    def given(v, fmt=None):
        if v is None:
            return "not given"
        return format(v, fmt) if fmt else v

    cx, cz = lsc.centre_mm
    items = {
        "nominal radius": f"{nominal:g} mm",
        "feed": given(None if feed_mm_min is None else f"{float(feed_mm_min):g} mm/min"),
        "direction": given(direction),
        "plane": given(plane),
        "centre position (base frame)": given(
            None if centre_position_mm is None
            else "(" + ", ".join(f"{v:.3f}" for v in np.ravel(centre_position_mm)) + ") mm"),
        "start of capture": given(None if start_deg is None else f"{float(start_deg):g} deg"),
        "moving joints": given(None if joints is None else ", ".join(joints)),
        "held joints": given(None if held_deg is None else
                             ", ".join(f"{j}={v:g} deg" for j, v in dict(held_deg).items())),
        "points": f"{p.shape[0]} over {span:.1f} deg",
        "centre for G": "least-squares circle and minimum zone",
        "centre for F": "least-squares circle" if f_centre == "lsc" else "device (base ball)",
        "LSC centre offset": f"({cx:+.4f}, {cz:+.4f}) mm",
        "compensation": compensation,
    }
    if notes:
        items["notes"] = notes
    return Iso230Result(
        # max(d - nominal) = max(d) - nominal exactly: rounding is monotonic
        nominal_radius_mm=nominal, circular_deviation_lsc_mm=d_lsc[1] - d_lsc[0],
        circular_deviation_mz_mm=d_mz[1] - d_mz[0], radial_deviation_max_mm=d_f[1] - nominal,
        radial_deviation_min_mm=d_f[0] - nominal, mean_radial_deviation_mm=float(lsc.radius_mm - nominal),
        f_centre=f_centre, lsc_centre_mm=lsc.centre_mm, lsc_radius_mm=float(lsc.radius_mm),
        mz_centre_mm=mz.centre_mm, mz_inner_radius_mm=float(mz.inner_radius_mm),
        mz_outer_radius_mm=float(mz.outer_radius_mm), n_samples=int(p.shape[0]), arc_span_deg=span,
        items=items, message=f"LSC {lsc.message}; MZ {mz.message}")


def iso230_4_run(run, **kw) -> Iso230Result:
    """:func:`iso230_4` of a synchronised circle Run, reporting items taken from its sidecar."""
    if getattr(run, "angle_deg", None) is None or getattr(run, "radius_mm", None) is None:
        raise InputError("iso230_4_run needs a synchronised circle Run with angle_deg and radius_mm")
    path, plan = run.meta.get("path", {}), run.meta.get("plan", {})
    sync = run.meta.get("sync", {})
    fixed = path.get("fixed_deg")
    defaults = dict(feed_mm_min=plan.get("feedrate_mm_min"),
                    direction=path.get("direction", sync.get("direction")),
                    plane="W-U plane (x away from the robot, z up)" if path.get("joints") else None,
                    centre_position_mm=path.get("centre_mm"),
                    start_deg=path.get("start_deg", sync.get("start_deg")),
                    joints=path.get("joints"), held_deg=fixed,
                    notes="simulated data" if run.simulated else "")
    defaults.update(kw)
    return iso230_4(run.angle_deg, run.radius_mm, run.meta["nominal_radius_mm"], **defaults)


@dataclass(frozen=True, eq=False, repr=False)
class Hysteresis:
    """Circular hysteresis of a CW/CCW pair, with the bidirectional circular deviation."""

    circular_hysteresis_mm: float
    angle_of_max_deg: float
    bidirectional_deviation_lsc_mm: float
    bidirectional_deviation_mz_mm: float
    centre_mm: np.ndarray
    angle_grid_deg: np.ndarray
    difference_mm: np.ndarray
    cw: Iso230Result
    ccw: Iso230Result
    message: str

    def __repr__(self) -> str:
        return (f"Hysteresis(H={self.circular_hysteresis_mm * 1000:.2f} um at {self.angle_of_max_deg:.1f} deg, "
                f"G(b)_lsc={self.bidirectional_deviation_lsc_mm * 1000:.2f} um)")


def _on_grid(angle_deg, r, grid, full):
    order = np.argsort(angle_deg)
    a, v = angle_deg[order], r[order]
    if full:
        return np.interp(grid, a, v, period=360.0)
    return np.interp(grid, a, v)


def circular_hysteresis(angle_cw_deg, radius_cw_mm, angle_ccw_deg, radius_ccw_mm, nominal_radius_mm, *,
                        centre: str = "common", **report) -> Hysteresis:
    """ISO 230-4 circular hysteresis H of a clockwise and a counter-clockwise path.

    Model and cost::

        c = argmin over both paths of sum (|p_i - c| - R)**2   ("common"; "device": c = 0)
        rho(phi) = |p - c| as a function of the angle phi seen from c, linear interpolation
        H = max over phi of |rho_ccw(phi) - rho_cw(phi)|,   phi in both paths' angles (overlap only)
        G(b) = max - min of |p - c_X| over both paths, X = common LSC or minimum zone

    Parameters
    ----------
    angle_cw_deg, radius_cw_mm, angle_ccw_deg, radius_ccw_mm : (N,) array_like
        The two paths, angles in the circle's own plane coordinates.
    nominal_radius_mm : float
    centre : {"common", "device"}
        Centre both paths are read about.
    **report :
        Reporting items passed to :func:`iso230_4` for each path.

    Returns
    -------
    Hysteresis
        ``circular_hysteresis_mm``, ``angle_of_max_deg``, ``bidirectional_deviation_lsc_mm``,
        ``bidirectional_deviation_mz_mm``, ``centre_mm``, the difference on its angle grid, and
        the :class:`Iso230Result` of each path.

    Raises
    ------
    InputError
        Bad arrays, unknown ``centre``, or paths that do not overlap.

    Examples
    --------
    >>> th = np.arange(0.0, 360.0, 1.0)
    >>> ccw = 200.0 + 0.002 * np.cos(np.radians(2 * th))
    >>> cw = ccw + 0.0015 * (np.sin(np.radians(th)) > 0)        # 1.5 um on the upper half
    >>> h = circular_hysteresis(th[::-1], cw[::-1], th, ccw, 200.0)
    >>> print(round(h.circular_hysteresis_mm * 1000, 3))
    1.5
    """
    if centre not in ("common", "device"):
        raise InputError(f"centre must be 'common' or 'device', got {centre!r}")
    th1, p1 = _polar_points(angle_cw_deg, radius_cw_mm, "_cw")
    th2, p2 = _polar_points(angle_ccw_deg, radius_ccw_mm, "_ccw")
    nominal = positive(nominal_radius_mm, "nominal_radius_mm")
    both = np.vstack([p1, p2])
    c = fit_circle(both, "geometric").centre_mm if centre == "common" else np.zeros(2)
    polar = []
    for p in (p1, p2):
        rel = p - c
        polar.append((np.degrees(np.arctan2(rel[:, 1], rel[:, 0])) % 360.0, np.hypot(rel[:, 0], rel[:, 1])))
    spans = (arc_span_deg(th1), arc_span_deg(th2))
    full = min(spans) >= 355.0
    grid = np.unique(np.r_[polar[0][0], polar[1][0]])
    if not full:
        lo = max(polar[0][0].min(), polar[1][0].min())
        hi = min(polar[0][0].max(), polar[1][0].max())
        if np.any(np.diff(np.sort(polar[0][0])) > 180) or np.any(np.diff(np.sort(polar[1][0])) > 180):
            raise InputError("partial arcs crossing 0 deg are not supported for hysteresis: "
                             "rotate the angles so each arc lies within [0, 360)")
        grid = grid[(grid >= lo) & (grid <= hi)]
        if grid.size < 2:
            raise InputError("the clockwise and counter-clockwise paths do not overlap")
    diff = _on_grid(*polar[1], grid, full) - _on_grid(*polar[0], grid, full)
    i = int(np.argmax(np.abs(diff)))
    d_lsc = np.hypot(*(both - c).T) if centre == "common" else np.hypot(*(both - fit_circle(both).centre_mm).T)
    mz = minimum_zone_circle(both)
    cw = iso230_4(th1, np.hypot(*p1.T), nominal, direction="cw", **report)
    ccw = iso230_4(th2, np.hypot(*p2.T), nominal, direction="ccw", **report)
    return Hysteresis(
        circular_hysteresis_mm=float(abs(diff[i])), angle_of_max_deg=float(grid[i]),
        bidirectional_deviation_lsc_mm=float(np.ptp(d_lsc)), bidirectional_deviation_mz_mm=float(mz.band_mm),
        centre_mm=np.array(c), angle_grid_deg=grid, difference_mm=diff, cw=cw, ccw=ccw,
        message=f"both paths read about the {'common LSC' if centre == 'common' else 'device'} centre; "
                f"{grid.size} grid angles{'' if full else ' (overlap of partial arcs)'}")
