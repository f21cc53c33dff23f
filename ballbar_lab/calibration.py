"""The whole calibration in the paper's order, and its report.

:func:`calibrate` runs every step on one source (the virtual robot, or hardware and an operator),
computing only from the Runs it records and the nominal model:

0. **as found**: teach the circle centre, run one circle (the *before* circle);
1. **wrist trammel** (:func:`~ballbar_lab.procedures.wrist.wrist_trammel`): set the link against
   the 200.017 mm fixture, centre the base ball on the gamma axis, Link 1 / Link 2 and the
   offset trammel (s), remaster beta by −(θi + θj) and measure both lengths again, the gamma
   datum trammel, remaster gamma;
2. **U zero**: teach the circle centre again, the U sweep with gear compensation from joint
   sweeps of U and W (:func:`~ballbar_lab.procedures.contouring.find_u_zero`), remaster U; the
   coarse sweep is the paper's ±0.5° where the arm's circles stay inside the sync window, narrower
   on a longer lever (:func:`~ballbar_lab.procedures.sweep_model.coarse_u_offsets_deg`; kr_class);
3. **as left**: teach again (the joint sweeps moved the base ball), one circle (the *after*
   circle); the tripod back on the gamma axis, centred, and the checks repeated: Link 1 − Link 2
   must be the offset's effect alone, the beta and gamma trammels must read ≈ 0;
4. optionally (``identify=True``) the one-shot identification of all six datums as left
   (:func:`one_shot_identification`): what remains, theta, W and alpha included.

Any arm with the roles and a roll–bend wrist whose axes meet runs the same route (the catalogue's
four, ``tests/test_calibrate_any_robot.py``); a wrist without that geometry is refused by the
trammel set-up with the reason (:func:`~ballbar_lab.model.wrist_geometry.trammel_geometry`).

What the paper's route cannot see: the datums of theta, W and alpha (none of its runs moves
them in a way that changes the link length differently from a set-up change; an alpha datum
error even enters the beta trammel as −(t/t')·α). The beta–gamma offset s is measured but is a
length, not a zero: no remastering removes it, and on the circle it looks like a U zero change
of about −s/ℓ (ℓ: U axis to ball), which the U sweep therefore includes
(:attr:`CalibrationReport.offset_u_equivalent_deg`).

``ballbar-lab calibrate`` would call ``calibrate(virtual_source(seed, errors))`` (or a
:class:`~ballbar_lab.procedures.HardwareSource`) and print ``str(report)``, ``report.table()``,
``report.verification()`` and ``report.runs_table()``.

Example
-------
>>> from ballbar_lab.model.errormodel import ErrorModel
>>> from ballbar_lab.procedures import virtual_source
>>> errors = ErrorModel(datum_deg={"U": 0.1, "beta": 0.3, "gamma": -0.1})
>>> r = calibrate(virtual_source(0, errors))
>>> print({j: round(v, 3) for j, v in r.found_deg.items()})
{'beta': 0.3, 'gamma': -0.1, 'U': 0.1}
>>> print(round(r.before.analysis.band_mm, 2), round(r.after.analysis.band_mm, 3))
0.54 0.002
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from ._checks import finite_array
from .identification.design import recommended_tests
from .model.errormodel import ErrorModel
from .errors import InputError
from .identification.identify import IdentifyResult, identify_runs
from .analysis.compensation import compensate
from .analysis.contour import analyse_circle
from .procedures.contouring import CircleTest, UZeroResult, circle_test, find_u_zero
from .procedures.trammel import GammaCentringResult, gamma_centring_procedure, set_link_procedure, trammel_setup
from .procedures.wrist import (BetaTrammelResult, GammaDatumResult, WristTrammelResult, beta_trammel_procedure,
                               gamma_datum_procedure, wrist_trammel)
from .virtual.simulate import circle_teach_pose_deg
from .procedures.geometry import GeometryCalibration, geometry_calibration  # noqa: F401 - re-exported

__all__ = ["CalibrationReport", "calibrate", "teach_circle_centre", "offset_u_equivalent_deg",
           "one_shot_identification"]

#: Which step finds each datum, by joint role (the others the paper's route does not measure).
FOUND_BY = {"wrist_bend": "beta trammel (theta_i + theta_j)", "wrist_roll": "gamma datum trammel",
            "elbow": "U zero sweep, gear-compensated"}
NOT_SEEN = "not measured by the paper's route"


class _Recorder:
    """The source, keeping every Run it hands out with the step it belongs to."""

    def __init__(self, source):
        self._source, self.step, self.runs = source, "", []

    def __getattr__(self, name):
        return getattr(self._source, name)

    def circle(self, *args, **kw):
        self.runs.append((self.step, self._source.circle(*args, **kw)))
        return self.runs[-1][1]

    def joint_move(self, *args, **kw):
        self.runs.append((self.step, self._source.joint_move(*args, **kw)))
        return self.runs[-1][1]


def teach_circle_centre(source) -> None:
    """Set the base ball where the robot's ball is at the circle's teach pose (W = U = 0, tool down).

    The operator jogs the robot there and sets the tripod's ball into the ball cup; the controller
    records the nominal position, the base ball sits where the *physical* arm put the ball
    (:func:`~ballbar_lab.virtual.simulate.taught_base_ball_mm`). On the virtual cell the simulated
    operator does exactly that; on hardware the operator is asked.
    """
    source.teach_base_ball(circle_teach_pose_deg(source.nominal))


def offset_u_equivalent_deg(nominal, offset_mm: float) -> float:
    """U zero change that moves the circle's ball as the beta–gamma offset ``s`` does (deg).

    Nominal model at the teach pose: the ball's displacement ``dp`` for the roll row's ``a_mm`` an
    offset s is (−s on the paper's arm, :meth:`~ballbar_lab.procedures.trammel.TrammelSetup.offset_parameters`)
    projected on U's column of the Jacobian, ``J_U · dp / |J_U|²``.

    >>> from ballbar_lab.model.robot import fanuc_like
    >>> round(offset_u_equivalent_deg(fanuc_like(), 0.015), 5)
    -0.00117
    """
    q = circle_teach_pose_deg(nominal)
    moved = nominal.with_parameters(trammel_setup(nominal).offset_parameters(offset_mm), add=True)
    dp = moved.tool_position_mm(q) - nominal.tool_position_mm(q)
    j_u = nominal.jacobian_mm_per_deg(q[None])[0][:, nominal.joint_index(nominal.role("elbow"))]
    return float(j_u @ dp / (j_u @ j_u))


def _rms(x) -> float:
    return float(np.sqrt(np.mean(np.square(x))))


@dataclass(frozen=True, eq=False, repr=False)
class CalibrationReport:
    """Everything :func:`calibrate` measured, remastered and verified.

    ``truth`` / ``as_left`` are the simulator's error models before and after (None on
    hardware): they are read for the report only, never by a step. ``runs`` holds
    ``(step, Run)`` pairs in recording order; ``remastering_deg`` the zero changes applied.
    """

    before: CircleTest
    wrist: WristTrammelResult
    u_zero: UZeroResult
    after: CircleTest
    check_centring: GammaCentringResult
    check_beta: BetaTrammelResult
    check_gamma: GammaDatumResult
    remastering_deg: dict
    runs: tuple
    nominal: object
    truth: ErrorModel | None = None
    as_left: ErrorModel | None = None
    one_shot: IdentifyResult | None = None

    @property
    def found_deg(self) -> dict:
        """The datum errors found (physical − reported), joint -> deg."""
        role = self.nominal.role
        return {role("wrist_bend"): self.wrist.beta.datum_error_deg,
                role("wrist_roll"): self.wrist.gamma.datum_error_deg, role("elbow"): self.u_zero.datum_error_deg}

    @property
    def offset_mm(self) -> float:
        """The beta–gamma offset s (the model's ``a_mm.gamma`` is −s on the paper's arm)."""
        return float(self.wrist.beta.trammel.offset_mm)

    @property
    def offset_u_equivalent_deg(self) -> float:
        return offset_u_equivalent_deg(self.nominal, self.offset_mm)

    @property
    def message(self) -> str:
        """One line: what was found and remastered, and the circle band before and after."""
        f = ", ".join(f"{j} {v:+.4f}" for j, v in self.found_deg.items())
        return (f"datum errors {f} deg found and remastered; offset s {self.offset_mm * 1e3:+.2f} um; circle "
                f"band {self.before.analysis.band_mm * 1e3:.1f} -> {self.after.analysis.band_mm * 1e3:.1f} um")

    @property
    def robot_time_s(self) -> float:
        """Sum of the runs' durations (their ``time_s`` spans)."""
        return float(sum(np.ptp(run.time_s) for _, run in self.runs))

    @property
    def _zero_changes_since_sweeps(self) -> dict:
        """Zero changes applied to the swept joints after their joint sweeps (the remastering)."""
        return {j: v for j, v in self.remastering_deg.items() if j in self.u_zero.gear}

    @property
    def after_compensated(self):
        """The after circle with the measured gear error and backlash subtracted.

        The gear tables are keyed to the zero the joint sweeps ran at; the after circle runs
        after the remastering, so each swept joint's table is read that much further on.
        """
        a = self.after
        r = compensate(a.circle.radius_mm, self.nominal, a.q_cmd_deg, a.centre_mm, gear=self.u_zero.gear,
                       backlash_deg=self.u_zero.backlash_deg, zero_change_deg=self._zero_changes_since_sweeps)
        return analyse_circle(a.circle.angle_deg, r.radius_mm, a.analysis.nominal_radius_mm)

    @property
    def floor_band_mm(self) -> float:
        """Band the measured gear error and backlash alone predict on the after circle."""
        return float(np.ptp(self.after.analysis.deviation_mm - self.after_compensated.deviation_mm))

    def _gear_rows(self, truth):
        """Gear error and backlash per joint: rms over the after circle's commanded angles."""
        rows, q, found_gear = [], self.after.q_cmd_deg, self.u_zero.gear
        by_joint = self.nominal.joint_index
        seen = truth.commanded_gear() if truth else {}  # the truth in the sweeps' frame (zeros as found)
        for j in sorted(set(truth.gear if truth else ()) | set(found_gear), key=by_joint):
            qj = q[:, by_joint(j)] + self._zero_changes_since_sweeps.get(j, 0.0)
            given = seen[j].error_deg(qj) if j in seen else np.zeros_like(qj)
            found = found_gear[j].error_deg(qj) if j in found_gear else np.zeros_like(qj)
            g = _rms(given) if truth else np.nan
            rows.append((f"gear {j} (rms over the circle)", "deg", g, _rms(found),
                         _rms(found - given) if truth else np.nan, np.nan, g,
                         f"joint sweep of {j}; difference: rms of found - truth; compensated in the analysis"))
        found_bl = self.u_zero.backlash_deg
        for j in sorted(set(truth.backlash_deg if truth else ()) | set(found_bl), key=by_joint):
            given = truth.backlash_deg.get(j, 0.0) if truth else np.nan
            rows.append((f"backlash {j}", "deg", given, found_bl.get(j, 0.0), found_bl.get(j, 0.0) - given,
                         np.nan, given, f"joint sweep of {j}; compensated in the analysis"))
        return rows

    def table(self) -> pd.DataFrame:
        """Every error: truth (simulator), found, difference, remastering applied, left after.

        One row per joint datum (all joints, found or not), per geometry error (the offset as the
        roll row's ``a_mm``, −s on the paper's arm), per gear error and backlash. Gear rows are rms
        values over the after circle's commanded angles of that joint, their difference the rms of
        found − truth.
        """
        truth, left = self.truth, self.as_left
        rows = []
        for j in self.nominal.joint_names:
            given = truth.datum_deg.get(j, 0.0) if truth else np.nan
            found = self.found_deg.get(j, np.nan)
            note = FOUND_BY.get(self.nominal.roles.role_of(j), NOT_SEEN)
            if j == self.nominal.role("elbow"):
                note += f"; includes the offset's {self.offset_u_equivalent_deg:+.5f}"
            rows.append((f"datum {j}", "deg", given, found, found - given, self.remastering_deg.get(j, 0.0),
                         left.datum_deg.get(j, 0.0) if left else np.nan, note))
        setup = trammel_setup(self.nominal)
        (offset_name, offset_found), = setup.offset_parameters(self.offset_mm).items()
        s_is = f"{'-' if setup.a_mm_per_offset < 0 else ''}{offset_name}"
        geometry = dict.fromkeys([offset_name, *(truth.geometry if truth else ())])
        for name in geometry:
            given = truth.geometry.get(name, 0.0) if truth else np.nan
            found = offset_found if name == offset_name else np.nan
            note = (f"offset trammel (s = {s_is}); a length: no zero removes it" if name == offset_name
                    else NOT_SEEN)
            rows.append((f"geometry {name}", "mm", given, found, found - given, np.nan,
                         left.geometry.get(name, 0.0) if left else np.nan, note))
        rows += self._gear_rows(truth)
        columns = ["error", "unit", "truth (simulator)", "found", "difference", "remastering applied",
                   "left after (simulator)", "found by / note"]
        table = pd.DataFrame(rows, columns=columns).set_index("error")
        if self.one_shot is not None:  # residual datums after the remastering, all joints at once
            fitted = {f"datum {n.split('.', 1)[1]}": v for n, v in self.one_shot.values.items()}
            table.insert(6, "one-shot fit after", pd.Series(fitted, dtype=float))
        if truth is None:
            table = table.drop(columns=["truth (simulator)", "difference", "left after (simulator)"])
        return table

    def verification(self) -> pd.DataFrame:
        """The checks before and after the remastering, and what they should read (µm, mdeg).

        Before: the wrist trammel's first lengths and datums, the as-found circle; after: the
        as-left trammel and circle. Expected: the offset's effect alone on L1 − L2, zero datums,
        the band the measured gear error and backlash predict for the after circle.
        """
        w, b, a = self.wrist, self.check_beta, self.after.analysis
        rows = {
            "Link 1 - Link 2 (um)": (w.beta.link1_mm - w.beta.link2_mm, b.link1_mm - b.link2_mm,
                                     b.predicted_difference_mm),
            "beta trammel datum (mdeg)": (w.beta.datum_error_deg, b.datum_error_deg, 0.0),
            "gamma trammel datum (mdeg)": (w.gamma.datum_error_deg, self.check_gamma.datum_error_deg, 0.0),
            "circle band (um)": (self.before.analysis.band_mm, a.band_mm, self.floor_band_mm),
            "circle LSC radius - nominal (um)": (self.before.analysis.radius_error_mm, a.radius_error_mm, np.nan),
            "circle band, gear and backlash compensated (um)": (np.nan, self.after_compensated.band_mm, np.nan),
        }
        return pd.DataFrame(rows, index=["before", "after", "expected"]).T * 1e3  # mm -> µm, deg -> mdeg

    def runs_table(self) -> pd.DataFrame:
        """Runs, samples and robot time per step, with the total."""
        df = pd.DataFrame([(step, len(run), float(np.ptp(run.time_s))) for step, run in self.runs],
                          columns=["step", "samples", "robot time s"])
        out = df.groupby("step", sort=False).agg(runs=("samples", "size"), samples=("samples", "sum"),
                                                 **{"robot time s": ("robot time s", "sum")})
        out.loc["total"] = out.sum()
        return out.astype({"runs": int, "samples": int})

    def __repr__(self) -> str:
        f = ", ".join(f"{j}={v:+.5f}" for j, v in self.found_deg.items())
        return (f"CalibrationReport({f} deg, "
                f"offset_um={self.offset_mm * 1e3:.2f}, band_um={self.before.analysis.band_mm * 1e3:.1f}"
                f"->{self.after.analysis.band_mm * 1e3:.1f}, runs={len(self.runs)})")

    def __str__(self) -> str:
        f, v = self.found_deg, self.verification()
        lines = ["calibration report" + (" (simulated)" if self.truth is not None else ""),
                 *(f"  {j:<6} datum {f[j]:+.5f} deg, remastered by {self.remastering_deg[j]:+.5f} deg ({FOUND_BY[self.nominal.roles.role_of(j)]})"
                   for j in f),
                 f"  offset s {self.offset_mm * 1e3:+.2f} um (a length: not remastered)",
                 f"  not measured: {', '.join(j for j in self.nominal.joint_names if j not in f)} datums",
                 f"  L1 - L2 after {v.iloc[0, 1]:+.2f} um (offset effect {v.iloc[0, 2]:+.2f} um)",
                 f"  beta / gamma trammel after {v.iloc[1, 1]:+.3f} / {v.iloc[2, 1]:+.3f} mdeg",
                 f"  circle band {v.iloc[3, 0]:.1f} -> {v.iloc[3, 1]:.1f} um (gear/backlash floor "
                 f"{v.iloc[3, 2]:.1f} um)",
                 f"  {len(self.runs)} runs, {self.robot_time_s / 60:.1f} min of robot time"]
        return "\n".join(lines)


