"""What the nominal model predicts for a U-zero sweep: centre shift, bands, bias, sweep width.

The planning side of :mod:`ballbar_lab.procedures.contouring`: noise-free circles of the sweep on an
arm with known errors (for teaching and for bias studies, never for measurement), the centre shift
that keeps every circle of the sweep centred, and the coarse sweep's width sized to the arm (the
paper's ±0.5° where its circles stay inside the sync window, narrower on a longer lever).
"""

from __future__ import annotations

import numpy as np

from .._checks import finite_array, positive
from ..analysis.compensation import circle_joint_angles, radial_effect_mm
from ..analysis.contour import analyse_circle, u_axis_sweep
from ..analysis.fit import fit_circle
from ..analysis.sync import SYNC_WINDOW_MM
from ..errors import PlanError
from ..model.errormodel import ErrorModel
from ..model.inverse import PlanarChain
from ..model.wrist_geometry import circle_joints
from ..virtual.simulate import default_base_ball_mm

__all__ = ["centre_shift_mm_per_deg", "predicted_sweep_bias_deg", "modelled_circle_mm", "circle_band_mm",
           "modelled_sweep_bands_mm", "PAPER_COARSE_DEG", "u_circle_scale", "coarse_u_offsets_deg",
           "sized_coarse_offsets_deg"]

#: The paper's coarse U sweep (deg): ±0.25 and ±0.5 about the zero as found.
PAPER_COARSE_DEG = (-0.5, -0.25, 0.0, 0.25, 0.5)


def _fixed(fixed_deg, nominal):
    return dict(nominal.tool_down_deg() if fixed_deg is None else fixed_deg)


def _pair(nominal, joints):
    return circle_joints(nominal) if joints is None else tuple(joints)


def _elbow(nominal, joint):
    return nominal.role("elbow") if joint is None else joint


def centre_shift_mm_per_deg(nominal, centre_mm, radius_mm: float = 200.0, *, joint: str | None = None,
                            joints=None, fixed_deg=None, n: int = 360) -> np.ndarray:
    """Shift ``(3,)`` of the least-squares centre per degree of zero change of ``joint``.

    Nominal model only: the programmed circle's commanded angles with the zero changed by
    0.01 deg, lengths to the programmed centre, least-squares circle.
    """
    centre = finite_array(centre_mm, "centre_mm", shape=(3,))
    joint, joints = _elbow(nominal, joint), _pair(nominal, joints)
    angle = np.arange(n) * 360.0 / n
    q = circle_joint_angles(nominal, angle, centre, radius_mm, joints=joints, fixed_deg=_fixed(fixed_deg, nominal))
    step = 0.01
    moved = nominal.with_datum_errors({joint: step})
    length = np.linalg.norm(moved.tool_position_mm(q) - centre, axis=1)
    shift = analyse_circle(angle, length, radius_mm).lsc_centre_mm / step
    basis = _basis(nominal, joints, fixed_deg)
    return shift @ basis


def _basis(nominal, joints, fixed_deg):
    return PlanarChain.of(nominal, _pair(nominal, joints), _fixed(fixed_deg, nominal)).basis


