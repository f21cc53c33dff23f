"""Circle fits for planar points: algebraic, geometric and minimum-zone.

Algebraic fits (Kasa, Taubin, Pratt, Hyper), the geometric (orthogonal-distance) fit and the
minimum-zone circle. Fits of polar ball-bar data (limaçon, harmonics) are in :mod:`ballbar_lab.analysis.polar`.

All circle fits work on normalised data (centroid subtracted, scaled to unit RMS distance), so they
are translation and scale invariant and stay accurate for a 200 mm circle 1000 mm from the origin
or for 10**6 points.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._checks import finite_array
from ..errors import FitError, InputError
from .zone import zone_step

METHODS = ("kasa", "taubin", "pratt", "hyper", "geometric")
_MAX_RADIUS = 1e8  # normalised radius above which the points are taken as collinear


def _dot(a, b) -> float:
    """Single-threaded dot product: a threaded BLAS dot of 1e6 samples stalls on a busy machine."""
    return float(np.einsum("i,i->", a, b))


def frozen_array(a, *, copy: bool = True) -> np.ndarray:
    """A read-only float copy: results are frozen, their arrays too.

    ``copy=False`` freezes a float array the caller owns in place (no N-length copy).
    """
    a = np.array(a, dtype=float, copy=True if copy else None)
    a.flags.writeable = False
    return a


class ResidualsMixin:
    """``rms_mm`` for result classes that carry ``residuals_mm``."""

    residuals_mm: np.ndarray

    @property
    def rms_mm(self) -> float:
        """Root mean square of the residuals (mm)."""
        return float(np.sqrt(np.mean(self.residuals_mm ** 2)))


@dataclass(frozen=True, eq=False, repr=False)
class CircleFit(ResidualsMixin):
    """A fitted circle; ``residuals_mm`` (N,) are distance to centre minus radius."""

    centre_mm: np.ndarray
    radius_mm: float
    residuals_mm: np.ndarray
    method: str
    std_centre_mm: np.ndarray
    std_radius_mm: float
    iterations: int
    converged: bool
    message: str

    def __repr__(self) -> str:
        cx, cy = self.centre_mm
        return (f"CircleFit(method={self.method!r}, centre_mm=({cx:.6f}, {cy:.6f}), radius_mm="
                f"{self.radius_mm:.6f}, rms_mm={self.rms_mm:.3g}, n={self.residuals_mm.size})")


def _points(points_mm) -> np.ndarray:
    p = finite_array(points_mm, "points_mm", shape=(None, 2))
    if p.shape[0] < 3:
        raise FitError(f"points_mm needs at least 3 points to fix a circle, got {p.shape[0]}")
    return p


def _normalise(p: np.ndarray):
    """Centroid, RMS scale and normalised coordinates (x, y); FitError if (nearly) collinear."""
    x, y = np.array(p.T, order="C")  # a copy with contiguous rows: exact pairwise sums, fast dots
    mean = np.array([x.mean(), y.mean()])
    x -= mean[0]
    y -= mean[1]
    sxx, syy, sxy = _dot(x, x) / x.size, _dot(y, y) / x.size, _dot(x, y) / x.size
    scale = float(np.sqrt(sxx + syy))
    if scale == 0.0:
        raise FitError("points_mm are all identical")
    x /= scale
    y /= scale
    # Smallest eigenvalue of the (trace-1) scatter matrix: ~0 means the points lie on a line.
    if np.linalg.eigvalsh(np.array([[sxx, sxy], [sxy, syy]]) / scale ** 2)[0] < 1e-24:
        raise FitError("points_mm are collinear: no circle is defined")
    return mean, scale, x, y


def _algebraic(x, y, method: str) -> np.ndarray:
    """Centre and radius (a, b, r) of an algebraic fit to normalised points (x, y).

    Circle as ``A (z - zm) + B x + C y + D = 0`` with ``z = x**2 + y**2``; the moment matrix of
    the columns (z - zm, x, y, 1) is block-diagonal because the columns are centred.
    """
    zc = x * x
    zc += y * y
    zm = zc.mean()
    zc -= zm
    n = x.size
    zx, zy, xy = _dot(zc, x), _dot(zc, y), _dot(x, y)
    m3 = np.array([[_dot(zc, zc), zx, zy], [zx, _dot(x, x), xy], [zy, xy, _dot(y, y)]]) / n
    if method == "kasa":
        bc = -np.linalg.solve(m3[1:, 1:], m3[1:, 0])
        v = np.array([1.0, bc[0], bc[1], 0.0])
    elif method == "taubin":
        # Taubin's constraint does not involve D, so D = 0 and the pencil (M, N) is symmetric
        # definite with N diagonal: M v = eta N v is the symmetric problem of N^-1/2 M N^-1/2.
        w = 1.0 / np.sqrt([4.0 * zm, 1.0, 1.0])
        _, vec = np.linalg.eigh(w[:, None] * m3 * w)
        v = np.append(w * vec[:, 0], 0.0)
    else:
        c = -2.0 if method == "pratt" else 2.0  # hyper = 2 * taubin - pratt
        m4 = np.zeros((4, 4))
        m4[:3, :3] = m3
        m4[3, 3] = 1.0
        n4 = np.diag([4.0 * zm, 1.0, 1.0, 0.0])
        n4[0, 3] = n4[3, 0] = c
        # N is invertible (det = -c**2), so M v = eta N v is the eigenproblem of N^-1 M; its
        # eigenvalues are real (M is positive semi-definite), up to rounding.
        eta, vec = np.linalg.eig(np.linalg.solve(n4, m4))
        eta, vec = eta.real, vec.real
        # The solution satisfies the constraint v' N v > 0; among those take the smallest eta.
        ok = np.isfinite(eta) & (np.einsum("ij,ik,kj->j", vec, n4, vec) > 0)
        if not ok.any():
            raise FitError(f"{method} fit found no admissible circle")
        v = vec[:, np.flatnonzero(ok)[np.argmin(eta[ok])]]
    a_, b_, c_, d_ = v
    if abs(a_) < 1e-300 or (b_ * b_ + c_ * c_) / (4 * a_ * a_) > _MAX_RADIUS ** 2:
        raise FitError("points_mm are (nearly) collinear: the fitted circle is a line")
    r2 = (b_ * b_ + c_ * c_) / (4 * a_ * a_) - d_ / a_ + zm
    if r2 <= 0:
        raise FitError(f"{method} fit gave no real circle")
    return np.array([-b_ / (2 * a_), -c_ / (2 * a_), np.sqrt(r2)])


def _geometry(x, y, theta):
    """Residuals d and unit vectors (u, v) from the centre to each point."""
    dx, dy = x - theta[0], y - theta[1]  # in-place below: few temporaries at N = 1e6
    rho = dx * dx
    rho += dy * dy
    np.sqrt(rho, out=rho)
    safe = np.maximum(rho, 1e-300)  # a point on the centre has no direction: zero Jacobian
    dx /= safe
    dy /= safe
    rho -= theta[2]
    return rho, dx, dy


def _normal_matrix(u, v, n):
    """J'J for residuals d_i = |q_i - c| - r, whose Jacobian rows are (-u_i, -v_i, -1)."""
    su, sv = u.sum(), v.sum()
    uv = _dot(u, v)
    return np.array([[_dot(u, u), uv, su], [uv, _dot(v, v), sv], [su, sv, float(n)]])


