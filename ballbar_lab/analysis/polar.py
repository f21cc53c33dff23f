"""Fits of polar ball-bar data: the linearised circle (limaçon) and least-squares harmonics.

A ball-bar gives a radius per angle rather than points; these fits work on ``(angle_deg, value)``
pairs directly, on non-uniform angles and partial arcs (linear least squares, not an FFT).

Which harmonic orders an arc can separate (:func:`separable_order`) is read from the condition
number of the harmonic design matrix at the sample angles, columns scaled to unit length: 1 on a
full evenly sampled circle, growing fast as the arc shortens. An order is reported only while the
condition number of orders 0..k stays at or below ``SHAPE_CONDITION_LIMIT`` (10: noise amplified
at most ten times against a full circle); on evenly spaced samples this puts the ellipse (order
2) at arcs of about 210 deg and more. The circle alone (orders 0, 1) needs at most
``CIRCLE_CONDITION_LIMIT`` (1000, an arc of about 14 deg).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._checks import finite_array, same_length
from ..errors import FitError, InputError
from ..model._linalg import r_factor_rows, single_threaded
from .fit import ResidualsMixin, frozen_array

_CHUNK = 1 << 16   # rows of the harmonic design built at a time: no N x k matrix is formed


def _polar(angle_deg, values, name):
    th = finite_array(angle_deg, "angle_deg", ndim=1)
    v = finite_array(values, name, ndim=1)
    same_length("angle_deg", th, name, v)
    return th, v


SHAPE_CONDITION_LIMIT = 10.0
CIRCLE_CONDITION_LIMIT = 1000.0


def _design_rows(angle_deg, ks, y=None):
    """``rows(lo, hi)``: rows lo..hi of the harmonic design of orders ``ks`` (then ``y``, if given).

    The block is built column by column in a C array and returned transposed (Fortran order:
    each column contiguous, as LAPACK wants it). ``cos k theta`` and ``sin k theta`` come from
    ``cos theta``, ``sin theta`` by angle addition (two trigonometric calls instead of two per
    order; the rounding grows about linearly with the order, a few ulps at order 8).
    """
    ks = list(ks)
    where, j = {}, 0
    for k in ks:
        where[k] = j
        j += 1 if k == 0 else 2
    n_cols = j + (y is not None)
    top = max(ks)

    def rows(lo, hi):
        out = np.empty((n_cols, hi - lo))
        if 0 in where:
            out[where[0]] = 1.0
        if top >= 1:
            th = np.radians(angle_deg[lo:hi])
            c1, s1 = np.cos(th), np.sin(th)
            c, s = c1, s1
            for k in range(1, top + 1):
                if k > 1:   # cos and sin of (k - 1) theta + theta
                    c, s = c * c1 - s * s1, s * c1 + c * s1
                if k in where:
                    out[where[k]] = c
                    out[where[k] + 1] = s
        if y is not None:
            out[-1] = y[lo:hi]
        return out.T
    return rows


def _n_columns(ks) -> int:
    return sum(1 if k == 0 else 2 for k in ks)


def _condition(r, m: int) -> float:
    """Condition of the first m design columns (unit length) from the design's R factor.

    ``A = Q R`` keeps column norms and singular values, and the first m columns of A have the
    leading m x m block of R as their factor, so every order's condition comes from one R.
    """
    block = r[:m, :m]
    norms = np.linalg.norm(block, axis=0)
    if not np.all(np.isfinite(norms) & (norms > 0)):  # a term that vanishes at every angle
        return float("inf")
    with single_threaded():
        s = np.linalg.svd(block / norms, compute_uv=False)
    return float(s[0] / s[-1]) if s[-1] > 0 else float("inf")


def _design_r(th_deg, max_order: int):
    """R factor of the design of orders 0..max_order, built a chunk of rows at a time."""
    ks = range(0, max_order + 1)
    return r_factor_rows(_design_rows(th_deg, ks), th_deg.size, _n_columns(ks))


def design_condition(angle_deg, max_order: int) -> float:
    """Condition number of the harmonic design (orders 0..max_order, unit columns) at these angles.

    >>> round(design_condition(np.arange(0.0, 360.0, 1.0), 2), 6)
    1.0
    >>> design_condition(np.arange(0.0, 61.0, 12.0), 2) > 1000
    True
    """
    th = finite_array(angle_deg, "angle_deg", ndim=1)
    m = 2 * int(max_order) + 1
    if th.size < m:
        return float("inf")
    return _condition(_design_r(th, int(max_order)), m)


def _highest_separable(r, top: int, limit: float) -> int:
    """Highest k <= top whose leading 2k + 1 columns of the factor r have condition <= limit."""
    best = 0
    for k in range(1, top + 1):
        if _condition(r, 2 * k + 1) > limit:
            break
        best = k
    return best


def separable_order(angle_deg, max_order: int, limit: float = SHAPE_CONDITION_LIMIT) -> int:
    """Highest order k <= max_order whose design (orders 0..k) has condition <= limit; 0 if none.

    >>> separable_order(np.arange(0.0, 360.0, 1.0), 8), separable_order(np.arange(0.0, 140.0, 1.0), 8)
    (8, 1)
    """
    th = finite_array(angle_deg, "angle_deg", ndim=1)
    top = min(int(max_order), (th.size - 1) // 2)   # higher orders have more terms than samples
    if top < 1:
        return 0
    return _highest_separable(_design_r(th, top), top, limit)


def _lstsq(th_deg, ks, y, what, factor=None):
    """Least squares on the harmonic design of orders ``ks`` with a rank check, streamed over rows.

    One R factor of ``[design | y]`` gives the column norms, the SVD of the unit-column design
    (from ``R D**-1``) and ``U.T @ y`` (its last column); the residuals are a second pass.
    ``factor`` = (R of the design, U.T @ y) when already known (:func:`shape_harmonics`).
    Returns (coefficients, residuals, covariance).
    """
    n, k = y.size, _n_columns(ks)
    if n < k:
        raise FitError(f"{what} needs at least {k} samples, got {n}")
    design = _design_rows(th_deg, ks)
    if factor is None:
        r = r_factor_rows(_design_rows(th_deg, ks, y), n, k + 1)
        factor = r[:k, :k], r[:k, k]
    r_design, uty = factor
    cols = np.linalg.norm(r_design, axis=0)
    if not np.all(np.isfinite(cols) & (cols > 0)):  # a term that is zero (or overflows) at every angle
        raise FitError(f"{what}: the angles do not separate the terms (cover more of the circle)")
    with single_threaded():
        ur, s, vt = np.linalg.svd(r_design / cols)
    if s[-1] < 1e-10 * s[0]:
        raise FitError(f"{what}: the angles do not separate the terms (cover more of the circle)")
    coef = (vt.T @ ((ur.T @ uty) / s)) / cols
    res = np.empty(n)
    with single_threaded():
        for lo in range(0, n, _CHUNK):
            hi = min(lo + _CHUNK, n)
            np.subtract(y[lo:hi], design(lo, hi) @ coef, out=res[lo:hi])
        # a threaded dot of a long vector leaves BLAS threads spinning after it returns
        s2 = (res @ res) / (n - k) if n > k else np.inf
    cov = s2 * ((vt.T / s ** 2) @ vt) / np.outer(cols, cols) if n > k else np.full((k, k), np.inf)
    return coef, res, cov


@dataclass(frozen=True, eq=False, repr=False)
class LimaconFit(ResidualsMixin):
    """Polar circle fit: centre offset (a, b) from the polar origin, radius R, residuals (N,) mm."""

    centre_mm: np.ndarray
    radius_mm: float
    residuals_mm: np.ndarray
    std_centre_mm: np.ndarray
    std_radius_mm: float

    def __repr__(self) -> str:
        a, b = self.centre_mm
        return (f"LimaconFit(centre_mm=({a:.6f}, {b:.6f}), radius_mm={self.radius_mm:.6f}, "
                f"rms_mm={self.rms_mm:.3g})")


def fit_limacon(angle_deg, radius_mm) -> LimaconFit:
    """Linearised polar circle fit, the classic ball-bar centring correction.

    Model and cost::

        r(theta) ~ R + a cos(theta) + b sin(theta)        (limaçon of a circle centred at (a, b))
        min over (R, a, b) of  sum (r_i - R - a cos theta_i - b sin theta_i)**2

    Exact linear least squares. The limaçon differs from the true circle by about
    ``(a sin theta - b cos theta)**2 / (2 R)``, negligible for the µm–mm set-up errors of a
    ball-bar test; use :func:`fit_circle` on Cartesian points for large offsets.

    Parameters
    ----------
    angle_deg : (N,) array_like
        Polar angles in degrees (any spacing, partial arcs allowed).
    radius_mm : (N,) array_like
        Measured radius (link length) in mm at each angle.

    Returns
    -------
    LimaconFit
        ``centre_mm`` = (a, b), the circle centre relative to the polar origin, ``radius_mm`` R,
        ``residuals_mm`` (N,), ``rms_mm``, ``std_centre_mm``, ``std_radius_mm``.

    Raises
    ------
    InputError
        Not 1-D, unequal lengths, NaN/inf.
    FitError
        Fewer than 3 samples, or angles that do not separate R, a and b.

    Examples
    --------
    >>> th = np.arange(0.0, 360.0, 5.0)
    >>> f = fit_limacon(th, 300 + 0.01 * np.cos(np.radians(th)) - 0.02 * np.sin(np.radians(th)))
    >>> print(np.round(f.centre_mm, 6), round(f.radius_mm, 6))
    [ 0.01 -0.02] 300.0
    """
    th, r = _polar(angle_deg, radius_mm, "radius_mm")
    coef, res, cov = _lstsq(th, (0, 1), r, "fit_limacon")
    std = np.sqrt(np.diag(cov))
    return LimaconFit(centre_mm=frozen_array(coef[1:]), radius_mm=float(coef[0]),
                      residuals_mm=frozen_array(res, copy=False), std_centre_mm=frozen_array(std[1:]),
                      std_radius_mm=float(std[0]))


@dataclass(frozen=True, eq=False, repr=False)
class Harmonics(ResidualsMixin):
    """Harmonics: ``deviation ~ sum_k amplitude_mm[k] cos(k (theta - phase_deg[k]))``."""

    orders: tuple
    amplitude_mm: np.ndarray
    phase_deg: np.ndarray
    residuals_mm: np.ndarray

    def evaluate(self, angle_deg) -> np.ndarray:
        """The harmonic model at ``angle_deg`` (mm)."""
        th = np.radians(finite_array(angle_deg, "angle_deg", ndim=1))
        k = np.asarray(self.orders, dtype=float)
        return np.cos(np.outer(th, k) - np.radians(self.phase_deg * k)) @ self.amplitude_mm

    def __repr__(self) -> str:
        terms = ", ".join(f"{k}: {a * 1000:.3g} um @ {p:.1f} deg"
                          for k, a, p in zip(self.orders, self.amplitude_mm, self.phase_deg))
        return f"Harmonics({terms})"


def harmonics(angle_deg, deviation_mm, orders=range(0, 9)) -> Harmonics:
    """Amplitude and phase of harmonic orders, by least squares (any spacing, partial arcs).

    Model and cost::

        dev(theta) ~ sum_k A_k cos(k (theta - phi_k)) = sum_k a_k cos(k theta) + b_k sin(k theta)
        min over (a_k, b_k) of  sum_i (dev_i - model(theta_i))**2
        A_k = hypot(a_k, b_k),   phi_k = atan2(b_k, a_k) / k   in [0, 360/k) degrees

    ``phi_k`` is the angle of the first maximum of order k: for order 2 the long diameter of an
    ellipse-like shape lies along ``phi_2`` (and ``phi_2 + 180``). Order 0 is the signed mean
    term: ``A_0`` may be negative and ``phi_0 = 0``. Unlike an FFT this needs neither uniform
    spacing nor a full circle, as long as the angles separate the requested orders.

    Parameters
    ----------
    angle_deg : (N,) array_like
        Angles in degrees.
    deviation_mm : (N,) array_like
        Radial deviation in mm at each angle.
    orders : iterable of int
        Distinct non-negative harmonic orders to fit (default 0 to 8).

    Returns
    -------
    Harmonics
        ``orders`` (tuple), ``amplitude_mm`` and ``phase_deg`` (one per order), ``residuals_mm``
        (N,), ``rms_mm``, and ``evaluate(angle_deg)``.

    Raises
    ------
    InputError
        Bad arrays, or orders that are not distinct non-negative integers.
    FitError
        Too few samples, or angles that cannot separate the orders (arc too short).

    Examples
    --------
    >>> th = np.arange(0.0, 220.0, 2.0)                     # a partial arc
    >>> dev = 0.003 * np.cos(2 * np.radians(th - 135.0))   # long diameter at 135 deg
    >>> h = harmonics(th, dev, orders=[0, 1, 2, 3])
    >>> print(np.round(h.amplitude_mm, 9) + 0.0, np.round(h.phase_deg[2], 6))
    [0.    0.    0.003 0.   ] 135.0
    """
    th, dev = _polar(angle_deg, deviation_mm, "deviation_mm")
    try:
        orders = list(orders)
        ks = [int(k) for k in orders]
    except (TypeError, ValueError):
        ks = None
    if not ks or ks != orders or min(ks) < 0 or len(set(ks)) != len(ks):
        raise InputError(f"orders must be distinct non-negative integers, got {orders!r}")
    coef, res, _ = _lstsq(th, ks, dev, "harmonics")
    return _harmonics_of(ks, coef, res)


def _harmonics_of(ks, coef, res) -> Harmonics:
    """Amplitudes and phases from the cos/sin coefficients of orders ``ks``."""
    amp, phase, j = [], [], 0
    for k in ks:
        a, b = (coef[j], 0.0) if k == 0 else coef[j:j + 2]
        j += 1 if k == 0 else 2
        # Order 0 keeps its sign (cos 0 = 1 whatever the phase); others give (A, phi).
        amp.append(a if k == 0 else np.hypot(a, b))
        phase.append(0.0 if k == 0 else np.degrees(np.arctan2(b, a)) % 360.0 / k)
    return Harmonics(orders=tuple(ks), amplitude_mm=frozen_array(amp), phase_deg=frozen_array(phase),
                     residuals_mm=frozen_array(res, copy=False))


def shape_harmonics(angle_deg, deviation_mm, max_order: int, limit: float = SHAPE_CONDITION_LIMIT):
    """``(separable_order(angle_deg, max_order, limit), harmonics of orders 0..that)`` in one pass.

    The same numbers as :func:`separable_order` followed by :func:`harmonics` with
    ``orders=range(0, order + 1)`` (None for order 0), from one R factor of
    ``[design of orders 0..max_order | deviation]``: the leading ``m`` columns of a QR factor
    are the factor of the leading ``m`` columns, and its last column holds ``Q.T @ deviation``.

    >>> th = np.arange(0.0, 360.0, 1.0)
    >>> order, h = shape_harmonics(th, 0.002 * np.cos(np.radians(2 * (th - 30.0))), 8)
    >>> order, round(float(h.amplitude_mm[2]), 9), round(float(h.phase_deg[2]), 6)
    (8, 0.002, 30.0)
    """
    th, dev = _polar(angle_deg, deviation_mm, "deviation_mm")
    top = min(int(max_order), (th.size - 1) // 2)
    if top < 1:
        return 0, None
    k_all = _n_columns(range(0, top + 1))
    r = r_factor_rows(_design_rows(th, range(0, top + 1), dev), th.size, k_all + 1)
    order = _highest_separable(r, top, limit)
    if order < 1:
        return 0, None
    ks, m = list(range(0, order + 1)), 2 * order + 1
    coef, res, _ = _lstsq(th, ks, dev, "harmonics", factor=(r[:m, :m], r[:m, k_all]))
    return order, _harmonics_of(ks, coef, res)
