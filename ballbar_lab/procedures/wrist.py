"""Wrist trammelling workflows over a Source: offset, beta datum, gamma datum, the whole wrist.

Built on the set-up, link setting and gamma turns of :mod:`ballbar_lab.procedures.trammel`; each
step plans its runs from the nominal model and the results measured so far (never from a
simulator's truth) and analyses them with :mod:`ballbar_lab.analysis.trammel`.

Beta trammel: 360° gamma turns at beta = +90° (Link 1) and −90° (Link 2) with the base ball
centred on the gamma axis; the beta datum is θi + θj, θj from the beta–gamma offset s.

Offset trammel: rather than carry the base ball half a metre by hand (a 2 % placement error
there is ~10 mm, beyond the gauge's travel), the arm is moved (W and U) so that the centred base
ball lies beside the gamma axis, in the plane of the ball circle, a distance ``D = L_mid + ρ``
from the axis; only relative geometry matters, and A − B does not depend on D. Where the roll axis
is parallel to W and U (the UR wrist) the base joint joins them to slide the ball along the axis.

Gamma datum: gamma turns at U0 ± Δ; the base ball's offset moves along a direction the nominal
model knows, and the fitted offsets see it rotated by the gamma datum error.

Example
-------
>>> from ballbar_lab.procedures import virtual_source
>>> from ballbar_lab.model.errormodel import ErrorModel
>>> setup = trammel_setup()
>>> src = virtual_source(3, ErrorModel(datum_deg={"beta": 0.5, "gamma": 0.16},
...                                    geometry={"a_mm.gamma": -0.015}),
...                      base_ball_mm=setup.base_ball_mm + [0.4, 0.9, -0.6])
>>> r = wrist_trammel(src, setup, n_samples=720)
>>> round(r.beta.trammel.datum_error_deg, 4), round(r.gamma.datum_error_deg, 4)
(0.5, 0.16)
>>> r.centring.converged, r.centring.offset_magnitude_mm < 0.001
(True, True)
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..analysis import trammel as tr
from .._checks import finite_array, positive
from ..errors import PlanError
from ..model.link import LinkSetting
from .offset_pose import offset_pose
from .trammel import (GammaCentringResult, LinkSettingResult, TrammelSetup, _ball_polar, _checked, _frame3,
                      _moving, _table, _turn, _with, analyse_gamma_turn,
                      gamma_centring_procedure, set_link_procedure, trammel_setup)

__all__ = ["OffsetResult", "offset_procedure", "BetaTrammelResult", "beta_trammel_procedure",
           "GammaDatumResult", "gamma_datum_procedure", "WristTrammelResult", "wrist_trammel"]


# ---- offset trammel ----------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class OffsetResult:
    """Offset trammel: minimum lengths at beta ±90° with the base ball beside the gamma axis.

    ``difference_mm`` is A − B = Lmin(+90°) − Lmin(−90°); ``offset_mm`` the beta–gamma offset s
    (signed so that beta datum = θi + θj; the model's roll-row ``a_mm`` is
    ``setup.offset_parameters(s)``: −s on the paper's arm).
    """

    pose_deg: np.ndarray
    distance_mm: float
    minimum_plus_mm: float
    minimum_minus_mm: float
    difference_mm: float
    offset_mm: float
    std_offset_mm: float
    arcs: tuple
    runs: tuple

    def __repr__(self) -> str:
        return f"OffsetResult(difference_um={self.difference_mm * 1e3:.3f}, offset_um={self.offset_mm * 1e3:.3f})"

    def __str__(self) -> str:
        return _table("beta–gamma offset trammel", [
            ("base ball beside axis", f"D = {self.distance_mm:.3f} mm (nominal)"),
            ("Lmin beta +90 / -90", f"{self.minimum_plus_mm:.5f} / {self.minimum_minus_mm:.5f} mm"),
            ("A - B", f"{self.difference_mm * 1e3:+.3f} µm"),
            ("offset s", f"{self.offset_mm * 1e3:+.3f} ± {self.std_offset_mm * 1e3:.3f} µm"),
            ("residual rms", ", ".join(f"{a.rms_mm * 1e3:.3f}" for a in self.arcs) + " µm")])


def offset_procedure(source, setup: TrammelSetup, link: LinkSetting, *, beta_correction_deg: float = 0.0,
                     base_ball_mm=None, n_samples: int = 720, speed_deg_s: float = 5.0,
                     rise_mm: float = 3.0) -> OffsetResult:
    """Measure the beta–gamma offset s (docs/method.md §4) on a source.

    The arm moves (W, U) so that the base ball (``base_ball_mm``, the centred position, default
    the set-up's) lies in the plane of the ball circle at ``D = L_mid + ρ`` from the gamma axis,
    L_mid being the length the link reads at mid travel. At commanded beta ``±90° −
    beta_correction_deg`` (pass θi so the two ball circles share a plane) gamma sweeps an arc
    around the aligned position, wide enough that the length rises by ``rise_mm``; the minimum of
    each arc comes from :func:`ballbar_lab.analysis.trammel.arc_minimum`.

    Geometry: with the ball circles of radius r± = sqrt((t' ∓ s)² + t²) a distance ±c along the
    axis (c = t'·sin of the beta angle's residual) and the base ball a distance a_B from the wrist
    plane::

        Lmin±² = (D − r±)² + (a_B ± c)²          A − B = r(−90°) − r(+90°) = Lmin(+90°) − Lmin(−90°)

    exact when a_B·c = 0; passing θi makes c ≈ t'·θj (µm), and the centred base ball with the
    trammel's h makes a_B ≈ 0, so the cross term is far below the gauge's noise.
    """
    model = setup.nominal
    base = setup.base_ball_mm if base_ball_mm is None else finite_array(base_ball_mm, "base_ball_mm", shape=(3,))
    corr = float(finite_array(beta_correction_deg, "beta_correction_deg", ndim=0))
    mid = float(link.length_mm(0.5 * link.transducer.travel_mm))
    rho, _, z_c = _ball_polar(model, setup.pose_deg)
    dist = mid + rho
    pose = offset_pose(model, setup.pose_deg, base, dist, z_c)
    o, R = _frame3(model, pose)
    p = R.T @ (base - o)
    psi_b = float(np.degrees(np.arctan2(p[1], p[0])))
    half = float(np.degrees(np.sqrt(2.0 * mid * positive(rise_mm, "rise_mm") / (dist * rho))))
    top = float(np.sqrt(dist ** 2 + rho ** 2 - 2 * dist * rho * np.cos(np.radians(half))))
    link.check_plan(mid, top)
    arcs, runs = [], []
    for beta in (setup.bend_plus_deg, setup.bend_minus_deg):
        _, phase, _ = _ball_polar(model, _with(pose, model, {setup.bend: beta}))
        centre = (psi_b - phase + 180.0) % 360.0 - 180.0
        q = _with(pose, model, {setup.bend: beta - corr, setup.roll: centre - half})
        run = _turn(source, q, link, [centre - half, centre + half], n_samples, speed_deg_s,
                    "offset_trammel", beta_nominal_deg=beta)
        g, length = _moving(run, link)
        arcs.append(tr.arc_minimum(g + phase, length))
        runs.append(run)
    diff = arcs[0].minimum_length_mm - arcs[1].minimum_length_mm
    s = tr.offset_error(diff, setup.arm_mm, setup.lateral_mm)
    eps = 1e-6
    slope = (tr.offset_error(diff + eps, setup.arm_mm, setup.lateral_mm)
             - tr.offset_error(diff - eps, setup.arm_mm, setup.lateral_mm)) / (2 * eps)
    std = abs(slope) * float(np.hypot(arcs[0].std_minimum_mm, arcs[1].std_minimum_mm))
    return OffsetResult(pose, dist, arcs[0].minimum_length_mm, arcs[1].minimum_length_mm, diff, s, std,
                        tuple(arcs), tuple(runs))


# ---- beta trammel ------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class BetaTrammelResult:
    """Beta datum from Link 1 / Link 2, the offset, and (if remastered) the re-measured lengths."""

    link1_mm: float
    link2_mm: float
    provisional: tr.BetaTrammel
    offset: OffsetResult | None
    trammel: tr.BetaTrammel
    remastered: bool
    after_link1_mm: float | None
    after_link2_mm: float | None
    fits: tuple
    runs: tuple

    @property
    def datum_error_deg(self) -> float:
        return self.trammel.datum_error_deg

    @property
    def remastering_deg(self) -> dict:
        return dict(self.trammel.remastering_deg)

    @property
    def after_difference_mm(self) -> float | None:
        return None if self.after_link1_mm is None else self.after_link1_mm - self.after_link2_mm

    @property
    def predicted_difference_mm(self) -> float:
        """L1 − L2 once remastered: the offset effect alone."""
        return self.trammel.remastered_difference_mm

    def __repr__(self) -> str:
        return (f"BetaTrammelResult(link1_mm={self.link1_mm:.4f}, link2_mm={self.link2_mm:.4f}, "
                f"datum_error_deg={self.datum_error_deg:.5f}, remastered={self.remastered})")

    def __str__(self) -> str:
        t = self.trammel
        rows = [("Link 1 / Link 2", f"{self.link1_mm:.4f} / {self.link2_mm:.4f} mm"),
                ("x", f"{t.x_mm:.3f} mm"), ("theta_i", f"{t.theta_i_deg:+.5f} deg"),
                ("offset s", f"{t.offset_mm * 1e3:+.3f} µm"), ("theta_j", f"{t.theta_j_deg:+.5f} deg"),
                ("beta datum error", f"{t.datum_error_deg:+.5f} deg"),
                ("remastering", f"beta {-t.datum_error_deg:+.5f} deg" + (" (applied)" if self.remastered else ""))]
        if self.remastered:
            rows += [("after: L1 - L2", f"{self.after_difference_mm * 1e3:+.3f} µm "
                      f"(offset effect {self.predicted_difference_mm * 1e3:+.3f} µm, residual "
                      f"{(self.after_difference_mm - self.predicted_difference_mm) * 1e3:+.3f} µm)")]
        rows.append(("turn residual rms", ", ".join(f"{f.rms_mm * 1e3:.3f}" for f in self.fits) + " µm"))
        out = _table("beta trammel", rows)
        return out if self.offset is None else out + "\n" + str(self.offset)


def beta_trammel_procedure(source, setup: TrammelSetup, link: LinkSetting, *, centring: GammaCentringResult | None = None,
                           offset=True, remaster: bool = True, n_samples: int = 1080,
                           speed_deg_s: float = 20.0) -> BetaTrammelResult:
    """Beta datum by trammelling, with the base ball centred on the gamma axis.

    Link 1: 360° gamma turn at beta = +90° (the last centring turn if ``centring`` is given);
    Link 2: the same at −90°. Each length is the fit's centred length sqrt(c0 − e²). ``offset``:
    True measures s with :func:`offset_procedure`, a number uses it, an OffsetResult reuses it.
    With ``remaster`` the source's beta zero is changed by −(θi + θj) and both lengths are
    measured again: they should then differ only by the offset effect.
    """
    model = setup.nominal
    g0 = float(setup.pose_deg[model.joint_index(setup.roll)])
    fits, runs = [], []

    def measure(beta):
        q = _with(setup.pose_deg, model, {setup.bend: beta})
        rho, phase, _ = _ball_polar(model, q)
        run = _turn(source, q, link, [g0, g0 + 360.0], n_samples, speed_deg_s, "beta_trammel", beta_deg=beta)
        fit = analyse_gamma_turn(run, link, phase, rho)
        fits.append(fit)
        runs.append(run)
        return fit.centred_length_mm

    if centring is not None:
        fits.append(centring.final)
        runs.append(centring.iterations[-1].run)
        link1 = centring.final.centred_length_mm
    else:
        link1 = measure(setup.bend_plus_deg)
    link2 = measure(setup.bend_minus_deg)
    provisional = tr.beta_trammel(link1, link2, 0.0, setup.arm_mm, setup.lateral_mm)
    measured = None
    if offset is True:
        measured = offset_procedure(source, setup, link, beta_correction_deg=setup.sign * provisional.theta_i_deg,
                                    base_ball_mm=setup.circle_centre_mm(provisional.axial_mm))
        s = measured.offset_mm
    elif isinstance(offset, OffsetResult):
        measured, s = offset, offset.offset_mm
    else:
        s = float(finite_array(0.0 if offset is False else offset, "offset", ndim=0))
    final = tr.beta_trammel(link1, link2, s, setup.arm_mm, setup.lateral_mm)
    datum = setup.sign * final.datum_error_deg  # the formula's datum in the bend joint's own sense
    final = replace(final, datum_error_deg=datum, remastering_deg={setup.bend: -datum})
    after1 = after2 = None
    if remaster:
        source.change_zero(setup.bend, -final.datum_error_deg)
        after1, after2 = measure(setup.bend_plus_deg), measure(setup.bend_minus_deg)
    return BetaTrammelResult(link1, link2, provisional, measured, final, bool(remaster), after1, after2,
                             tuple(fits), tuple(runs))


# ---- gamma datum -------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class GammaDatumResult:
    """Gamma datum from gamma turns at U0 ± tilt (see :func:`ballbar_lab.analysis.trammel.gamma_datum`)."""

    tilt_deg: float
    analysis: tr.GammaDatum
    phase_deg: float
    fits: tuple
    runs: tuple

    @property
    def datum_error_deg(self) -> float:
        return self.analysis.datum_error_deg

    @property
    def remastering_deg(self) -> dict:
        return dict(self.analysis.remastering_deg)

    def __repr__(self) -> str:
        return f"GammaDatumResult(tilt_deg={self.tilt_deg:.4f}, datum_error_deg={self.datum_error_deg:.5f})"

    def __str__(self) -> str:
        a = self.analysis
        std = "" if a.std_datum_deg is None else f" ± {a.std_datum_deg:.5f}"
        return _table("gamma datum trammel", [
            ("U tilt", f"±{self.tilt_deg:.4f} deg"), ("ball phase", f"{self.phase_deg:.5f} deg"),
            ("offsets +/-", " / ".join(f"({f.offset_mm[0]:+.4f}, {f.offset_mm[1]:+.4f})" for f in self.fits) + " mm"),
            ("direction meas / nom", f"{a.measured_direction_deg:.5f} / {a.nominal_direction_deg:.5f} deg"),
            ("gamma datum error", f"{a.datum_error_deg:+.5f}{std} deg"),
            ("remastering", f"gamma {-a.datum_error_deg:+.5f} deg"),
            ("turn residual rms", ", ".join(f"{f.rms_mm * 1e3:.3f}" for f in self.fits) + " µm")])


def gamma_datum_procedure(source, setup: TrammelSetup, link: LinkSetting, *, beta_datum_deg: float = 0.0,
                          offset_mm: float = 0.0, axial_mm: float | None = None,
                          reference_length_mm: float | None = None, tilt_deg: float | None = None,
                          max_tilt_deg: float = 0.5, n_samples: int = 1080,
                          speed_deg_s: float = 20.0) -> GammaDatumResult:
    """Gamma datum by trammelling: base ball centred, gamma turns at U0 + Δ and U0 − Δ.

    The ball's phase and radius come from the nominal model corrected by the beta trammel's
    results (``beta_datum_deg``: the beta datum error as the robot is mastered now, 0 after
    remastering; ``offset_mm``: s). The tilt Δ (default: the largest ≤ ``max_tilt_deg`` keeping the
    readings inside 80 % of the travel around ``reference_length_mm``, the centred length) moves
    the base ball ≈ ℓ·Δ off the axis, ℓ its distance from the U axis.
    """
    model = setup.nominal
    # s enters as the roll row's a_mm, -s on the paper's arm (docs/method.md "Trammel"), signed by the model
    corrected = model.with_parameters({f"datum_deg.{setup.bend}": float(beta_datum_deg),
                                       **setup.offset_parameters(offset_mm)}, add=True)
    rho, phase, _ = _ball_polar(corrected, setup.pose_deg)
    base = setup.circle_centre_mm(setup.axial_mm if axial_mm is None else axial_mm)
    elbow = model.role("elbow")
    iu = model.joint_index(elbow)
    f_u = model.frames(setup.pose_deg)[0, iu]
    v = base - f_u[:3, 3]
    ell = float(np.linalg.norm(v - (v @ f_u[:3, 2]) * f_u[:3, 2]))
    length = setup.link_length_mm if reference_length_mm is None else positive(reference_length_mm,
                                                                                "reference_length_mm")
    travel = link.transducer.travel_mm
    reading = link.fixture_reading_mm + length - link.base_length_mm
    room = min(reading - 0.1 * travel, 0.9 * travel - reading)
    if tilt_deg is None:
        e_max = 0.9 * room * length / rho
        tilt = min(positive(max_tilt_deg, "max_tilt_deg"), float(np.degrees(np.arcsin(min(e_max / ell, 1.0))))
                   if e_max > 0 else 0.0)
        if tilt < 0.02:
            raise PlanError(f"the centred reading {reading:.3f} mm leaves no travel for the U tilt; reset the link")
    else:
        tilt = positive(tilt_deg, "tilt_deg")
    e = ell * np.sin(np.radians(tilt))
    link.check_plan(length - rho * e / length, float(np.hypot(length, e)) + rho * e / length)
    g0 = float(setup.pose_deg[model.joint_index(setup.roll)])
    u0 = float(setup.pose_deg[iu])
    nominal, fits, runs = [], [], []
    for sign in (1.0, -1.0):
        q = _with(setup.pose_deg, model, {elbow: u0 + sign * tilt})
        o, R = _frame3(model, q)
        nominal.append((R.T @ (base - o))[:2])
        run = _turn(source, q, link, [g0, g0 + 360.0], n_samples, speed_deg_s, "gamma_trammel",
                    tilt_deg=sign * tilt)
        fits.append(analyse_gamma_turn(run, link, phase, rho))
        runs.append(run)
    d = nominal[0] - nominal[1]
    psi = float(np.degrees(np.arctan2(d[1], d[0])))
    std = float(max(np.max(f.std_offset_mm) for f in fits))
    analysis = tr.gamma_datum(fits[0].offset_mm, fits[1].offset_mm, psi, std_offset_mm=std)
    analysis = replace(analysis, remastering_deg={setup.roll: -analysis.datum_error_deg})
    return GammaDatumResult(tilt, analysis, phase, tuple(fits), tuple(runs))


# ---- the whole wrist ---------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class WristTrammelResult:
    """Link setting, gamma centring, beta trammel (with offset), gamma datum, remastering."""

    link: LinkSettingResult
    centring: GammaCentringResult
    beta: BetaTrammelResult
    gamma: GammaDatumResult
    gamma_check: GammaDatumResult | None
    remastered: bool

    @property
    def remastering_deg(self) -> dict:
        return {**self.beta.remastering_deg, **self.gamma.remastering_deg}

    def __repr__(self) -> str:
        return (f"WristTrammelResult(beta_datum_deg={self.beta.datum_error_deg:.5f}, "
                f"gamma_datum_deg={self.gamma.datum_error_deg:.5f}, "
                f"offset_um={self.beta.trammel.offset_mm * 1e3:.3f}, remastered={self.remastered})")

    def __str__(self) -> str:
        rows = [("beta datum error", f"{self.beta.datum_error_deg:+.5f} deg"),
                ("gamma datum error", f"{self.gamma.datum_error_deg:+.5f} deg"),
                ("beta-gamma offset", f"{self.beta.trammel.offset_mm * 1e3:+.3f} µm"),
                ("remastering", ", ".join(f"{j} {v:+.5f} deg" for j, v in self.remastering_deg.items())
                 + (" (applied)" if self.remastered else " (to apply)"))]
        if self.gamma_check is not None:
            rows.append(("gamma datum after", f"{self.gamma_check.datum_error_deg:+.5f} deg"))
        parts = [str(self.link), str(self.centring), str(self.beta), str(self.gamma), _table("wrist trammel", rows)]
        return "\n".join(parts)


def wrist_trammel(source, setup: TrammelSetup | None = None, *,
                  link: LinkSetting | LinkSettingResult | None = None, expected_beta_datum_deg: float = 1.0,
                  placement_mm: float = 2.0, tolerance_mm: float = 0.001, max_moves: int = 4,
                  remaster: bool = True, verify_gamma: bool = True, n_samples: int = 1080) -> WristTrammelResult:
    """The wrist trammel from start to finish on a source.

    Set the link for the expected span (nominal length ± the effect of ``expected_beta_datum_deg``
    and ``placement_mm``); centre the base ball (beta +90°); beta trammel with the offset
    measurement; gamma datum; with ``remaster`` apply both corrections (beta before the gamma
    datum is measured) and, with ``verify_gamma``, measure the gamma datum again.
    """
    setup = trammel_setup(source.nominal) if setup is None else setup
    length = setup.link_length_mm
    margin = (setup.axial_mm * setup.arm_mm * np.sin(np.radians(abs(expected_beta_datum_deg))) / length
              + abs(float(placement_mm)))
    if link is None:
        link_result = set_link_procedure(source, length - margin, length + margin)
    elif isinstance(link, LinkSetting):
        link_result = _checked(link, (), length - margin, length + margin)
    else:
        link_result = link
    bar = link_result.link
    centring = gamma_centring_procedure(source, setup, bar, tolerance_mm=tolerance_mm, max_moves=max_moves,
                                        n_samples=n_samples)
    beta = beta_trammel_procedure(source, setup, bar, centring=centring, remaster=remaster, n_samples=n_samples)
    kw = dict(offset_mm=beta.trammel.offset_mm, axial_mm=beta.trammel.axial_mm, n_samples=n_samples,
              reference_length_mm=beta.after_link1_mm if remaster else beta.link1_mm)
    gamma = gamma_datum_procedure(source, setup, bar, beta_datum_deg=0.0 if remaster else beta.datum_error_deg, **kw)
    check = None
    if remaster:
        source.change_zero(setup.roll, -gamma.datum_error_deg)
        if verify_gamma:
            check = gamma_datum_procedure(source, setup, bar, beta_datum_deg=0.0, **kw)
    return WristTrammelResult(link_result, centring, beta, gamma, check, bool(remaster))
