"""Trammelling workflows over a Source: set-up geometry, link setting, gamma centring.

Every step plans its runs from the nominal model and the results measured so far (never from a
simulator's truth), asks the source for them, and analyses them with :mod:`ballbar_lab.analysis.trammel`.
The beta trammel, offset trammel, gamma datum and the whole-wrist sequence that build on these
live in :mod:`ballbar_lab.procedures.wrist`.

Set-up (:func:`trammel_setup`): theta, W, U, alpha at 0, beta at +90° (tool perpendicular to the
forearm), base ball on the gamma axis a distance h ahead of the wrist so that the link reads
``L = sqrt(ρ² + h²)`` with ρ = sqrt(t'² + t²). Gamma angles: the ball's angle about the gamma axis
is ``φ = q_gamma + phase`` in frame 3 (x3, y3), the frame gamma turns in; ``phase`` is the ball's
polar angle there at gamma = 0 by the model (33.69° at beta = +90°, 146.31° at −90° for
:func:`~ballbar_lab.model.robot.fanuc_like`). Centring offsets are in (x3, y3); the base-ball move that
cancels an offset e is ``−(e_x·x3 + e_y·y3)`` in the base frame.

Example
-------
>>> from ballbar_lab.procedures import virtual_source
>>> setup = trammel_setup()
>>> src = virtual_source(1, base_ball_mm=setup.base_ball_mm + [0.0, 0.3, -0.4])
>>> c = gamma_centring_procedure(src, setup, plan_link(348.0, 356.0).link, n_samples=720)
>>> c.converged, round(c.offsets_mm[0], 3), c.offset_magnitude_mm < 0.001
(True, 0.5, True)
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, replace

import numpy as np

from ..analysis import trammel as tr
from .._checks import finite_array, is_whole, positive
from ..errors import FitError, InputError, PlanError, RunFileError
from ..files.run import Run
from ..model.link import LinkSetting, TravelWarning, link_for
from ..model.robot import RobotModel, fanuc_like
from ..model.wrist_geometry import trammel_geometry

__all__ = ["TrammelSetup", "trammel_setup", "LinkSettingResult", "plan_link", "set_link_procedure",
           "CentringIteration", "GammaCentringResult", "gamma_centring_procedure", "analyse_gamma_turn"]


def _table(title: str, rows) -> str:
    width = max(len(k) for k, _ in rows)
    return "\n".join([title] + [f"  {k:<{width}}  {v}" for k, v in rows])


def _frame3(model: RobotModel, q_deg):
    """Origin, rotation (columns x3, y3, z3) of the frame gamma turns in, for one pose."""
    f = model.frames(q_deg)[0, model.joint_index(model.role("wrist_roll"))]
    return f[:3, 3], f[:3, :3]


def _ball_polar(model: RobotModel, q_deg):
    """Ball's radius ρ, polar angle (deg, gamma set to 0) and axial coordinate in frame 3."""
    q = np.array(q_deg, dtype=float)
    q[model.joint_index(model.role("wrist_roll"))] = 0.0
    o, R = _frame3(model, q)
    p = R.T @ (model.tool_position_mm(q) - o)
    return float(np.hypot(p[0], p[1])), float(np.degrees(np.arctan2(p[1], p[0]))), float(p[2])


def _with(q_deg, model: RobotModel, joints: dict) -> np.ndarray:
    q = np.array(q_deg, dtype=float)
    for j, v in joints.items():
        q[model.joint_index(j)] = v
    return q