#: Joint speeds of the one-shot tests (deg/s) by role: the base sweep's 2°/s, the trammel's wrist turns.
ONE_SHOT_SPEED_DEG_S = {"base": 2.0, "wrist_roll": 20.0, "flange": 20.0}


def one_shot_identification(source, *, offset_mm: float = 0.0, n_samples: int = 360, margin_mm: float = 1.5):
    """Run :func:`~ballbar_lab.identification.design.recommended_tests` on a source and fit all six datums at once.

    Every test's base ball goes into a located holder (its centre known in the base frame:
    ``place_base_ball(..., tolerance_mm=0)``); its link is set against the fixture for the
    nominal span ± ``margin_mm``. The fit's model is the nominal one with the beta–gamma offset
    ``offset_mm`` (s, from the offset trammel) put in. Returns ``(IdentifyResult, runs)``.
    Unmodelled gear error and backlash bias the fit (by about 0.002 deg with 0.001 deg of gear
    error, notebook 08).
    """
    nominal = source.nominal
    plan, runs = recommended_tests(nominal, n_samples=n_samples), []
    for test in plan:
        ball, q = np.asarray(test.base_ball_mm, float), test.poses(nominal)
        length = np.linalg.norm(nominal.tool_position_mm(q) - ball, axis=1)
        source.place_base_ball(ball, tolerance_mm=0.0)
        link = set_link_procedure(source, length.min() - margin_mm, length.max() + margin_mm).link
        if test.kind == "circle":
            runs.append(source.circle(ball, radius_mm=test.radius_mm, link=link, n_samples=n_samples,
                                      joints=test.joints, fixed_deg=test.fixed_deg))
        else:
            role = nominal.roles.role_of(test.joint) if nominal.roles else None
            speed = min(ONE_SHOT_SPEED_DEG_S.get(role, 2.0), nominal.speeds_deg_s[nominal.joint_index(test.joint)])
            lo, hi = test.range_deg
            runs.append(source.joint_move(q[0], test.joint, [lo, hi], link=link, speed_deg_s=speed,
                                          interval_s=(hi - lo) / speed / n_samples,
                                          procedure="gamma_turn" if role == "wrist_roll" else "joint_sweep"))
    model = (nominal if not offset_mm else
             nominal.with_parameters(trammel_setup(nominal).offset_parameters(offset_mm), add=True))
    fit = identify_runs(model, runs, None, [t.base_ball_mm for t in plan], plan.free)
    return fit, runs