_CHUNK = 1 << 16   # points per pass of the geometric fit: its N-length temporaries stay this short


def _moments(x, y, theta):
    """Cost ``d'd``, ``J'J`` and ``J'd`` of the geometric fit at ``theta``, a chunk at a time."""
    cost, jtj, g = 0.0, np.zeros((3, 3)), np.zeros(3)
    for lo in range(0, x.size, _CHUNK):
        d, u, v = _geometry(x[lo:lo + _CHUNK], y[lo:lo + _CHUNK], theta)
        cost += _dot(d, d)
        jtj += _normal_matrix(u, v, d.size)
        g -= [_dot(u, d), _dot(v, d), d.sum()]
    return cost, jtj, g


def _distances(x, y, theta):
    """Residuals ``d`` (N,) at ``theta``, computed a chunk at a time."""
    d = np.empty(x.size)
    for lo in range(0, x.size, _CHUNK):
        d[lo:lo + _CHUNK] = _geometry(x[lo:lo + _CHUNK], y[lo:lo + _CHUNK], theta)[0]
    return d


def _geometric(x, y, theta, max_iter, xtol):
    """Levenberg-Marquardt on the orthogonal distances; returns (theta, iterations, converged).

    Each step needs only the 3 x 3 normal equations, summed over chunks of points, so no
    N-length Jacobian or residual vector is held.
    """
    cost, jtj, g = _moments(x, y, theta)
    lam = 1e-6
    for it in range(1, max_iter + 1):
        # Converged when the undamped Gauss-Newton step is negligible (a damped one can be
        # small far from the minimum).
        gn = np.linalg.lstsq(jtj, -g, rcond=None)[0]
        if np.linalg.norm(gn) <= xtol * (1.0 + np.linalg.norm(theta)):
            return theta + gn, it, True
        while True:
            step = np.linalg.lstsq(jtj + lam * np.diag(np.diag(jtj)), -g, rcond=None)[0]
            cost1, jtj1, g1 = _moments(x, y, theta + step)
            # Below ~1e-12 of the cost, a predicted decrease is lost in rounding: take the step.
            if cost1 <= cost or -(g @ step) <= 1e-12 * cost:
                theta, jtj, g, cost = theta + step, jtj1, g1, cost1
                lam = max(lam / 10.0, 1e-12)
                break
            lam *= 10.0
            if lam > 1e12:  # no descent left although the step is not negligible: stalled
                return theta, it, False
    return theta, max_iter, False


