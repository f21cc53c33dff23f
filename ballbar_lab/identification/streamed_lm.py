"""Levenberg–Marquardt on a streamed factor: the Jacobian of a long record is never held whole.

Model and cost, for residuals ``f(z)`` (N,) of p parameters ``z``::

    min over z of  |f(z)|**2

Each evaluation returns the upper-triangular factor ``T`` ((p + 1) × (p + 1)) of ``[J | f]``,
``J = df/dz`` (N × p), built a chunk of rows at a time (:func:`~ballbar_lab.model._linalg.r_factor_rows`):
``R = T[:p, :p]``, ``Qᵀf = T[:p, p]`` and ``|f|**2 = |T[:, p]|**2``. The damped step solves the small
problem

    min over d of  |R d + Qᵀf|**2 + lam |D d|**2        (D: the column norms of R)

and is taken if it lowers the true cost; ``lam`` follows Nielsen's gain-ratio rule. Memory is that
of one chunk and the time one pass over the samples per evaluation, so a fit stays linear in N
where a QR of the whole N × p Jacobian leaves the cache (10**7 samples: 480 MB per pass).
Convergence as MINPACK's tests: ``gtol`` on the scaled gradient, ``ftol`` on the actual and
predicted relative reductions of the cost, ``xtol`` on the scaled step.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class StreamedFit:
    """``x`` the parameters, ``cost`` ``|f|**2`` there, ``nfev`` evaluations, ``status`` (0: the
    evaluation budget ran out; 1 gtol, 2 ftol, 3 xtol), ``message``."""

    x: np.ndarray
    cost: float
    nfev: int
    status: int
    message: str


_MESSAGES = {0: "the maximum number of function evaluations is exceeded",
             1: "`gtol` termination condition is satisfied",
             2: "`ftol` termination condition is satisfied",
             3: "`xtol` termination condition is satisfied"}


def levenberg_marquardt(factor, z0, *, xtol: float = 1e-10, ftol: float = 1e-10,
                        gtol: float = 1e-10, max_nfev: int = 200, damping: float = 1e-3,
                        factor0: np.ndarray | None = None) -> StreamedFit:
    """Minimise ``|f(z)|**2`` given ``factor(z)``, the triangular factor of ``[J | f]`` at z.

    ``factor0``: the factor at ``z0`` if the caller has it (one evaluation fewer).

    >>> t = np.linspace(0.0, 1.0, 50)
    >>> y = 2.0 * np.exp(-1.5 * t)
    >>> def factor(z):
    ...     e = np.exp(-z[1] * t)
    ...     a = np.column_stack([e, -z[0] * t * e, z[0] * e - y])   # J of f = model - y, then f
    ...     return np.linalg.qr(a, mode="r")
    >>> fit = levenberg_marquardt(factor, np.array([1.0, 1.0]))
    >>> np.round(fit.x, 9).tolist(), fit.status > 0
    ([2.0, 1.5], True)
    """
    z = np.array(z0, dtype=float)
    p = z.size
    t = factor(z) if factor0 is None else np.asarray(factor0, dtype=float)
    nfev, lam, nu = 1, float(damping), 2.0
    while True:
        r, qtf = t[:p, :p], t[:p, p]
        cost = float(t[:, p] @ t[:, p])
        d = np.maximum(np.linalg.norm(r, axis=0), np.finfo(float).tiny)   # column norms of J
        gradient = r.T @ qtf
        if cost == 0.0 or np.max(np.abs(gradient) / d) <= gtol * np.sqrt(cost):
            return StreamedFit(z, cost, nfev, 1, _MESSAGES[1])
        while True:   # damp until a step lowers the cost
            if nfev >= max_nfev:
                return StreamedFit(z, cost, nfev, 0, _MESSAGES[0])
            a = np.vstack([r, np.sqrt(lam) * np.diag(d)])
            step = np.linalg.lstsq(a, np.concatenate([-qtf, np.zeros(p)]), rcond=None)[0]
            model = r @ step + qtf
            predicted = float(qtf @ qtf - model @ model)   # reduction the linear model promises
            t_new = factor(z + step)
            nfev += 1
            cost_new = float(t_new[:, p] @ t_new[:, p])
            actual = cost - cost_new
            gain = actual / predicted if predicted > 0 else -1.0
            small_step = np.linalg.norm(d * step) <= xtol * (np.linalg.norm(d * z) + xtol)
            if gain > 0:
                z, t = z + step, t_new
                lam *= max(1.0 / 3.0, 1.0 - (2.0 * gain - 1.0) ** 3)
                nu = 2.0
                if actual <= ftol * cost and predicted <= ftol * cost:
                    return StreamedFit(z, cost_new, nfev, 2, _MESSAGES[2])
                if small_step:
                    return StreamedFit(z, cost_new, nfev, 3, _MESSAGES[3])
                break
            if small_step or predicted <= ftol * cost:   # no lower cost within rounding
                status = 3 if small_step else 2
                return StreamedFit(z, cost, nfev, status, _MESSAGES[status])
            lam *= nu
            nu *= 2.0