def predicted_sweep_bias_deg(nominal, offsets_deg, optimum_deg: float, *, centre_mm=None, radius_mm: float = 200.0,
                             joint: str | None = None, fixed_deg=None, centring: bool = True, n: int = 720) -> float:
    """Intersection bias the nominal model predicts for a sweep (pure datum error, no noise).

    The physical arm is the nominal one with ``joint``'s datum at ``-optimum``; each circle is
    centred as :func:`u_zero_sweep` centres it (or not, ``centring=False``). Returns
    ``intersection - optimum`` (degrees).

    Examples
    --------
    >>> from ballbar_lab.model.robot import fanuc_like
    >>> paper = (-0.5, -0.25, 0.0, 0.25, 0.5)
    >>> print(round(predicted_sweep_bias_deg(fanuc_like(), paper, 0.0), 4),
    ...       round(predicted_sweep_bias_deg(fanuc_like(), paper, 0.0, centring=False), 4))
    0.0003 0.0044
    """
    centre = (default_base_ball_mm(nominal) if centre_mm is None
              else finite_array(centre_mm, "centre_mm", shape=(3,)))
    angle = np.arange(n) * 360.0 / n
    joint = _elbow(nominal, joint)
    shift = centre_shift_mm_per_deg(nominal, centre, radius_mm, joint=joint, fixed_deg=fixed_deg)
    bands = []
    for a in finite_array(offsets_deg, "offsets_deg", ndim=1):
        programmed = centre - shift * (a - optimum_deg) if centring else centre
        q = circle_joint_angles(nominal, angle, programmed, radius_mm, joints=_pair(nominal, None),
                                fixed_deg=_fixed(fixed_deg, nominal))
        arm = nominal.with_datum_errors({joint: a - optimum_deg})
        length = np.linalg.norm(arm.tool_position_mm(q) - centre, axis=1)
        bands.append(analyse_circle(angle, length, radius_mm).band_mm)
    return u_axis_sweep(offsets_deg, bands).optimum_offset_deg - optimum_deg


def modelled_circle_mm(nominal, errors, offset_deg: float, *, joint: str, centre_mm=None, radius_mm: float = 200.0,
                       fixed_deg=None, n: int = 720, shift_mm=None):
    """One noise-free circle of a U-zero sweep on an arm with known ``errors`` (an ErrorModel).

    For teaching and for bias studies, not for measurement. The circle is programmed about the
    base ball ``centre_mm`` moved against the centre shift of its zero change relative to the
    optimum ``-delta`` (as :func:`u_zero_sweep` centres it; ``shift_mm`` from
    :func:`centre_shift_mm_per_deg`, computed if not given) and run by the arm with the zero of
    ``joint`` changed by ``offset_deg`` (gear and backlash on the physical shaft). Returns
    ``(angle_deg, radius_mm, compensated_mm)``: the link lengths, and the same after subtracting
    the arm's own gear error and backlash as joint sweeps at the current zero would give them
    (:meth:`ErrorModel.commanded_gear`), read at the circle's offset.
    """
    centre = (default_base_ball_mm(nominal) if centre_mm is None
              else finite_array(centre_mm, "centre_mm", shape=(3,)))
    shift = (centre_shift_mm_per_deg(nominal, centre, radius_mm, joint=joint, fixed_deg=fixed_deg)
             if shift_mm is None else np.asarray(shift_mm, dtype=float))
    a = float(offset_deg)
    angle = np.arange(2 * n) * 360.0 / n    # two turns: the first settles the play, the second is kept
    programmed = centre - shift * (a + float(errors.datum_deg.get(joint, 0.0)))
    q = circle_joint_angles(nominal, angle, programmed, radius_mm, fixed_deg=_fixed(fixed_deg, nominal))
    length = np.linalg.norm(errors.with_datum(joint, a).ball_position_mm(nominal, q) - centre, axis=1)
    effect = radial_effect_mm(nominal, q, programmed, gear=errors.commanded_gear(), backlash_deg=errors.backlash_deg,
                              zero_change_deg={joint: a})
    return angle[n:] - 360.0, length[n:], (length - effect)[n:]


def circle_band_mm(angle_deg, radius_mm) -> float:
    """Error band about the least-squares centre (``analyse_circle``'s band, without the shape)."""
    th = np.radians(angle_deg)
    points = np.asarray(radius_mm)[:, None] * np.c_[np.cos(th), np.sin(th)]
    return float(np.ptp(fit_circle(points, "geometric").residuals_mm))