# ---- set-up and link ---------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class TrammelSetup:
    """Nominal trammel set-up: pose (beta +90°, gamma 0), base ball on the gamma axis, geometry."""

    nominal: RobotModel
    pose_deg: np.ndarray
    base_ball_mm: np.ndarray
    axial_mm: float
    ball_radius_mm: float
    arm_mm: float
    lateral_mm: float
    link_length_mm: float
    bend_minus_deg: float = -90.0
    sign: float = 1.0
    flange_per_deg: float = 0.0
    #: The model's ``a_mm`` of the roll row per mm of the offset s the offset trammel measures:
    #: −1 on the paper's arm, +1 where the roll frame's x axis points along the ball's arm at the
    #: first bend angle (irb140, kr_class, ur5); from the model (:func:`trammel_setup`).
    a_mm_per_offset: float = -1.0

    @property
    def roll(self) -> str:
        return self.nominal.role("wrist_roll")

    @property
    def bend(self) -> str:
        return self.nominal.role("wrist_bend")

    @property
    def bend_plus_deg(self) -> float:
        return float(self.pose_deg[self.nominal.joint_index(self.bend)])

    def offset_parameters(self, offset_mm: float) -> dict:
        """The model parameter an offset s is (``{"a_mm.<roll>": a_mm_per_offset · s}``)."""
        return {f"a_mm.{self.roll}": self.a_mm_per_offset * float(offset_mm)}

    def circle_centre_mm(self, axial_mm: float = 0.0) -> np.ndarray:
        """Point of the roll axis in the ball circle's plane, moved ``axial_mm`` along the axis (away
        from the roll's frame origin: ahead of the wrist)."""
        o, R = _frame3(self.nominal, self.pose_deg)
        z_c = _ball_polar(self.nominal, self.pose_deg)[2]
        return o + (z_c + (1.0 if z_c >= 0 else -1.0) * axial_mm) * R[:, 2]

    def __repr__(self) -> str:
        return (f"TrammelSetup(link_length_mm={self.link_length_mm:.3f}, axial_mm={self.axial_mm:.3f}, "
                f"ball_radius_mm={self.ball_radius_mm:.3f})")


def trammel_setup(nominal: RobotModel | None = None, link_length_mm: float = 352.0,
                  pose_deg=None) -> TrammelSetup:
    """The nominal set-up for a link of ``link_length_mm`` (h = sqrt(L² − ρ²), ≈ 302 mm for 352).

    The wrist roll at 0, the bend where the ball's arm is perpendicular to the roll axis (+90° on
    the paper's arm), t' and t, the second bend angle, the datum sign and a flange datum's effect
    from the model (:func:`~ballbar_lab.model.wrist_geometry.trammel_geometry`, which refuses a
    wrist that does not support the trammel).

    >>> s = trammel_setup()
    >>> round(s.axial_mm, 3), round(s.ball_radius_mm, 3), s.base_ball_mm.round(3).tolist()
    (302.331, 180.278, [1152.331, -0.0, 1050.0])
    """
    model = fanuc_like() if nominal is None else nominal
    pose = np.zeros(model.dof) if pose_deg is None else finite_array(pose_deg, "pose_deg", shape=(model.dof,))
    geo = trammel_geometry(model, pose)
    pose = _with(pose, model, {model.role("wrist_roll"): 0.0, model.role("wrist_bend"): geo.bend_plus_deg})
    length = positive(link_length_mm, "link_length_mm")
    rho, _, z_c = _ball_polar(model, pose)
    if length <= rho:
        raise InputError(f"link_length_mm = {length:g} must exceed the ball's radius about the gamma "
                         f"axis, {rho:.3f} mm")
    h = float(np.sqrt(length ** 2 - rho ** 2))
    o, R = _frame3(model, pose)
    ahead = 1.0 if z_c >= 0 else -1.0  # the wrist lies on this side of the roll's frame origin
    return TrammelSetup(model, pose, o + (z_c + ahead * h) * R[:, 2], h, rho, geo.arm_mm, geo.lateral_mm, length,
                        geo.bend_minus_deg, geo.sign, geo.flange_per_deg,
                        _a_mm_per_offset(model, pose, geo))