def calibrate(source, *, placement_mm: float = 1.0, n_samples: int = 3600, turn_samples: int = 1080,
              u_zero_kw: dict | None = None, identify: bool = False) -> CalibrationReport:
    """Calibrate on a source in the paper's order, remaster, verify (steps: module docstring).

    Every step computes from the Runs it records and the nominal model only; the simulator's
    error model is read before and after, for the report's truth columns alone.

    Parameters
    ----------
    source : VirtualSource or HardwareSource
        The cell (:mod:`ballbar_lab.procedures.source`). Its zeros are left remastered (beta,
        gamma, U) and its base ball on the gamma axis.
    placement_mm : float
        How far (per axis) the operator sets the tripod from the trammel's nominal base-ball
        position, mm (≥ 0; the centring takes out the rest).
    n_samples, turn_samples : int
        Samples per circle and per gamma turn.
    u_zero_kw : dict, optional
        Further keywords of :func:`~ballbar_lab.procedures.contouring.find_u_zero`; without
        ``coarse_offsets_deg`` the coarse sweep is sized to the arm
        (:func:`~ballbar_lab.procedures.sweep_model.sized_coarse_offsets_deg`).
    identify : bool
        Finish with :func:`one_shot_identification` of all six datums as left.

    Returns
    -------
    CalibrationReport

    Raises
    ------
    InputError : a source without the Source methods, or a negative ``placement_mm``.
    FitError, NoContourError, OutOfTravelError : from the steps (e.g. a circle the sync cannot find).
    PlanError : a step the arm's geometry does not allow (a wrist whose axes do not meet, no offset
        trammel pose in reach, a U datum too large for the arm's coarse sweep), saying why.
    """
    missing = [m for m in ("nominal", "circle", "joint_move", "change_zero", "place_base_ball", "ask")
               if not hasattr(source, m)]
    if missing:
        raise InputError(f"source must be a procedures Source (VirtualSource or HardwareSource); "
                         f"{type(source).__name__} has no {', '.join(missing)}")
    placement_mm = float(finite_array(placement_mm, "placement_mm", ndim=0))
    if placement_mm < 0:
        raise InputError(f"placement_mm must be >= 0, got {placement_mm:g}")
    truth = source.robot.errors if getattr(source, "simulated", False) and hasattr(source, "robot") else None
    rec = _Recorder(source)
    setup = trammel_setup(source.nominal)
    rec.step = "as found"
    teach_circle_centre(source)
    before = circle_test(rec, n_samples=n_samples)
    rec.step = "wrist trammel"
    source.place_base_ball(setup.base_ball_mm, tolerance_mm=placement_mm)
    wrist = wrist_trammel(rec, setup, verify_gamma=False, n_samples=turn_samples)  # remasters beta, gamma
    rec.step = "U zero sweep"
    teach_circle_centre(source)
    u_zero = find_u_zero(rec, n_samples=n_samples, **(u_zero_kw or {}))
    elbow = source.nominal.role("elbow")
    source.change_zero(elbow, u_zero.optimum_offset_deg)
    remastering = {**wrist.remastering_deg, elbow: u_zero.optimum_offset_deg}
    rec.step = "as left"
    teach_circle_centre(source)
    after = circle_test(rec, n_samples=n_samples)
    source.place_base_ball(setup.base_ball_mm, tolerance_mm=placement_mm)
    bar, s = wrist.link.link, wrist.beta.trammel.offset_mm
    centring = gamma_centring_procedure(rec, setup, bar, n_samples=turn_samples)
    check_beta = beta_trammel_procedure(rec, setup, bar, centring=centring, offset=s, remaster=False,
                                        n_samples=turn_samples)
    check_gamma = gamma_datum_procedure(rec, setup, bar, beta_datum_deg=0.0, offset_mm=s,
                                        axial_mm=check_beta.trammel.axial_mm,
                                        reference_length_mm=check_beta.link1_mm, n_samples=turn_samples)
    left = source.robot.errors if truth is not None else None
    fit = None
    if identify:
        rec.step = "one-shot identification"
        fit, _ = one_shot_identification(rec, offset_mm=s)
    return CalibrationReport(before, wrist, u_zero, after, centring, check_beta, check_gamma, remastering,
                             tuple(rec.runs), source.nominal, truth, left, fit)
