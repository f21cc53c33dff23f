"""Circular-contouring workflows over a source: circle test, U-zero sweep and the U zero.

Every step asks its source (virtual robot, or hardware and an operator) for Runs and computes only
from them — readings, commanded joint angles, the programmed path — and the nominal model.

The U-zero workflow (:func:`find_u_zero`), and why it is built this way:

1. A reference circle at the current zero gives the set-up offset. Each later circle is
   *centred*: its programmed centre is moved against the centre shift the nominal model predicts
   for its zero change (about 12 mm per degree of U), so every circle stays inside the 12 mm
   transducer travel and is read about its own centre. Centred circles also make the band's V
   nearly symmetric: for the paper's sweep (±0.25, ±0.5 deg) the intersection bias the nominal
   model predicts is 0.0035–0.006 deg uncentred (the "few thousandths") and about 0.0004 deg
   centred.
2. A coarse sweep (the paper's ±0.25 deg and ±0.5 deg, narrower on an arm whose circles change
   shape faster) finds the V.
3. A fine sweep of arms 0.1–0.2 deg either side of the coarse estimate: far enough out that
   gear error, backlash and noise (tens of µm) are small against the V (0.38 mm and more), and
   narrow and symmetric so that the band's curvature adds almost no bias (it grows with the
   square of the width and cancels for symmetric arms). Points that still sit on the rounded
   bottom are left out by :func:`~ballbar_lab.analysis.contour.u_axis_sweep`.
4. Joint sweeps of W and U (:mod:`ballbar_lab.procedures.joint_sweep`; after the circles:
   moving the base ball for them would spoil the circles' set-up) give each joint's
   transmission error and backlash, keyed to the shaft at the reference zero; the circles are
   compensated (joint errors through the nominal Jacobian onto the link,
   :mod:`ballbar_lab.analysis.compensation`), each with U's table read at its own applied offset
   (the gears turn with the shaft), and both sweeps re-analysed. The LSC-radius line is reported as a cross-check but not used: it is linear in
   the offset, but its zero depends on the link-length calibration (1 µm of link length is
   0.003 deg).
5. The bias the nominal model predicts for the fine offsets about the answer (about +0.0001 deg)
   is reported with it, as are the uncompensated intersection and the smallest-band sample.

On seeded virtual robots (U datum within ±0.3 deg, gear error of 0.004–0.008 deg at 72 and 120
cycles per revolution on W and U, backlash 0.001–0.002 deg, gauge noise, gear on the physical
shaft) this recovers the U zero to 0.0007 deg at worst over 24 seeds (rms 0.0003 deg); one table
for all circles would give 0.014 deg; without compensation the error is typically 0.005–0.03 deg
and the smallest band of the coarse sweep can be 0.1 deg away (``tests/test_procedures_contouring.py``,
``benchmarks/bench_u_zero.py``, which also shows the limits: sweep width and gear amplitude).
Every catalogue arm, with the coarse sweep sized to it (the paper's ±0.5 deg on fanuc_like and ur5,
narrower on irb140 and kr_class: :func:`~ballbar_lab.procedures.sweep_model.coarse_u_offsets_deg`):
within 0.002 deg compensated over ten seeds each (``tests/test_u_zero_any_arm.py``).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np

from .._checks import finite_array, positive
from ..analysis.compensation import circle_joint_angles, compensate
from ..analysis.contour import CircleAnalysis, SweepWarning, UAxisSweep, u_axis_sweep
from ..analysis.path_error import analyse_without_path_error, run_path_error
from ..errors import FitError
from ..files.run import Run
from ..model.link import LinkSetting
from ..virtual.simulate import default_base_ball_mm
from ..analysis.sync import PLANNED_SLOPE_FRACTION, slope_threshold_for, synchronise
from .joint_sweep import circle_joint_sweeps
from .sweep_model import (_basis, _elbow, _fixed, _pair, centre_shift_mm_per_deg, circle_band_mm,  # noqa: F401
                          modelled_circle_mm, modelled_sweep_bands_mm, predicted_sweep_bias_deg,
                          sized_coarse_offsets_deg)

__all__ = ["CircleTest", "circle_test", "centre_shift_mm_per_deg", "UZeroSweep", "u_zero_sweep",
           "predicted_sweep_bias_deg", "modelled_circle_mm", "circle_band_mm", "modelled_sweep_bands_mm", "UZeroResult", "find_u_zero"]

@dataclass(frozen=True, eq=False, repr=False)
class CircleTest:
    """One recorded circle: raw run, synchronised run, commanded angles and its analysis."""

    raw: Run
    circle: Run
    q_cmd_deg: np.ndarray
    centre_mm: np.ndarray
    analysis: CircleAnalysis
    offset_deg: float = 0.0
    offset_joint: str | None = None

    def compensated(self, nominal, gear=None, backlash_deg=None) -> CircleAnalysis:
        """The analysis after subtracting the predicted effect of gear error and backlash.

        ``gear`` is keyed to the commanded angle at the reference zero (as the joint sweeps
        measure it); the circle ran with ``offset_joint``'s zero changed by ``offset_deg``, so
        that joint's gear is read ``offset_deg`` further on, where its shaft met the teeth.
        """
        change = {self.offset_joint: self.offset_deg} if self.offset_joint and self.offset_deg else None
        r = compensate(self.circle.radius_mm, nominal, self.q_cmd_deg, self.centre_mm, gear=gear,
                       backlash_deg=backlash_deg, zero_change_deg=change).radius_mm
        return analyse_without_path_error(self.circle.angle_deg, r, self.analysis.nominal_radius_mm,
                                          run_path_error(self.raw))

    def __repr__(self) -> str:
        return f"CircleTest(offset_deg={self.offset_deg:+.4f}, {self.analysis!r})"


def circle_test(source, *, centre_mm=None, radius_mm: float = 200.0, n_samples: int = 3600,
                feedrate_mm_min: float = 1000.0, joints=None, fixed_deg=None, start_deg: float = 0.0,
                sweep_deg: float = 360.0, slope_threshold_mm: float | None = None,
                trim_deg: float = 1.0) -> CircleTest:
    """Run one circle, synchronise it from its readings and analyse it.

    Synchronisation uses :mod:`ballbar_lab.analysis.sync` (threshold
    :func:`~ballbar_lab.analysis.sync.slope_threshold_for` with ``PLANNED_SLOPE_FRACTION`` unless given),
    checks the contour against the planned number of samples on the arc and trims ``trim_deg``
    from each end (see :func:`ballbar_lab.analysis.sync.synchronise`); use ``n_samples >= 1200`` for a 200 mm circle so that
    the approach lines carry enough samples. The commanded joint angles are the run's ``q_deg``
    columns, or the controller's IK of the programmed circle.

    Examples
    --------
    >>> from ballbar_lab.model.errormodel import ErrorModel
    >>> from ballbar_lab.procedures.source import virtual_source
    >>> t = circle_test(virtual_source(0, errors=ErrorModel(datum_deg={"U": 0.25})), n_samples=1200)
    >>> print(round(t.analysis.band_mm, 2), t.analysis.quadrants)
    0.95 across the 2nd and 4th quadrants
    """
    nominal = source.nominal
    centre = (default_base_ball_mm(nominal) if centre_mm is None
              else finite_array(centre_mm, "centre_mm", shape=(3,)))
    fixed, joints = _fixed(fixed_deg, nominal), _pair(nominal, joints)
    raw = source.circle(centre, radius_mm=radius_mm, feedrate_mm_min=feedrate_mm_min, n_samples=n_samples,
                        joints=joints, fixed_deg=fixed, start_deg=start_deg, sweep_deg=sweep_deg)
    threshold = (slope_threshold_for(radius_mm, n_samples, PLANNED_SLOPE_FRACTION)
                 if slope_threshold_mm is None else positive(slope_threshold_mm, "slope_threshold_mm"))
    circle = synchronise(raw, threshold, nominal_mm=radius_mm,
                         length_offset_mm=LinkSetting.from_dict(raw.meta["link"]).length_offset_mm,
                         start_deg=start_deg, sweep_deg=abs(sweep_deg),
                         direction="ccw" if sweep_deg > 0 else "cw",
                         expected_samples=n_samples * abs(sweep_deg) / 360.0, trim_deg=trim_deg)
    if circle.q_deg is not None and tuple(circle.joint_names) == nominal.joint_names:
        q = circle.q_deg
    else:  # no joint columns: the controller's IK of the programmed circle
        q = circle_joint_angles(nominal, circle.angle_deg, centre, radius_mm, joints=joints, fixed_deg=fixed)
    programmed = np.asarray(raw.meta.get("path", {}).get("centre_mm", centre), dtype=float)
    # a chord program's own sag is known (meta["program"]["path_error"]): removed before the fit
    analysis = analyse_without_path_error(circle.angle_deg, circle.radius_mm, radius_mm, run_path_error(raw))
    return CircleTest(raw, circle, q, programmed, analysis)


@dataclass(frozen=True, eq=False, repr=False)
class UZeroSweep:
    """Circles at applied changes of the U zero, their bands and the two-line intersection."""

    offsets_deg: np.ndarray
    tests: tuple
    band_mm: np.ndarray
    lsc_radius_mm: np.ndarray
    sweep: UAxisSweep | None
    message: str

    def compensated(self, nominal, gear=None, backlash_deg=None):
        """(bands, sweep) after gear/backlash compensation of every circle, each at its own
        applied offset (:meth:`CircleTest.compensated`)."""
        an = [t.compensated(nominal, gear, backlash_deg) for t in self.tests]
        band = np.array([a.band_mm for a in an])
        return band, u_axis_sweep(self.offsets_deg, band, lsc_radius_mm=[a.lsc_radius_mm for a in an],
                                  nominal_radius_mm=an[0].nominal_radius_mm)

    def __repr__(self) -> str:
        return f"UZeroSweep({len(self.tests)} circles, {self.sweep!r})"


def u_zero_sweep(source, offsets_deg, *, centre_mm=None, radius_mm: float = 200.0, n_samples: int = 3600,
                 feedrate_mm_min: float = 1000.0, joint: str | None = None, fixed_deg=None,
                 reference: CircleTest | None = None, centring: bool = True, restore: bool = True) -> UZeroSweep:
    """Run a circle at each applied zero change of U and fit the band's V.

    With ``centring`` each circle is programmed about ``centre - c0 - S a`` (``c0`` the LSC centre
    of the ``reference`` circle at the current zero, measured first if not given; ``S`` from
    :func:`centre_shift_mm_per_deg`), so its set-up offset stays near zero. The zero is restored
    at the end unless ``restore=False``. If the sweep cannot be fitted (e.g. it does not straddle
    the optimum) ``sweep`` is None and ``message`` says why.

    Examples
    --------
    >>> from ballbar_lab.model.errormodel import ErrorModel
    >>> from ballbar_lab.procedures.source import virtual_source
    >>> source = virtual_source(1, errors=ErrorModel(datum_deg={"U": 0.1}))
    >>> s = u_zero_sweep(source, [-0.3, -0.2, 0.1, 0.2], n_samples=1200)
    >>> print(round(s.sweep.optimum_offset_deg, 3), np.round(s.band_mm, 2))
    -0.1 [0.76 0.38 0.76 1.15]
    """
    offsets = finite_array(offsets_deg, "offsets_deg", ndim=1, min_len=1)
    nominal = source.nominal
    base = default_base_ball_mm(nominal) if centre_mm is None else finite_array(centre_mm, "centre_mm", shape=(3,))
    joint = _elbow(nominal, joint)
    basis = _basis(nominal, None, fixed_deg)
    kw = dict(radius_mm=radius_mm, n_samples=n_samples, feedrate_mm_min=feedrate_mm_min, fixed_deg=fixed_deg)
    c0 = np.zeros(3)
    shift = np.zeros(3)
    if centring:
        if reference is None:
            reference = circle_test(source, centre_mm=base, **kw)
        c0 = reference.analysis.lsc_centre_mm @ basis
        shift = centre_shift_mm_per_deg(nominal, base, radius_mm, joint=joint, fixed_deg=fixed_deg)
        base = reference.centre_mm
    applied, tests = 0.0, []
    try:
        for a in offsets:
            source.change_zero(joint, float(a) - applied)
            applied = float(a)
            test = circle_test(source, centre_mm=base - c0 - shift * a, **kw)
            tests.append(CircleTest(test.raw, test.circle, test.q_cmd_deg, test.centre_mm, test.analysis,
                                    float(a), joint))
    finally:
        if restore and applied:
            source.change_zero(joint, -applied)
    band = np.array([t.analysis.band_mm for t in tests])
    lsc = np.array([t.analysis.lsc_radius_mm for t in tests])
    sweep, msg = None, f"{len(tests)} circles"
    if offsets.size >= 4:
        try:
            sweep = u_axis_sweep(offsets, band, lsc_radius_mm=lsc, nominal_radius_mm=radius_mm)
            msg += f"; {sweep.message}"
        except FitError as exc:
            msg += f"; no intersection: {exc}"
    return UZeroSweep(offsets, tuple(tests), band, lsc, sweep, msg)


# ----------------------------------------------------------------------------- the workflow

@dataclass(frozen=True, eq=False, repr=False)
class UZeroResult:
    """The U zero found by the sweep workflow, with and without gear compensation."""

    optimum_offset_deg: float
    uncompensated_offset_deg: float
    coarse_offset_deg: float
    coarse_compensated_offset_deg: float | None
    min_sample_offset_deg: float
    model_bias_deg: float
    reference: CircleTest
    coarse: UZeroSweep
    fine: UZeroSweep
    fine_sweep: UAxisSweep
    coarse_sweep: UAxisSweep | None
    gear: dict = field(default_factory=dict)
    backlash_deg: dict = field(default_factory=dict)
    joint_sweeps: dict = field(default_factory=dict)
    message: str = ""

    @property
    def datum_error_deg(self) -> float:
        """The U datum error (physical − reported): minus the optimum zero change."""
        return -self.optimum_offset_deg

    def __repr__(self) -> str:
        return (f"UZeroResult(optimum_offset_deg={self.optimum_offset_deg:+.4f}, uncompensated="
                f"{self.uncompensated_offset_deg:+.4f}, min_sample={self.min_sample_offset_deg:+.3f}, "
                f"model_bias_deg={self.model_bias_deg:+.5f})")


def find_u_zero(source, *, coarse_offsets_deg=None,
                fine_offsets_deg=(-0.2, -0.15, -0.1, 0.1, 0.15, 0.2), radius_mm: float = 200.0,
                n_samples: int = 3600, feedrate_mm_min: float = 1000.0, fixed_deg=None,
                compensate_gear: bool = True, gear=None, backlash_deg=None, gear_joints=None,
                sweep_margin_deg: float = 3.0, sweep_kw: dict | None = None) -> UZeroResult:
    """Find the optimum U zero change by the band's V (docs/method.md, "U datum sweep"), compensating gear error.

    See the module docstring for the design. ``coarse_offsets_deg`` default to the paper's
    ±0.25/±0.5 deg where the arm's circles stay in the sync window, narrower where they do not
    (:func:`~ballbar_lab.procedures.sweep_model.sized_coarse_offsets_deg`, for the datum the
    reference circle's band shows). ``fine_offsets_deg`` are relative to the coarse
    estimate (compensated when ``gear``/``backlash_deg`` are given up front, otherwise not).
    With ``compensate_gear`` and no ``gear`` given, joint sweeps of ``gear_joints`` measure the
    transmission error and backlash after the circles, at the reference zero. A ``gear`` given
    up front must be keyed the same way: to the commanded angle at the zero the sweep starts
    from (for a virtual arm's truth, ``ErrorModel.commanded_gear()``). Each circle is compensated
    with the gear read at its own applied offset. The zero is left as it was: apply
    ``optimum_offset_deg`` to remaster.

    Examples
    --------
    >>> from ballbar_lab.model.errormodel import ErrorModel, GearError
    >>> from ballbar_lab.procedures.source import virtual_source
    >>> errors = ErrorModel(datum_deg={"U": -0.12}, gear={"U": GearError((72.0,), (0.008,), (30.0,))})
    >>> r = find_u_zero(virtual_source(3, errors=errors), n_samples=1200, gear_joints=("U",),
    ...                 sweep_kw={"speed_deg_s": 4.0})
    >>> print(round(r.optimum_offset_deg, 3), round(r.datum_error_deg, 3))
    0.12 -0.12
    """
    nominal = source.nominal
    base = default_base_ball_mm(nominal)
    kw = dict(radius_mm=radius_mm, n_samples=n_samples, feedrate_mm_min=feedrate_mm_min,
              fixed_deg=fixed_deg)
    reference = circle_test(source, centre_mm=base, **kw)
    with warnings.catch_warnings(record=True) as caught:  # a lopsided coarse V is expected here
        warnings.simplefilter("always", SweepWarning)
        if coarse_offsets_deg is None:  # sized to the arm, for the datum the reference's band shows
            coarse_offsets_deg = sized_coarse_offsets_deg(nominal, reference.analysis.band_mm, radius_mm=radius_mm)
        coarse = u_zero_sweep(source, coarse_offsets_deg, centre_mm=base, reference=reference, **kw)
    if coarse.sweep is None:
        raise FitError(f"the coarse sweep found no V: {coarse.message}")
    known = bool(gear or backlash_deg)
    gear, backlash = dict(gear or {}), dict(backlash_deg or {})
    centre_deg = (coarse.compensated(nominal, gear, backlash)[1].optimum_offset_deg if known
                  else coarse.sweep.optimum_offset_deg)
    fine = u_zero_sweep(source, centre_deg + np.asarray(fine_offsets_deg, dtype=float), centre_mm=base,
                        reference=reference, **kw)
    if fine.sweep is None:
        raise FitError(f"the fine sweep found no V: {fine.message}")
    sweeps = {}
    if compensate_gear and not known:
        sweeps = circle_joint_sweeps(source, base, radius_mm, joints=gear_joints or _pair(nominal, None)[::-1],
                                     fixed_deg=_fixed(fixed_deg, nominal),
                                     margin_deg=sweep_margin_deg, **(sweep_kw or {}))
        for j, test in sweeps.items():
            gear[j] = test.estimate.gear
            if test.estimate.backlash_deg > 0:
                backlash[j] = test.estimate.backlash_deg
    if gear or backlash:
        _, coarse_comp = coarse.compensated(nominal, gear, backlash)
        _, fine_comp = fine.compensated(nominal, gear, backlash)
        coarse_comp_deg = coarse_comp.optimum_offset_deg
    else:
        coarse_comp, fine_comp, coarse_comp_deg = coarse.sweep, fine.sweep, None
    optimum = fine_comp.optimum_offset_deg
    bias = predicted_sweep_bias_deg(nominal, fine.offsets_deg, optimum, centre_mm=base, radius_mm=radius_mm,
                                    fixed_deg=fixed_deg)
    notes = "; ".join(str(w.message) for w in caught)
    msg = (f"U zero change {optimum:+.4f} deg (datum error {-optimum:+.4f} deg) from the fine sweep"
           f"{' after gear compensation' if gear or backlash else ''}; without compensation "
           f"{fine.sweep.optimum_offset_deg:+.4f} deg; coarse {coarse.sweep.optimum_offset_deg:+.4f} deg; "
           f"smallest band at {coarse.sweep.min_sample_offset_deg:+.3f} deg; the nominal model predicts an "
           f"intersection bias of {bias:+.5f} deg for these offsets"
           + (f"; coarse sweep: {notes}" if notes else "")
           + ("; the base ball was moved for a joint sweep and put back only to the operator's "
              "placement accuracy: re-teach it before further circles"
              if any("moved" in t.message for t in sweeps.values()) else ""))
    return UZeroResult(optimum_offset_deg=optimum, uncompensated_offset_deg=fine.sweep.optimum_offset_deg,
                       coarse_offset_deg=coarse.sweep.optimum_offset_deg,
                       coarse_compensated_offset_deg=coarse_comp_deg,
                       min_sample_offset_deg=coarse.sweep.min_sample_offset_deg, model_bias_deg=float(bias),
                       reference=reference, coarse=coarse, fine=fine, fine_sweep=fine_comp,
                       coarse_sweep=coarse_comp,
                       gear=gear, backlash_deg=backlash, joint_sweeps=sweeps, message=msg)