def fit_circle(points_mm, method: str = "geometric", *, max_iter: int = 100,
               xtol: float = 1e-13) -> CircleFit:
    """Fit a circle to planar points.

    Model and costs (``d_i = |p_i - c| - r``, ``z_i = |p_i|**2``)::

        kasa       min sum (z_i + B x_i + C y_i + D)**2                 (biased on short arcs)
        taubin     min sum (A z_i + B x_i + C y_i + D)**2   s.t. mean |grad|**2 = 1
        pratt      same algebraic cost                      s.t. B**2 + C**2 - 4 A D = 1
        hyper      same algebraic cost                      s.t. 2 * taubin - pratt = 1
                   (Al-Sharadqah & Chernov: no essential bias to second order)
        geometric  min sum d_i**2   (Levenberg-Marquardt from the hyper fit, analytic Jacobian)

    Parameters
    ----------
    points_mm : (N, 2) array_like
        Points in mm, N >= 3, not collinear.
    method : {"geometric", "kasa", "taubin", "pratt", "hyper"}
    max_iter : int
        Iteration cap of the geometric fit; hitting it is reported in ``message`` and
        ``converged=False``.
    xtol : float
        Converged when the Gauss-Newton step is below ``xtol`` in normalised units (points
        scaled to unit RMS distance from their centroid).

    Returns
    -------
    CircleFit
        ``centre_mm`` (2,), ``radius_mm``, ``residuals_mm`` (N,), ``rms_mm``, ``std_centre_mm``,
        ``std_radius_mm`` (standard errors ``sqrt(diag(s**2 (J'J)**-1))``, ``s**2 = sum d**2 /
        (N - 3)``, from the geometric Jacobian at the fitted circle; for the algebraic fits this
        ignores their bias; infinite for N = 3), ``iterations``, ``converged``, ``message``.

    Raises
    ------
    InputError
        Wrong shape, NaN/inf, unknown ``method``.
    FitError
        Fewer than 3 points, identical or collinear points.

    Examples
    --------
    >>> t = np.radians(np.arange(0.0, 220.0, 10.0))
    >>> pts = np.c_[1000 + 200 * np.cos(t), -50 + 200 * np.sin(t)]
    >>> f = fit_circle(pts)
    >>> print(np.round(f.centre_mm, 9) + 0.0, round(f.radius_mm, 9), f.converged)
    [1000.  -50.] 200.0 True
    """
    if method not in METHODS:
        raise InputError(f"method must be one of {METHODS}, got {method!r}")
    p = _points(points_mm)
    mean, scale, x, y = _normalise(p)
    n = x.size
    if method == "geometric":
        start = _algebraic(x, y, "hyper")
        theta, iterations, converged = _geometric(x, y, start, int(max_iter), xtol)
        message = (f"converged in {iterations} iterations" if converged else
                   f"not converged after {iterations} iterations")
    else:
        theta, iterations, converged = _algebraic(x, y, method), 0, True
        message = f"algebraic fit ({method}), closed form"
    cost, jtj, _ = _moments(x, y, theta)
    d = _distances(x, y, theta)
    del x, y
    d *= scale
    if n > 3:
        cov = cost / (n - 3) * np.linalg.pinv(jtj)
        std = np.sqrt(np.clip(np.diag(cov), 0.0, None)) * scale
    else:
        std = np.full(3, np.inf)
        message += "; N = 3: no redundancy, standard errors undefined"
    return CircleFit(centre_mm=frozen_array(mean + scale * theta[:2]), radius_mm=float(scale * theta[2]),
                     residuals_mm=frozen_array(d, copy=False), method=method, std_centre_mm=frozen_array(std[:2]),
                     std_radius_mm=float(std[2]), iterations=int(iterations), converged=converged,
                     message=message)


