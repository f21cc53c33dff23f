"""What the nominal model predicts for a U-zero sweep: centre shift, bands, bias, sweep width.

The planning side of :mod:`ballbar_lab.procedures.contouring`: noise-free circles of the sweep on an
arm with known errors (for teaching and for bias studies, never for measurement), the centre shift
that keeps every circle of the sweep centred, and the coarse sweep's width sized to the arm.
"""

from __future__ import annotations

import numpy as np

from .._checks import finite_array
from ..analysis.compensation import circle_joint_angles, radial_effect_mm
from ..analysis.contour import analyse_circle, u_axis_sweep
from ..analysis.fit import fit_circle
from ..errors import PlanError
from ..model.errormodel import ErrorModel
from ..model.inverse import PlanarChain
from ..model.wrist_geometry import circle_joints
from ..virtual.simulate import default_base_ball_mm

__all__ = ["centre_shift_mm_per_deg", "predicted_sweep_bias_deg", "modelled_circle_mm", "circle_band_mm",
           "modelled_sweep_bands_mm", "coarse_offsets_deg_for", "PAPER_COARSE_OFFSETS_DEG"]

#: The paper's coarse sweep: ±0.25 and ±0.5 deg about the current zero.
PAPER_COARSE_OFFSETS_DEG = (-0.5, -0.25, 0.0, 0.25, 0.5)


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


def coarse_offsets_deg_for(nominal, *, centre_mm=None, radius_mm: float = 200.0, fixed_deg=None,
                           datum_margin_deg: float = 0.12, window_mm: float = 2.0,
                           widths_deg=(0.5, 0.4, 0.3, 0.25, 0.2, 0.15)) -> tuple:
    """The coarse sweep ``(-A, -A/2, 0, A/2, A)`` for an arm: the paper's ±0.25/±0.5 deg where it fits.

    Each circle of a sweep is centred, but its shape grows with the zero's distance from the
    optimum, and the synchronisation accepts readings only within ``window_mm`` of the nominal
    radius. ``A`` is the widest of ``widths_deg`` whose noise-free circle (:func:`modelled_circle_mm`
    on the nominal arm) at ``A + datum_margin_deg`` (room for the datum error not yet known) stays
    within 80 % of that window. On the paper's arm, the IRB 140 and the UR5 that is ±0.5 deg; a
    KR-class arm, whose circles change shape about 1.6× as fast, gets ±0.3 deg (±0.5 deg leaves the
    window: tests/test_u_zero_any_arm.py).

    >>> from ballbar_lab.model import catalogue
    >>> [coarse_offsets_deg_for(catalogue.robot(n))[-1] for n in ("fanuc_like", "kr_class")]
    [0.5, 0.3]
    """
    joint = _elbow(nominal, None)
    centre = (default_base_ball_mm(nominal) if centre_mm is None
              else finite_array(centre_mm, "centre_mm", shape=(3,)))
    shift = centre_shift_mm_per_deg(nominal, centre, radius_mm, joint=joint, fixed_deg=fixed_deg)
    for width in widths_deg:
        worst = 0.0
        for a in (width + datum_margin_deg, -width - datum_margin_deg):
            _, length, _ = modelled_circle_mm(nominal, ErrorModel(), a, joint=joint, centre_mm=centre,
                                              radius_mm=radius_mm, fixed_deg=fixed_deg, n=180, shift_mm=shift)
            worst = max(worst, float(np.abs(length - radius_mm).max()))
        if worst <= 0.8 * window_mm:
            return (-width, -width / 2, 0.0, width / 2, width)
    raise PlanError(f"no coarse U sweep of {min(widths_deg):g} deg or more keeps the {radius_mm:g} mm "
                    f"circle within the {window_mm:g} mm sync window on this arm; pass coarse_offsets_deg")