def _a_mm_per_offset(model: RobotModel, pose: np.ndarray, geo) -> float:
    """How the roll row's ``a_mm`` maps onto the offset s the trammel reads (±1, by the model).

    s is what A − B = r(second bend) − r(first bend) gives (:func:`ballbar_lab.analysis.trammel.offset_error`);
    a small ``a_mm`` of the roll row changes those ball radii, and its sign against s depends on how
    the roll frame's x axis lies against the ball's arm.
    """
    bend, step = model.role("wrist_bend"), 1e-3
    moved = model.with_parameters({f"a_mm.{model.role('wrist_roll')}": step}, add=True)
    r_plus, r_minus = (_ball_polar(moved, _with(pose, moved, {bend: b}))[0]
                       for b in (geo.bend_plus_deg, geo.bend_minus_deg))
    s = tr.offset_error(r_minus - r_plus, geo.arm_mm, geo.lateral_mm)
    if abs(s) < 0.5 * step:
        raise PlanError(f"robot {model.name!r}: the roll row's a_mm does not move the ball's radius about the "
                        f"{model.role('wrist_roll')} axis; the offset trammel cannot see the beta-gamma offset")
    return float(np.round(step / s, 6))


@dataclass(frozen=True, eq=False)
class LinkSettingResult:
    """The link as set: extensions, fixture reading, the span planned and the travel it uses."""

    link: LinkSetting
    extensions: tuple
    min_length_mm: float
    max_length_mm: float
    reading_span_mm: tuple
    travel_used: float
    warning: str | None
    run: Run | None = None

    def length_mm(self, reading_mm):
        """Absolute length for later reading(s)."""
        return self.link.length_mm(reading_mm)

    def __repr__(self) -> str:
        return (f"LinkSettingResult(extensions={self.extensions}, fixture_reading_mm="
                f"{self.link.fixture_reading_mm:.4f}, travel_used={self.travel_used:.2f})")

    def __str__(self) -> str:
        lo, hi = self.reading_span_mm
        return _table("link setting", [
            ("extensions", ", ".join(self.extensions) or "none"),
            ("base length", f"{self.link.base_length_mm:.4f} mm (fixture {self.link.fixture_length_mm:.3f})"),
            ("fixture reading", f"{self.link.fixture_reading_mm:.4f} mm"),
            ("planned lengths", f"{self.min_length_mm:.3f} .. {self.max_length_mm:.3f} mm"),
            ("readings", f"{lo:.3f} .. {hi:.3f} mm ({100 * self.travel_used:.0f} % of travel)"),
            ("warning", self.warning or "none")])


def _checked(link: LinkSetting, names: tuple, lo: float, hi: float) -> LinkSettingResult:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", TravelWarning)
        used = link.check_plan(lo, hi)        # raises beyond the travel
    message = None
    for w in caught:
        message = str(w.message)
        warnings.warn(message, TravelWarning, stacklevel=3)
    span = tuple(float(r) for r in link.reading_mm(np.array([lo, hi])))
    return LinkSettingResult(link, tuple(names), lo, hi, span, float(used), message)


def plan_link(min_length_mm: float, max_length_mm: float, *, fixture_reading_mm: float | None = None,
              kit_mm: dict | None = None) -> LinkSettingResult:
    """Choose extensions for a test spanning ``min..max`` length and check the gauge travel.

    With no ``fixture_reading_mm`` the gauge is taken as set so that the span's middle reads mid
    travel. Warns (:class:`~ballbar_lab.model.link.TravelWarning`) above 80 % of the travel and raises
    :class:`~ballbar_lab.errors.OutOfTravelError` beyond it.

    Examples
    --------
    >>> r = plan_link(348.0, 356.0)
    >>> r.extensions, round(r.link.length_mm(6.0), 3), round(r.travel_used, 3)
    (('E150',), 352.0, 0.667)
    """
    lo, hi = positive(min_length_mm, "min_length_mm"), positive(max_length_mm, "max_length_mm")
    if hi < lo:
        raise InputError(f"max_length_mm = {hi:g} is below min_length_mm = {lo:g}")
    link = link_for(0.5 * (lo + hi), kit_mm=kit_mm, fixture_reading_mm=fixture_reading_mm)
    return _checked(link, link.extension_names, lo, hi)