@dataclass(frozen=True, eq=False, repr=False)
class MinimumZoneCircle:
    """Minimum-zone circle: the centre of the thinnest annulus holding every point."""

    centre_mm: np.ndarray
    inner_radius_mm: float
    outer_radius_mm: float
    band_mm: float
    ls_band_mm: float
    iterations: int
    message: str

    def __repr__(self) -> str:
        cx, cy = self.centre_mm
        return (f"MinimumZoneCircle(centre_mm=({cx:.6f}, {cy:.6f}), band_mm={self.band_mm:.6g}, "
                f"inner_radius_mm={self.inner_radius_mm:.6f}, "
                f"outer_radius_mm={self.outer_radius_mm:.6f})")


def _radii(x, y, c):
    return np.sqrt((x - c[0]) ** 2 + (y - c[1]) ** 2)


def minimum_zone_circle(points_mm, *, max_iter: int = 100) -> MinimumZoneCircle:
    """Minimum-zone circle (MZC) of planar points, as for roundness per ISO 12181.

    Model and cost::

        r_i(c) = |p_i - c|
        min over c of  band(c) = max_i r_i(c) - min_i r_i(c)

    Solved by sequential linear programming: about the current centre ``r_i`` is linearised,
    ``r_i(c + s) ~ r_i - u_i . s`` (``u_i`` the unit vector from c to p_i), and the linear
    programme ``min t_out - t_in`` s.t. ``t_in <= r_i - u_i . s <= t_out`` (with a trust box on s;
    solved exactly by a simplex method in :mod:`ballbar_lab.analysis.zone`) gives the step. It starts from the geometric least-squares centre and
    accepts only steps that reduce the true band, so ``band_mm <= ls_band_mm`` always. Near the
    optimum the steps shrink quadratically (the optimum is a vertex of the programme), so the
    centre is exact to rounding. For points near a circle (any ball-bar run) this local minimum
    is the global one.

    Parameters
    ----------
    points_mm : (N, 2) array_like
        Points in mm, N >= 3, not collinear.
    max_iter : int
        Cap on the linearised steps (each one a small linear programme).

    Returns
    -------
    MinimumZoneCircle
        ``centre_mm`` (2,), ``inner_radius_mm``, ``outer_radius_mm``, ``band_mm`` (outer − inner),
        ``ls_band_mm`` (band about the least-squares centre), ``iterations``, ``message``.

    Raises
    ------
    InputError
        Wrong shape, NaN/inf.
    FitError
        Fewer than 3 points, identical or collinear points.

    Examples
    --------
    >>> t = np.radians(np.arange(0.0, 360.0, 1.0))
    >>> r = 150 + 0.002 * np.cos(3 * t)             # a 4 um trefoil
    >>> z = minimum_zone_circle(np.c_[r * np.cos(t), r * np.sin(t)])
    >>> print(round(z.band_mm * 1000, 6), np.round(z.centre_mm, 9) + 0.0)
    4.0 [0. 0.]
    """
    p = _points(points_mm)
    mean, scale, x, y = _normalise(p)
    theta, _, _ = _geometric(x, y, _algebraic(x, y, "hyper"), 100, 1e-13)
    c = theta[:2]
    r = _radii(x, y, c)
    band = ls_band = r.max() - r.min()
    box, it, message = band, 0, "exact circle: zero band"
    if band > 1e-15:
        message = f"stopped after {max_iter} linearised step(s) without converging"
    while band > 1e-15 and it < max_iter:
        it += 1
        step = zone_step(x, y, c, r, box)
        size = np.abs(step).max()
        if size <= 1e-15 * (1.0 + np.abs(c).max()):
            message = f"converged after {it} linearised step(s)"
            break
        r1 = _radii(x, y, c + step)
        if r1.max() - r1.min() < band:  # strictly: noise steps on a flat band are no progress
            c, r, band = c + step, r1, r1.max() - r1.min()
            box = 2.0 * box if size >= 0.9 * box else box
        else:
            box = size / 4.0  # linearisation too coarse for this step: shrink the trust box
            if box <= 1e-16:
                message = f"converged after {it} linearised step(s) (trust box collapsed)"
                break
    return MinimumZoneCircle(centre_mm=frozen_array(mean + scale * c),
                             inner_radius_mm=float(scale * r.min()),
                             outer_radius_mm=float(scale * r.max()), band_mm=float(scale * band),
                             ls_band_mm=float(scale * ls_band), iterations=it, message=message)
