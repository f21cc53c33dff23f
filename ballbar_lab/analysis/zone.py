"""The minimum-zone circle's linearised step: a small linear programme, solved exactly in numpy.

:func:`ballbar_lab.analysis.fit.minimum_zone_circle` takes sequential linear-programming steps.
Each step is the programme of :func:`band_lp` (four unknowns, a few dozen rows found by constraint
generation in :func:`zone_step`). :func:`simplex_min` solves it by a dense simplex method with
Bland's rule, which cannot cycle on the degenerate vertices that nearly cocircular points always
give, so the analysis path needs no scipy (whose optimiser alone takes ~0.3 s to import).
"""

from __future__ import annotations

import numpy as np

from ..errors import FitError

_TOL = 1e-12  # multipliers, pivots and slacks below this count as zero (the data are of order one)


def _blocking(g, h, x, d, skip):
    """First row to block ``x + alpha d`` (smallest index among ties), its ``alpha``; None if none."""
    gd = g @ d
    gd[skip] = 0.0                      # the rows that stay active: zero up to rounding
    idx = np.flatnonzero(gd > _TOL * np.abs(d).max())
    if idx.size == 0:
        return None, np.inf
    alpha = np.maximum(h[idx] - g[idx] @ x, 0.0) / gd[idx]
    first = np.flatnonzero(alpha <= alpha.min() + _TOL)[0]
    return int(idx[first]), float(alpha[first])


def simplex_min(c, g, h, x0, *, max_pivots: int | None = None):
    """Minimise ``c'x`` subject to ``g x <= h``, from a feasible ``x0``; an optimal vertex.

    Programme (``m`` rows, ``n`` unknowns, data of order one)::

        min c'x   s.t.   g_i . x <= h_i   (i = 0 .. m-1),   x in R^n

    Phase 1 walks from ``x0`` to a vertex without raising ``c'x``: along the projection of
    ``-c`` onto the null space of the rows made active so far, until a row blocks the move.
    Phase 2 is the simplex method in inequality form. At a vertex with ``n`` active rows ``W``
    the multipliers solve ``g_W' lam = -c``; ``lam >= 0`` is optimal (the KKT conditions).
    Otherwise the active row of smallest index with ``lam < 0`` is released and the first row to
    block the edge (smallest index among ties) enters: Bland's rule, which cannot cycle on
    degenerate vertices. ``x`` is recomputed from ``W`` at every vertex, so no rounding builds up.

    Parameters
    ----------
    c : (n,) array_like
    g : (m, n) array_like
    h : (m,) array_like
    x0 : (n,) array_like
        A feasible point.
    max_pivots : int, optional
        Cap on the phase-2 pivots (default ``50 (m + n)``).

    Returns
    -------
    x : (n,) ndarray
        An optimal vertex.
    active : (n,) ndarray of int
        The rows that fix it.
    pivots : int
        Phase-2 pivots taken.

    Raises
    ------
    FitError
        ``x0`` infeasible, the programme unbounded or without a vertex, or no optimum within
        ``max_pivots`` pivots.

    Examples
    --------
    >>> g = [[-1.0, 0.0], [0.0, -1.0], [1.0, 1.0]]     # x >= 0, y >= 0, x + y <= 1
    >>> x, active, _ = simplex_min([-1.0, -2.0], g, [0.0, 0.0, 1.0], [0.2, 0.2])
    >>> print(x + 0.0, sorted(active.tolist()))
    [0. 1.] [0, 2]
    """
    c, g, h = (np.asarray(a, dtype=float) for a in (c, g, h))
    m, n = g.shape
    x = np.array(x0, dtype=float)
    if (g @ x - h).max(initial=-np.inf) > _TOL * (1.0 + np.abs(h).max(initial=0.0)):
        raise FitError("small linear programme: the starting point x0 is infeasible")
    active: list[int] = []
    while len(active) < n:
        null = np.linalg.qr(g[active].T, mode="complete")[0][:, len(active):] if active else np.eye(n)
        d = -null @ (null.T @ c)
        if np.abs(d).max() <= _TOL * np.abs(c).max(initial=1.0):
            d = null[:, 0]           # c'x is flat along the null space: any blocked direction will do
        j, alpha = _blocking(g, h, x, d, active)
        if j is None:
            if c @ d < -_TOL:
                raise FitError("small linear programme is unbounded: bound every unknown")
            j, alpha = _blocking(g, h, x, -d, active)
            if j is None:
                raise FitError("small linear programme has no vertex: its rows leave a line free")
            d = -d
        x += alpha * d
        active.append(j)
    work = np.array(active)
    cap = 50 * (m + n) if max_pivots is None else int(max_pivots)
    for pivots in range(cap + 1):
        try:
            binv = np.linalg.inv(g[work])
        except np.linalg.LinAlgError:
            raise FitError("small linear programme reached a singular basis") from None
        x = binv @ h[work]
        lam = -(c @ binv)
        neg = np.flatnonzero(lam < -_TOL)
        if neg.size == 0:
            return x, work, pivots
        if pivots == cap:
            break
        k = neg[np.argmin(work[neg])]
        j, _ = _blocking(g, h, x, -binv[:, k], work)
        if j is None:
            raise FitError("small linear programme is unbounded: bound every unknown")
        work[k] = j
    raise FitError(f"small linear programme made no progress in {cap} pivots (max_pivots)")