def modelled_sweep_bands_mm(nominal, errors, offsets_deg, *, joint: str, centre_mm=None, radius_mm: float = 200.0,
                            fixed_deg=None, n: int = 720, compensated: bool = False) -> np.ndarray:
    """Noise-free error bands ``(len(offsets_deg),)`` mm of a U-zero sweep on an arm with known
    errors, raw or ``compensated`` (:func:`modelled_circle_mm` for each offset)."""
    centre = (default_base_ball_mm(nominal) if centre_mm is None
              else finite_array(centre_mm, "centre_mm", shape=(3,)))
    shift = centre_shift_mm_per_deg(nominal, centre, radius_mm, joint=joint, fixed_deg=fixed_deg)
    bands = []
    for a in finite_array(offsets_deg, "offsets_deg", ndim=1):
        angle, raw, comp = modelled_circle_mm(nominal, errors, a, joint=joint, centre_mm=centre, radius_mm=radius_mm,
                                              fixed_deg=fixed_deg, n=n, shift_mm=shift)
        bands.append(circle_band_mm(angle, comp if compensated else raw))
    return np.array(bands)


def u_circle_scale(nominal, radius_mm: float = 200.0) -> tuple:
    """``(window_mm, k, b)``: the sync window about the nominal radius, and per degree of U zero off
    the optimum the largest deviation ``k`` (mm/deg) of a centred circle of ``radius_mm`` and its
    band ``b`` (mm/deg), by the nominal model."""
    angle, raw, _ = modelled_circle_mm(nominal, ErrorModel(), 0.5, joint=_elbow(nominal, None),
                                       radius_mm=radius_mm, n=360)
    return SYNC_WINDOW_MM, 2.0 * float(np.max(np.abs(raw - radius_mm))), 2.0 * circle_band_mm(angle, raw)


def coarse_u_offsets_deg(nominal, datum_deg: float = 0.3, *, radius_mm: float = 200.0,
                         fraction: float = 0.9, scale=None) -> tuple:
    """The paper's coarse U offsets (±0.25, ±0.5°), narrowed where this arm's circles would leave the sync window.

    Each circle of the sweep is centred, but its shape grows with the zero's distance from the
    optimum, and the sync finds a circle only while its lengths stay within the window (2 mm) of
    the nominal radius: a circle ``x`` deg off the optimum deviates by about ``k·x``
    (:func:`u_circle_scale`, or ``scale`` when already computed). For a U datum error up to
    ``datum_deg`` the half-width is ``w = min(0.5, fraction · window / k − |datum|)``; PlanError
    when that no longer straddles the optimum (``w < 1.5 |datum|``).

    >>> from ballbar_lab.model import catalogue
    >>> coarse_u_offsets_deg(catalogue.robot("fanuc_like")), coarse_u_offsets_deg(catalogue.robot("kr_class"), 0.12)
    ((-0.5, -0.25, 0.0, 0.25, 0.5), (-0.391, -0.196, 0.0, 0.196, 0.391))
    """
    window, k, _ = u_circle_scale(nominal, positive(radius_mm, "radius_mm")) if scale is None else scale
    datum = abs(float(finite_array(datum_deg, "datum_deg", ndim=0)))
    w = min(0.5, positive(fraction, "fraction") * window / k - datum)
    if w < 1.5 * datum:
        raise PlanError(f"a U datum error of {datum:.2f} deg is too large for the coarse U sweep on "
                        f"{nominal.name!r}: its circles would leave the {window:g} mm sync window "
                        f"({k:.2f} mm per deg off the optimum); remaster U roughly first, or pass "
                        "coarse_offsets_deg")
    return PAPER_COARSE_DEG if w >= 0.5 else tuple(round(w * f, 3) + 0.0 for f in (-1.0, -0.5, 0.0, 0.5, 1.0))


def sized_coarse_offsets_deg(nominal, band_mm: float, *, radius_mm: float = 200.0) -> tuple:
    """The coarse U sweep for this arm: sized for any datum up to 0.3 deg where that fits, otherwise
    for the datum a circle at the current zero shows by its band ``band_mm`` (``|δ| ≈ band / b``,
    :func:`u_circle_scale`; other errors widen the band, so this errs on the narrow side)."""
    scale = u_circle_scale(nominal, positive(radius_mm, "radius_mm"))  # once: a modelled circle
    try:
        return coarse_u_offsets_deg(nominal, radius_mm=radius_mm, scale=scale)
    except PlanError:
        datum = positive(band_mm, "band_mm") / scale[2]
        return coarse_u_offsets_deg(nominal, datum, radius_mm=radius_mm, scale=scale)