def set_link_procedure(source, min_length_mm: float, max_length_mm: float, *,
                       fixture_reading_mm: float | None = None, kit_mm: dict | None = None) -> LinkSettingResult:
    """Set the link for a planned span on a source; records a ``link_setting`` Run.

    A virtual source's operator sets the gauge so that the span's middle reads mid travel; on
    hardware the operator is asked (``source.ask``) for the reading taken in the 200.017 mm fixture.
    """
    if fixture_reading_mm is None and not source.simulated:
        plan = plan_link(min_length_mm, max_length_mm, kit_mm=kit_mm)
        reply = source.ask(f"Fit extensions {', '.join(plan.extensions) or 'none'}, set the link in the "
                           f"fixture so that it reads about {plan.link.fixture_reading_mm:.3f} mm, then "
                           "type the reading (mm).")
        try:
            fixture_reading_mm = float(reply)
        except (TypeError, ValueError):
            raise InputError(f"the fixture reading must be a number in mm, got {reply!r}") from None
    result = plan_link(min_length_mm, max_length_mm, fixture_reading_mm=fixture_reading_mm, kit_mm=kit_mm)
    run = Run.from_columns({"reading_mm": [result.link.fixture_reading_mm]}, procedure="link_setting",
                           simulated=bool(source.simulated), link=result.link.to_dict(),
                           extensions=list(result.extensions))
    return replace(result, run=run)


# ---- gamma turns -------------------------------------------------------------------------------
def _turn(source, q_start, link: LinkSetting, angles_deg, n_samples: int, speed_deg_s: float,
          procedure: str, **meta) -> Run:
    sweep = float(np.sum(np.abs(np.diff(angles_deg))))
    interval = max(sweep / speed_deg_s / n_samples, link.transducer.min_read_interval_s)
    return source.joint_move(q_start, source.nominal.role("wrist_roll"), list(angles_deg), link=link,
                             speed_deg_s=speed_deg_s,
                             interval_s=interval, procedure=procedure, **meta)


def _moving(run: Run, link: LinkSetting, joint: str | None = None):
    """Commanded roll angle and absolute lengths of the samples while the roll moves (dwell dropped).

    The moving joint is ``joint``, else the Run's ``moving_joint``, else its one moving ``q_deg`` column.
    """
    joint = joint or run.meta.get("moving_joint")
    if joint is None:
        moving_cols = [c for c in run.columns if c.startswith("q_deg.") and np.ptp(run.column(c)) > 0]
        joint = moving_cols[0].split(".", 1)[1] if len(moving_cols) == 1 else ""
    column = f"q_deg.{joint}"
    if not joint or column not in run.columns:
        raise RunFileError(f"{run.procedure} run has no q_deg column of its moving joint ({joint or 'unknown'}): "
                           "the trammel analysis reads the commanded angle of every sample from the Run")
    g = run.column(column)
    moving = np.flatnonzero(np.diff(g) != 0)
    if moving.size == 0:
        raise FitError("gamma does not move in this run")
    keep = slice(moving[0], moving[-1] + 2)
    return g[keep], np.asarray(link.length_mm(run.column("reading_mm")[keep]))


def analyse_gamma_turn(run: Run, link: LinkSetting, phase_deg: float, ball_radius_mm: float) -> tr.GammaCentring:
    """:func:`ballbar_lab.analysis.trammel.gamma_centring` of a recorded turn, with φ = q_gamma + ``phase_deg``."""
    g, length = _moving(run, link)
    return tr.gamma_centring(g + phase_deg, length, ball_radius_mm)


@dataclass(frozen=True, eq=False)
class CentringIteration:
    """One centring turn: its Run, the fit, and the base-ball move requested after it (None: last)."""

    run: Run
    fit: tr.GammaCentring
    move_mm: np.ndarray | None

    def __repr__(self) -> str:
        return f"CentringIteration(offset_um={self.fit.offset_magnitude_mm * 1e3:.3f}, moved={self.move_mm is not None})"