def band_lp(u_out, v_out, r_out, u_in, v_in, r_in, lim: float, s0=(0.0, 0.0)):
    """The step ``s`` that minimises a linearised band inside the box ``|s|_inf <= lim``.

    Programme (unknowns ``s = (s_0, s_1)``, ``t_out``, ``t_in``)::

        min  t_out - t_in
        s.t. r_out_i - (u_out_i, v_out_i) . s <= t_out    every outer candidate i
             r_in_j  - (u_in_j,  v_in_j)  . s >= t_in     every inner candidate j
             -lim <= s_0 <= lim,   -lim <= s_1 <= lim

    that is ``min over the box of max_i (r_out_i - u_i . s) - min_j (r_in_j - u_j . s)``,
    solved exactly by :func:`simplex_min` from ``s0`` (a point in the box: a warm start).

    Returns
    -------
    s : (2,) ndarray
    t_out, t_in : float

    Examples
    --------
    >>> ang = np.radians([0.0, 90.0, 180.0, 270.0])   # a square's corners and edge midpoints
    >>> s, t_out, t_in = band_lp(np.cos(ang), np.sin(ang), [1.0] * 4,
    ...                          np.cos(ang + np.pi / 4), np.sin(ang + np.pi / 4), [0.5] * 4, 1.0)
    >>> print(np.round(s, 12) + 0.0, round(t_out - t_in, 12))
    [0. 0.] 0.5
    """
    u_out, v_out, r_out, u_in, v_in, r_in = (np.asarray(a, dtype=float).ravel()
                                             for a in (u_out, v_out, r_out, u_in, v_in, r_in))
    no, ni = r_out.size, r_in.size
    if no == 0 or ni == 0:
        raise FitError("linearised band needs at least one outer and one inner candidate")
    # Unknowns of order one for simplex_min's tolerances: s = w sigma, a small box is |sigma| <= 1.
    w = min(float(lim), 1.0)
    g = np.zeros((no + ni + 4, 4))
    g[:no, 0], g[:no, 1], g[:no, 2] = -w * u_out, -w * v_out, -1.0
    g[no:no + ni, 0], g[no:no + ni, 1], g[no:no + ni, 3] = w * u_in, w * v_in, 1.0
    g[no + ni:, :2] = [[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]]
    h = np.r_[-r_out, r_in, np.full(4, lim / w)]
    s0 = np.clip(np.asarray(s0, dtype=float), -lim, lim)
    x0 = np.r_[s0 / w, (r_out - u_out * s0[0] - v_out * s0[1]).max(),
               (r_in - u_in * s0[0] - v_in * s0[1]).min()]
    x, _, _ = simplex_min([0.0, 0.0, 1.0, -1.0], g, h, x0)
    return w * x[:2], float(x[2]), float(x[3])


def zone_step(x, y, c, r, box):
    """Step of the centre ``c`` minimising the band linearised about it, within ``|step|_inf <= box``.

    ``x, y`` are the points, ``r`` their distances to ``c``. About ``c``,
    ``r_i(c + s) ~ r_i - u_i . s`` with ``u_i`` the unit vector from ``c`` to point i. Constraint
    generation: :func:`band_lp` starts from the most extreme points and adds the points its
    solution violates until none is left, so it stays small (a few dozen rows).
    """
    rmin, band = r.min(), r.max() - r.min()
    safe = np.where(r > 0, r, 1.0)
    u, v = (x - c[0]) / safe, (y - c[1]) / safe
    rs = (r - rmin) / band  # scaled unknowns s = step / band, t = (radius - rmin) / band: O(1)
    k = min(16, r.size)
    out, inn = np.zeros(r.size, bool), np.zeros(r.size, bool)
    out[np.argpartition(-rs, k - 1)[:k]] = True
    inn[np.argpartition(rs, k - 1)[:k]] = True
    s = np.zeros(2)
    while True:
        s, t_out, t_in = band_lp(u[out], v[out], rs[out], u[inn], v[inn], rs[inn], box / band, s)
        lin = rs - u * s[0] - v * s[1]
        new_out = ~out & (lin > t_out + 1e-9)
        new_inn = ~inn & (lin < t_in - 1e-9)
        if not (new_out.any() or new_inn.any()):
            # The band at s = 0 is 1 in these units. A decrease within the rounding of the radii
            # means c is optimal and s is noise, which would otherwise wander on a flat band.
            noise = 2 * np.finfo(float).eps * r.max() / band
            return np.zeros(2) if t_out - t_in >= 1.0 - noise else band * s
        for mask, new, worst in ((out, new_out, -lin), (inn, new_inn, lin)):
            idx = np.flatnonzero(new)
            mask[idx[np.argsort(worst[idx])[:k]]] = True
