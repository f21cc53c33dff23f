"""Model-based identification: datum errors and set-up fitted to measured link lengths.

Every sample pairs commanded joint angles ``q`` with a measured absolute link length, which the
model of :mod:`ballbar_lab.identification.lengthmodel` predicts from the nominal robot corrected by the free
parameters (every name, unit and run suffix is listed there)::

    L_pred(q) = |p(q) − b| + link_length_mm                  (p: corrected arm's ball, b: base ball)
    r_i       = L_meas,i − L_pred(q_i)                       (residual: measured − predicted)
    cost      = Σ ρ(r_i²)                                     (ρ = identity, or a robust loss)

Every fitted value is a *deviation from the nominal* you pass in, so perfect nominal data give 0.
With several runs (:func:`identify_runs`) a set-up name without a suffix is shared by every run
(one base ball, one link), and ``base_ball_mm.x@2`` or ``link_length_mm@0+1`` belong to the
listed run indices only (each run its own ball or link setting).

Which parameters are reported follows the identifiability rule of
:func:`~ballbar_lab.identification.lengthmodel.identifiability`, applied with the noise σ the larger of the
residual rms and the transducer floor ``noise_um``. Unidentifiable parameters are listed in
``.unidentifiable``, never returned as numbers. The fit keeps them out, except for the stand-ins
the rule picks (identifiable when their partners are held at nominal), so the residuals stay
honest; their values are in ``.stand_ins`` and mean nothing alone.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd
from scipy.optimize import least_squares

from .._checks import finite_array
from ..errors import FitError, InputError
from .lengthmodel import identifiability, length_jacobian, parse_free
from .streamed_lm import levenberg_marquardt
from ..model._linalg import r_factor, r_factor_rows, single_threaded
from ..model.link import set_link, FIXTURE_LENGTH_MM
from ..model.robot import RobotModel

#: Default noise floor: MT 12 noise 0.2 µm rms with 0.5 µm quantisation, sqrt(0.2² + 0.5²/12).
NOISE_FLOOR_UM = float(np.hypot(0.2, 0.5 / np.sqrt(12.0)))
_LOSSES = ("linear", "soft_l1", "huber", "cauchy", "arctan")


@dataclass(frozen=True)
class IdentifyResult:
    """Outcome of an identification. ``values``/``std`` hold only identifiable parameters.

    ``stand_ins`` are unidentifiable parameters fitted only to absorb a combination they share
    with others (their numbers mean nothing alone); ``n_outliers`` counts residuals beyond three
    robust-loss scales; ``run_rms_mm`` is the residual rms of each run; ``success`` is False if
    the optimiser stopped on its evaluation limit.
    """

    values: dict
    std: dict
    correlation: pd.DataFrame
    covariance: pd.DataFrame
    unidentifiable: list
    condition_number: float
    residuals_mm: np.ndarray
    rms_mm: float
    message: str
    n_samples: int
    free: tuple
    success: bool
    loss: str = "linear"
    n_outliers: int = 0
    run_rms_mm: tuple = ()
    stand_ins: dict = field(default_factory=dict)

    @property
    def remaster_deg(self) -> dict:
        """Zero corrections to apply on the controller: ``−datum`` for each identified joint."""
        return {k.split(".", 1)[1]: -v for k, v in self.values.items() if k.startswith("datum_deg.")}

    def __str__(self) -> str:
        head = (f"identification: {self.n_samples} samples, rms {self.rms_mm * 1e3:.3f} um, "
                f"condition number {self.condition_number:.3g}, loss {self.loss}")
        rows = [f"{'parameter':<22}{'value':>13}{'std':>11}"]
        rows += [f"{k:<22}{v:13.6f}{self.std[k]:11.2e}" for k, v in self.values.items()]
        tail = [f"unidentifiable: {', '.join(self.unidentifiable)}"] if self.unidentifiable else []
        return "\n".join([head, *rows, *tail])

    def __repr__(self) -> str:
        vals = ", ".join(f"{k}={v:.5g}" for k, v in self.values.items())
        return (f"IdentifyResult({vals}; rms={self.rms_mm * 1e3:.3g} um, n={self.n_samples}, "
                f"unidentifiable={self.unidentifiable})")


def _weights(loss: str, r: np.ndarray, f_scale: float) -> np.ndarray:
    """IRLS weights ρ'(z), z = (r / f)², of scipy's robust losses (1 for the linear loss)."""
    z = (r / f_scale) ** 2
    if loss == "soft_l1":
        return 1.0 / np.sqrt(1.0 + z)
    if loss == "huber":
        return np.where(z <= 1.0, 1.0, 1.0 / np.sqrt(np.maximum(z, 1.0)))
    if loss == "cauchy":
        return 1.0 / (1.0 + z)
    if loss == "arctan":
        return 1.0 / (1.0 + z ** 2)
    return np.ones_like(r)


def _weighted_variance(w: np.ndarray, r: np.ndarray, n_fitted: int) -> float:
    """``sum(w r**2) / (sum(w) - n_fitted)`` (at least 1 in the denominator), single-threaded:
    a threaded BLAS dot of a long vector leaves its threads spinning after it returns."""
    with single_threaded():
        return float(w @ r ** 2 / max(w.sum() - n_fitted, 1.0))


def _solve(problem: dict, params, fit_idx, x, loss, f_scale, model=None):
    """Least squares over the parameters ``fit_idx`` (others held at ``x``).

    The plain (linear) loss: Levenberg–Marquardt on the streamed factor of ``[J | f]``
    (:mod:`~ballbar_lab.identification.streamed_lm`; no N × p Jacobian is held). Robust losses:
    scipy's trf on the whole Jacobian. Returns x, the solver's result (``status``, ``message``),
    and the model ``(pred, jac)`` at x when trf evaluated it last (saves one evaluation of the
    whole model), else None. ``model``: ``(pred, jac)`` at x if known (one evaluation fewer).
    """
    x = x.copy()
    idx = list(fit_idx)
    if loss == "linear":
        first = None
        if model is not None:
            pred, jac = model
            first = r_factor(-jac[:, idx], problem["length"] - pred)
        fit = levenberg_marquardt(_streamed_factor(problem, params, idx, x), x[idx],
                                  xtol=1e-10, ftol=1e-10, gtol=1e-10, max_nfev=200,
                                  factor0=first)
        x[idx] = fit.x
        return x, fit, None
    cache = {}
    # The solver sees residuals / sqrt(N): the same minimum, but the first trust region (in
    # units of the Jacobian's column norms, which grow as sqrt(N)) no longer shrinks with the
    # sample count, so the number of steps does not grow with N.
    n = problem["length"].size
    per_sample = 1.0 / np.sqrt(n)
    # One set of N-sized buffers for all evaluations: fresh arrays of 10**6 x p doubles cost
    # page faults on every call (they are above the allocator's reuse threshold).
    jac_buf, sub_buf = np.empty((n, len(params))), np.empty((n, len(idx)))

    def evaluate(z):
        key = z.tobytes()
        if key not in cache:
            cache.clear()   # the buffers now hold this evaluation only
            full = x.copy()
            full[idx] = z
            pred, jac = length_jacobian(problem["robot"], problem["q"], problem["balls"], params, full,
                                        problem["runs"], out=jac_buf)
            res = problem["length"] - pred
            res *= per_sample
            np.take(jac, idx, axis=1, out=sub_buf)
            np.multiply(sub_buf, -per_sample, out=sub_buf)
            cache[key] = (pred, jac, res, sub_buf)
        return cache[key]

    with single_threaded():   # robust losses: scipy's trf on the whole Jacobian
        res = least_squares(lambda z: evaluate(z)[2], x[idx], jac=lambda z: evaluate(z)[3],
                            method="trf", loss=loss, f_scale=f_scale * per_sample, x_scale="jac",
                            xtol=1e-10, ftol=1e-10, gtol=1e-10, max_nfev=200)
    x[idx] = res.x
    last = cache.get(np.asarray(res.x, dtype=float).tobytes())
    return x, res, (last[:2] if last is not None else None)


def _streamed_factor(problem: dict, params, idx, x):
    """``factor(z)`` for :func:`levenberg_marquardt`: the triangular factor of ``[J | f]`` (f the
    residuals length − prediction, J = df/dz) built a chunk of samples at a time."""
    k, n = len(idx), problem["length"].size

    def factor(z):
        full = x.copy()
        full[idx] = z

        def rows(lo, hi):
            pred, jac = length_jacobian(problem["robot"], problem["q"][lo:hi], problem["balls"],
                                        params, full, problem["runs"][lo:hi])
            block = np.empty((hi - lo, k + 1), order="F")   # factorised without a copy
            np.negative(jac[:, idx], out=block[:, :k])
            np.subtract(problem["length"][lo:hi], pred, out=block[:, k])
            return block
        return r_factor_rows(rows, n, k + 1)
    return factor


def _fit(robot, q, length, balls, runs, free, *, loss, f_scale_mm, noise_um, max_std, n_runs):
    params = parse_free(robot, free, n_runs)
    if loss not in _LOSSES:
        raise InputError(f"loss must be one of {_LOSSES}, got {loss!r}")
    n, p = length.size, len(params)
    if n < max(2 * p, p + 3):
        raise FitError(f"{n} samples are too few to fit {p} parameters (need at least "
                       f"{max(2 * p, p + 3)})")
    floor = (NOISE_FLOOR_UM if noise_um is None else float(noise_um)) * 1e-3
    if not floor > 0:
        raise InputError(f"noise_um must be positive, got {noise_um!r}")
    problem = {"robot": robot, "q": q, "length": length, "balls": balls, "runs": runs}
    x = np.zeros(p)
    sigma, fit_idx, res, f_scale = floor, None, None, 1.0
    pred, jac = length_jacobian(robot, q, balls, params, x, runs)
    for _ in range(4):  # decide → fit → re-decide at the solution with the residual noise
        info = identifiability(jac, params, sigma, max_std)
        if info.fitted == fit_idx:
            break
        fit_idx = info.fitted
        dropped = [k for k in range(p) if k not in fit_idx]
        at_x = (pred, jac) if not np.any(x[dropped]) else None   # the model at x, if x is unchanged
        x[dropped] = 0.0   # dropped ones return to nominal
        model = None
        if fit_idx:
            x, res, model = _solve(problem, params, fit_idx, x, "linear", 1.0, at_x)
            if loss != "linear":
                model = model or length_jacobian(robot, q, balls, params, x, runs)
                r0 = problem["length"] - model[0]
                f_scale = f_scale_mm or max(3 * 1.4826 * np.median(np.abs(r0 - np.median(r0))), floor)
                x, res, model = _solve(problem, params, fit_idx, x, loss, f_scale)
        pred, jac = model if model is not None else length_jacobian(robot, q, balls, params, x, runs)
        r = length - pred
        w = _weights(loss, r, f_scale)
        sigma = max(float(np.sqrt(_weighted_variance(w, r, len(fit_idx)))), floor)
    r = length - pred
    w = _weights(loss, r, f_scale)
    fitted = list(fit_idx)   # if the decision still moved on the last pass, report within the fit
    ident = [k for k in info.identifiable if k in fitted]
    names = [params[k].name for k in ident]
    if fitted:
        rw = r_factor(jac[:, fitted] * np.sqrt(w)[:, None])   # (J W^1/2) = Q R: R^T R = J^T W J
        s2 = _weighted_variance(w, r, len(fitted))
        cov_f = s2 * np.linalg.pinv(rw.T @ rw)
        pos = [fitted.index(k) for k in ident]
        cov = cov_f[np.ix_(pos, pos)]
    else:
        cov = np.zeros((0, 0))
    std = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    with np.errstate(divide="ignore", invalid="ignore"):
        corr = cov / np.outer(std, std)
    corr[~np.isfinite(corr)] = 0.0
    np.fill_diagonal(corr, 1.0)
    cond = np.inf
    if ident:
        jn = jac[:, ident] / np.linalg.norm(jac[:, ident], axis=0)
        cond = float(np.linalg.cond(r_factor(jn)))
    unident = [p.name for k, p in enumerate(params) if k not in ident]
    stand_ins = {params[k].name: float(x[k]) for k in fitted if k not in ident}
    success = res is None or res.status > 0
    parts = [res.message if res is not None else "nothing identifiable: no fit"]
    for g in info.groups:
        parts.append(f"not separable: {' + '.join(g)}")
    for k in range(p):
        if k in ident or any(params[k].name in g for g in info.groups):
            continue
        ratio = info.std_over_bound[k]
        parts.append(f"{params[k].name}: " + (f"predicted std {ratio:.3g} x its bound"
                                             if np.isfinite(ratio) else "no effect on the lengths"))
    if stand_ins:
        parts.append("fitted as stand-ins, not reported: " + ", ".join(stand_ins))
    rms = float(np.sqrt(np.mean(r ** 2)))
    run_rms = tuple(float(np.sqrt(np.mean(r[runs == k] ** 2))) for k in range(n_runs))
    outliers = int(np.sum(np.abs(r) > 3 * f_scale)) if loss != "linear" else 0
    r.flags.writeable = False
    return IdentifyResult(
        values={nm: float(x[k]) for nm, k in zip(names, ident)},
        std={nm: float(s) for nm, s in zip(names, std)},
        correlation=pd.DataFrame(corr, index=names, columns=names),
        covariance=pd.DataFrame(cov, index=names, columns=names),
        unidentifiable=unident, condition_number=cond, residuals_mm=r, rms_mm=rms,
        message="; ".join(parts), n_samples=n, free=tuple(p_.name for p_ in params), success=success,
        loss=loss, n_outliers=outliers, run_rms_mm=run_rms, stand_ins=stand_ins)


def _robot(robot) -> RobotModel:
    if not isinstance(robot, RobotModel):
        raise InputError(f"robot must be a RobotModel (the nominal model), got {type(robot).__name__}")
    return robot


def identify(robot: RobotModel, q_deg, length_mm, base_ball_mm, free, *, loss: str = "linear",
             f_scale_mm: float | None = None, noise_um: float | None = None,
             max_std: dict | None = None) -> IdentifyResult:
    """Fit datum errors and set-up to measured link lengths by nonlinear least squares.

    Model and cost (see the module docstring for every parameter name)::

        L_pred,i = |p(q_i; datum, geometry) − (b_nominal + Δb)| + link_length_mm
        minimise Σ ρ((L_meas,i − L_pred,i)²)       ρ: ``loss`` with scale ``f_scale_mm``

    Parameters
    ----------
    robot : RobotModel
        The nominal model (what the controller believes).
    q_deg : (N, dof) array_like
        Commanded joint angles in degrees, one row per sample.
    length_mm : (N,) array_like
        Measured absolute link lengths (ball centre to ball centre), mm.
    base_ball_mm : (3,) array_like
        Nominal base-ball centre in the robot base frame, mm.
    free : list of str
        Names of the parameters to fit.
    loss : {"linear", "soft_l1", "huber", "cauchy", "arctan"}
        Robust losses down-weight outliers; their scale ``f_scale_mm`` defaults to three robust
        standard deviations of the residuals of a first, linear fit.
    noise_um : float, optional
        Noise floor used to decide identifiability (default :data:`NOISE_FLOOR_UM`).
    max_std : dict, optional
        Bounds ``{"deg": ..., "mm": ...}`` on the standard error of an identifiable parameter.

    Returns
    -------
    IdentifyResult
        ``values``, ``std`` (name -> float, identifiable parameters only), ``correlation`` and
        ``covariance`` (DataFrames; covariance = s²·(JᵀWJ)⁻¹ with s² the (weighted) residual
        variance), ``unidentifiable``, ``condition_number`` (column-normalised Jacobian of the
        identifiable parameters), ``residuals_mm``, ``rms_mm``, ``message``, ``n_samples``.

    Raises
    ------
    InputError
        Wrong shapes, NaN/inf, unknown or duplicated parameter names, unknown loss.
    FitError
        Fewer than ``max(2p, p + 3)`` samples, or the ball within 1 mm of the base ball.

    Examples
    --------
    >>> from ballbar_lab.model.robot import fanuc_like
    >>> from ballbar_lab.model.inverse import PlanarChain, planar_ik
    >>> arm = fanuc_like()
    >>> chain = PlanarChain.of(arm, ("W", "U"), {"beta": -90.0})
    >>> ball = np.array([850.0, -100.0, 900.0])
    >>> t = np.radians(np.arange(0, 360, 5.0))
    >>> q = planar_ik(chain, ball + 200 * np.c_[np.cos(t), 0 * t, np.sin(t)])
    >>> true = arm.with_datum_errors({"U": 0.05})
    >>> length = np.linalg.norm(true.tool_position_mm(q) - (ball + [0.3, 0, -0.2]), axis=1)
    >>> fit = identify(arm, q, length, ball, ["datum_deg.U", "base_ball_mm.x", "base_ball_mm.z",
    ...                                      "base_ball_mm.y"])
    >>> {k: round(v, 6) for k, v in fit.values.items()}
    {'datum_deg.U': 0.05, 'base_ball_mm.x': 0.3, 'base_ball_mm.z': -0.2}
    >>> fit.unidentifiable       # the ball and the base ball stay in one plane: y is invisible
    ['base_ball_mm.y']
    """
    robot = _robot(robot)
    q = finite_array(q_deg, "q_deg", ndim=2)
    if q.shape[1] != robot.dof:
        raise InputError(f"q_deg must have shape (N, {robot.dof}) for joints {robot.joint_names}, "
                         f"got {q.shape}")
    length = finite_array(length_mm, "length_mm", ndim=1)
    if length.size != q.shape[0]:
        raise InputError(f"length_mm has {length.size} samples but q_deg has {q.shape[0]} rows")
    if np.any(length <= 0):
        raise InputError("length_mm must hold positive absolute lengths")
    ball = finite_array(base_ball_mm, "base_ball_mm", shape=(3,))
    return _fit(robot, q, length, ball[None], np.zeros(q.shape[0], dtype=int), free, loss=loss,
                f_scale_mm=f_scale_mm, noise_um=noise_um, max_std=max_std, n_runs=1)


def run_lengths_mm(run, link=None) -> np.ndarray:
    """Absolute lengths of a Run: ``fixture_length + Σ extensions + reading − fixture_reading``.

    ``link`` may be None (use ``run.meta["link"]``, else the ``length_mm`` column), a LinkSetting,
    a dict like ``meta["link"]``, or an array of lengths. Out-of-travel readings raise.
    """
    if link is None:
        link = run.meta.get("link")
        if link is None:
            if run.length_mm is None:
                raise InputError("the run has neither a link setting in meta['link'] nor a "
                                 "length_mm column")
            return finite_array(run.length_mm, "run length_mm", ndim=1)
    if isinstance(link, dict):
        try:
            link = set_link(link["fixture_reading_mm"], link.get("extensions_mm", ()),
                            fixture_length_mm=link.get("fixture_length_mm", FIXTURE_LENGTH_MM))
        except KeyError:
            raise InputError("a link dict needs fixture_reading_mm (and extensions_mm)") from None
    if hasattr(link, "length_mm") and hasattr(link, "fixture_reading_mm"):
        if run.reading_mm is None:
            raise InputError("the run has no reading_mm column to convert with its link setting")
        return link.length_mm(finite_array(run.reading_mm, "run reading_mm", ndim=1))
    return finite_array(link, "lengths", ndim=1)


def identify_runs(robot: RobotModel, runs, links=None, base_ball_mm=None, free=(), *,
                  loss: str = "linear", f_scale_mm: float | None = None,
                  noise_um: float | None = None, max_std: dict | None = None) -> IdentifyResult:
    """One fit over several Runs (circles, gamma turns, beta trammels, joint sweeps, ...).

    Each run needs ``q_deg.<joint>`` columns for every joint of ``robot``; its lengths come from
    :func:`run_lengths_mm` with ``links[k]`` (None: the run's own link setting). ``base_ball_mm``
    is one nominal ball ``(3,)`` for every run or one per run ``(R, 3)``. Set-up names without a
    suffix are shared by every run; ``base_ball_mm.x@k`` / ``link_length_mm@k`` belong to run k
    (``@0+2``: runs 0 and 2). The keywords are those of :func:`identify`. ``run_rms_mm`` gives the
    residual rms per run; residuals are stacked in run order.
    """
    robot = _robot(robot)
    runs = list(runs)
    if not runs:
        raise InputError("runs must hold at least one Run")
    links = [None] * len(runs) if links is None else list(links)
    if len(links) != len(runs):
        raise InputError(f"links has {len(links)} entries for {len(runs)} runs")
    if base_ball_mm is None:
        raise InputError("base_ball_mm is required: the nominal base-ball centre(s)")
    balls = finite_array(base_ball_mm, "base_ball_mm")
    balls = np.tile(balls, (len(runs), 1)) if balls.shape == (3,) else balls
    if balls.shape != (len(runs), 3):
        raise InputError(f"base_ball_mm must have shape (3,) or ({len(runs)}, 3), got {balls.shape}")
    lengths = []
    for k, (run, link) in enumerate(zip(runs, links)):
        if run.q_deg is None:
            raise InputError(f"run {k} has no q_deg.<joint> columns (commanded joint angles)")
        extra = set(run.joint_names) - set(robot.joint_names)
        missing = [j for j in robot.joint_names if j not in run.joint_names]
        if missing or extra:
            raise InputError(f"run {k}: joints {run.joint_names} do not match the model's "
                             f"{robot.joint_names}")
        length = run_lengths_mm(run, link)
        if length.size != len(run):
            raise InputError(f"run {k}: {length.size} lengths for {len(run)} samples")
        lengths.append(length)
    q = np.empty((sum(len(run) for run in runs), robot.dof))   # filled once, column by column
    start = 0
    for k, run in enumerate(runs):
        for i, j in enumerate(robot.joint_names):
            q[start:start + len(run), i] = finite_array(run.column(f"q_deg.{j}"), f"run {k} q_deg")
        start += len(run)
    index = np.concatenate([np.full(len(l_), k) for k, l_ in enumerate(lengths)])
    return _fit(robot, q, np.concatenate(lengths), balls, index, free, loss=loss,
                f_scale_mm=f_scale_mm, noise_um=noise_um, max_std=max_std, n_runs=len(runs))
