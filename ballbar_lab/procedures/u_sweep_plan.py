"""The coarse U sweep sized to the arm: the paper's ±0.5° where its circles stay inside the sync window.

:func:`~ballbar_lab.procedures.contouring.find_u_zero` runs its coarse circles at fixed zero changes
(the paper's ±0.25°, ±0.5°). A circle run with U off its optimum by ``x`` deviates from the nominal
radius by about ``k·x`` (``k`` from the nominal model, :func:`u_circle_scale`); the sync finds a
circle only inside its window (2 mm), so an arm with a longer lever than the paper's (kr_class,
3.5 mm per degree against the paper arm's 2.2) needs a narrower coarse sweep. Used by
:func:`ballbar_lab.calibration.calibrate` unless ``u_zero_kw`` names the offsets.
"""

from __future__ import annotations

import inspect

import numpy as np

from .._checks import finite_array, positive
from ..analysis.sync import synchronise
from ..errors import PlanError
from ..model.errormodel import ErrorModel
from .contouring import circle_band_mm, circle_test, modelled_circle_mm

__all__ = ["PAPER_COARSE_DEG", "u_circle_scale", "coarse_u_offsets_deg", "sized_coarse_offsets_deg"]

#: The paper's coarse U sweep (deg): ±0.25 and ±0.5 about the zero as found.
PAPER_COARSE_DEG = (-0.5, -0.25, 0.0, 0.25, 0.5)


def u_circle_scale(nominal, radius_mm: float = 200.0) -> tuple:
    """``(window_mm, k, b)``: the sync window about the nominal radius, and per degree of U zero off
    the optimum the largest deviation ``k`` (mm/deg) of a centred circle of ``radius_mm`` and its
    band ``b`` (mm/deg), by the nominal model."""
    window = inspect.signature(synchronise).parameters["window_mm"].default
    angle, raw, _ = modelled_circle_mm(nominal, ErrorModel(), 0.5, joint=nominal.role("elbow"), radius_mm=radius_mm,
                                       n=360)
    return float(window), 2.0 * float(np.max(np.abs(raw - radius_mm))), 2.0 * circle_band_mm(angle, raw)


def coarse_u_offsets_deg(nominal, datum_deg: float = 0.3, *, radius_mm: float = 200.0,
                         fraction: float = 0.9) -> tuple:
    """The paper's coarse U offsets (±0.25, ±0.5°), narrowed where this arm's circles would leave the sync window.

    The sync finds a circle only while its lengths stay within the window (2 mm) of the nominal
    radius; a circle ``x`` deg off the optimum deviates by about ``k·x`` (:func:`u_circle_scale`).
    For a U datum error up to ``datum_deg`` the half-width is ``w = min(0.5, fraction · window / k −
    |datum|)``; PlanError when that no longer straddles the optimum (``w < 1.5 |datum|``).

    >>> from ballbar_lab.model import catalogue
    >>> coarse_u_offsets_deg(catalogue.robot("fanuc_like")), coarse_u_offsets_deg(catalogue.robot("kr_class"), 0.12)
    ((-0.5, -0.25, 0.0, 0.25, 0.5), (-0.391, -0.196, 0.0, 0.196, 0.391))
    """
    window, k, _ = u_circle_scale(nominal, positive(radius_mm, "radius_mm"))
    datum = abs(float(finite_array(datum_deg, "datum_deg", ndim=0)))
    w = min(0.5, positive(fraction, "fraction") * window / k - datum)
    if w < 1.5 * datum:
        raise PlanError(f"a U datum error of {datum:.2f} deg is too large for the coarse U sweep on "
                        f"{nominal.name!r}: its circles would leave the {window:g} mm sync window "
                        f"({k:.2f} mm per deg off the optimum); "
                        "remaster U roughly first, or pass u_zero_kw={'coarse_offsets_deg': ...}")
    return PAPER_COARSE_DEG if w >= 0.5 else tuple(round(w * f, 3) + 0.0 for f in (-1.0, -0.5, 0.0, 0.5, 1.0))


def sized_coarse_offsets_deg(source, n_samples: int = 3600, radius_mm: float = 200.0) -> tuple:
    """The coarse U sweep for this arm: sized for any datum up to 0.3 deg where that fits, otherwise
    for the datum a first circle's band shows (``|δ| ≈ band / b``, :func:`u_circle_scale`)."""
    try:
        return coarse_u_offsets_deg(source.nominal, radius_mm=radius_mm)
    except PlanError:
        probe = circle_test(source, n_samples=n_samples, radius_mm=radius_mm)
        datum = probe.analysis.band_mm / u_circle_scale(source.nominal, radius_mm)[2]
        return coarse_u_offsets_deg(source.nominal, datum, radius_mm=radius_mm)