@dataclass(frozen=True, eq=False)
class GammaCentringResult:
    """Iterative centring: one entry per gamma turn; the last is the verification turn."""

    iterations: tuple
    converged: bool
    tolerance_mm: float
    message: str

    @property
    def n_moves(self) -> int:
        return sum(it.move_mm is not None for it in self.iterations)

    @property
    def final(self) -> tr.GammaCentring:
        return self.iterations[-1].fit

    @property
    def offset_mm(self) -> np.ndarray:
        return self.final.offset_mm

    @property
    def offset_magnitude_mm(self) -> float:
        return self.final.offset_magnitude_mm

    @property
    def offsets_mm(self) -> list:
        """|e| of every turn, in order."""
        return [it.fit.offset_magnitude_mm for it in self.iterations]

    def __repr__(self) -> str:
        return (f"GammaCentringResult(converged={self.converged}, n_moves={self.n_moves}, "
                f"offset_um={self.offset_magnitude_mm * 1e3:.3f})")

    def __str__(self) -> str:
        rows = [("turn", "     |e| µm      e_x µm      e_y µm   move (x, y, z) µm")]
        for k, it in enumerate(self.iterations, 1):
            e = it.fit.offset_mm * 1e3
            move = "-" if it.move_mm is None else "(" + ", ".join(f"{v * 1e3:.2f}" for v in it.move_mm) + ")"
            rows.append((str(k), f"{it.fit.offset_magnitude_mm * 1e3:11.3f} {e[0]:11.3f} {e[1]:11.3f}   {move}"))
        rows.append(("result", self.message))
        return _table("gamma centring", rows)


def gamma_centring_procedure(source, setup: TrammelSetup, link: LinkSetting, *, tolerance_mm: float = 0.001,
                             max_moves: int = 4, n_samples: int = 1080, speed_deg_s: float = 20.0,
                             ball_radius_mm: float | None = None) -> GammaCentringResult:
    """Measure, move the base ball by −e, measure again, until |e| + 3σ < ``tolerance_mm``.

    Each iteration is one 360° gamma turn at the set-up pose (a Run, procedure ``gamma_turn``);
    the turn that finds |e| below tolerance closes the loop and serves as Link 1 of the beta trammel.
    σ is the fit's standard error of e, so a centred verdict holds for the true offset too. After
    ``max_moves`` moves the result says ``converged=False`` (the beta trammel still works: it uses
    the centred length sqrt(c0 − e²)). With the virtual operator's 2 % placement error a 2 mm offset
    takes 2 moves, now and then 3.

    Raises
    ------
    OutOfTravelError : a reading outside the gauge's travel (base ball far off the axis).
    """
    tol = positive(tolerance_mm, "tolerance_mm")
    if not is_whole(max_moves, 0):
        raise InputError(f"max_moves must be an integer ≥ 0, got {max_moves!r}")
    rho = setup.ball_radius_mm if ball_radius_mm is None else positive(ball_radius_mm, "ball_radius_mm")
    _, phase, _ = _ball_polar(setup.nominal, setup.pose_deg)
    g0 = float(setup.pose_deg[setup.nominal.joint_index(setup.roll)])
    _, R = _frame3(setup.nominal, setup.pose_deg)
    iterations = []
    while True:
        run = _turn(source, setup.pose_deg, link, [g0, g0 + 360.0], n_samples, speed_deg_s, "gamma_turn",
                    iteration=len(iterations) + 1)
        fit = analyse_gamma_turn(run, link, phase, rho)
        done = fit.offset_magnitude_mm + 3.0 * float(np.max(fit.std_offset_mm)) < tol  # below tol with margin
        if done or len(iterations) >= max_moves:
            iterations.append(CentringIteration(run, fit, None))
            break
        move = -(R[:, 0] * fit.offset_mm[0] + R[:, 1] * fit.offset_mm[1])
        source.move_base_ball(move)
        iterations.append(CentringIteration(run, fit, move))
    moves = len(iterations) - 1
    msg = (f"centred to {fit.offset_magnitude_mm * 1e3:.3f} µm after {moves} move(s)" if done else
           f"not centred: {fit.offset_magnitude_mm * 1e3:.3f} µm after {moves} move(s) "
           f"(tolerance {tol * 1e3:.3f} µm)")
    return GammaCentringResult(tuple(iterations), bool(done), tol, msg)
