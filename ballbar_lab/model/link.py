"""The kinematic link: length transducer, setting against the fixture, extension pieces.

The transducer reports relative displacements. The link is set in the fixture (two balls
200.017 mm apart, CMM calibrated) and the reading there is stored; with calibrated extension
pieces added, any later reading ``r`` becomes an absolute centre distance::

    L = fixture_length + sum(extensions) + (r − r_fixture)

A reading increases as the link lengthens. A reading outside ``[0, travel]`` is a fault, never a
number: it raises :class:`~ballbar_lab.errors.OutOfTravelError`.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from .._checks import finite_array, positive
from ..errors import InputError, OutOfTravelError, PlanError

FIXTURE_LENGTH_MM = 200.017
TRAVEL_WARNING_FRACTION = 0.8

#: Calibrated extension pieces of the virtual kit (simulated values; use your certificates).
EXTENSION_KIT_MM = {"E50": 50.0012, "E100": 100.0021, "E150": 149.9987, "E200": 200.0034,
                    "E400": 399.9968}


class TravelWarning(UserWarning):
    """A planned test uses more than 80 % of the transducer's travel."""


#: Samples per block of the velocity check.
_VELOCITY_BLOCK = 4096


@dataclass(frozen=True)
class Transducer:
    """Length gauge data (defaults: Heidenhain MT 12 (B) on its counter).

    ``noise_um`` is the rms reading noise used by the simulator; ``resolution_um`` the display step
    to which readings are quantised.
    """

    name: str = "Heidenhain MT 12 (B)"
    travel_mm: float = 12.0
    resolution_um: float = 0.5
    grating_period_um: float = 10.0
    max_velocity_mm_s: float = 250.0
    noise_um: float = 0.2
    min_read_interval_s: float = 1e-3

    def __post_init__(self):
        for name in ("travel_mm", "resolution_um", "grating_period_um", "max_velocity_mm_s",
                     "min_read_interval_s"):
            positive(getattr(self, name), name)
        if not np.isfinite(self.noise_um) or self.noise_um < 0:
            raise InputError(f"noise_um must be ≥ 0, got {self.noise_um!r}")

    def quantise(self, reading_mm, *, out: np.ndarray | None = None) -> np.ndarray:
        """Round readings to the display resolution (into ``out``, which may be the readings)."""
        step = self.resolution_um * 1e-3
        counts = np.divide(np.asarray(reading_mm, dtype=float), step, out=out)
        np.round(counts, out=counts)
        counts *= step
        return counts

    def check_travel(self, reading_mm, what: str = "reading_mm") -> np.ndarray:
        """Return readings as an array, raising OutOfTravelError at the first one outside the travel."""
        r = np.atleast_1d(np.asarray(reading_mm, dtype=float))
        bad = np.flatnonzero(~((r >= 0.0) & (r <= self.travel_mm)))
        if bad.size:
            k = bad[0]
            raise OutOfTravelError(f"{what}[{k}] = {r[k]:.4f} mm is outside the transducer travel "
                                   f"0..{self.travel_mm:g} mm ({bad.size} sample(s) out of travel)")
        return r

    def check_velocity(self, time_s, reading_mm) -> float:
        """Largest |d reading / dt| in mm/s; raises PlanError if above the permitted velocity."""
        t = np.asarray(time_s, dtype=float)
        r = np.asarray(reading_mm, dtype=float)
        if t.size < 2:
            return 0.0
        speed = 0.0
        for k in range(0, t.size - 1, _VELOCITY_BLOCK):   # blocks: no N-sized temporaries
            i = slice(k, min(k + _VELOCITY_BLOCK + 1, t.size))
            speed = max(speed, float(np.max(np.abs(np.diff(r[i])) / np.maximum(np.diff(t[i]), 1e-12))))
        if speed > self.max_velocity_mm_s:
            raise PlanError(f"the link changes length at {speed:.1f} mm/s, above the transducer's "
                            f"{self.max_velocity_mm_s:g} mm/s")
        return speed


@dataclass(frozen=True)
class LinkSetting:
    """A link set in the fixture, with its extension pieces.

    Examples
    --------
    >>> link = set_link(fixture_reading_mm=6.0, extensions_mm=(150.0,))
    >>> round(link.length_mm(9.160), 3)
    353.177
    >>> round(float(link.reading_mm(353.177)), 3)
    9.16
    """

    fixture_reading_mm: float
    extensions_mm: tuple = ()
    fixture_length_mm: float = FIXTURE_LENGTH_MM
    transducer: Transducer = Transducer()
    extension_names: tuple = ()

    def __post_init__(self):
        object.__setattr__(self, "extensions_mm",
                           tuple(float(e) for e in finite_array(self.extensions_mm, "extensions_mm", ndim=1)))
        if any(e <= 0 for e in self.extensions_mm):
            raise InputError(f"extensions_mm must be positive lengths, got {self.extensions_mm}")
        object.__setattr__(self, "extension_names", tuple(str(n) for n in self.extension_names))
        if self.extension_names and len(self.extension_names) != len(self.extensions_mm):
            raise InputError(f"extension_names {self.extension_names} do not match extensions_mm "
                             f"{self.extensions_mm}")
        positive(self.fixture_length_mm, "fixture_length_mm")
        self.transducer.check_travel(self.fixture_reading_mm, "fixture_reading_mm")

    @property
    def base_length_mm(self) -> float:
        """Centre distance when the reading equals the fixture reading."""
        return self.fixture_length_mm + sum(self.extensions_mm)

    @property
    def range_mm(self) -> tuple[float, float]:
        """Shortest and longest length the link can measure."""
        low = self.base_length_mm - self.fixture_reading_mm
        return low, low + self.transducer.travel_mm

    def length_mm(self, reading_mm):
        """Absolute centre distance for reading(s); out-of-travel readings raise."""
        r = self.transducer.check_travel(reading_mm)
        out = self.base_length_mm + (r - self.fixture_reading_mm)
        return float(out[0]) if np.ndim(reading_mm) == 0 else out

    def reading_mm(self, length_mm):
        """The reading a given centre distance produces; lengths outside the travel raise."""
        length = finite_array(length_mm, "length_mm")
        r = self.fixture_reading_mm + (length - self.base_length_mm)
        self.transducer.check_travel(r, "reading for length_mm")
        return r

    def travel_used(self, min_length_mm: float, max_length_mm: float) -> float:
        """Fraction of the travel, centred on mid-travel, that readings of this span need.

        ``2·max|r − travel/2| / travel`` over the span's end readings; above 1 the span does
        not fit. Pure arithmetic: no check, no warning (see :meth:`check_plan`).
        """
        half = 0.5 * self.transducer.travel_mm
        ends = (min_length_mm, max_length_mm)
        edge = max(abs(self.fixture_reading_mm + (length - self.base_length_mm) - half) for length in ends)
        return edge / half

    def check_plan(self, min_length_mm: float, max_length_mm: float) -> float:
        """Fraction of the travel a test spanning these lengths uses (:meth:`travel_used`).

        Warns (:class:`TravelWarning`) above 80 % and raises OutOfTravelError if any part of the
        span falls outside the travel.
        """
        low, high = self.range_mm
        if min_length_mm < low or max_length_mm > high:
            raise OutOfTravelError(f"the test spans {min_length_mm:.3f}..{max_length_mm:.3f} mm but this "
                                   f"link measures {low:.3f}..{high:.3f} mm; change extensions or reset")
        r = self.reading_mm(np.array([min_length_mm, max_length_mm]))
        used = self.travel_used(min_length_mm, max_length_mm)
        if used > TRAVEL_WARNING_FRACTION:
            warnings.warn(f"the test uses {100 * used:.0f} % of the transducer travel (readings "
                          f"{r[0]:.3f}..{r[1]:.3f} mm of 0..{self.transducer.travel_mm:g})",
                          TravelWarning, stacklevel=2)
        return used

    @property
    def length_offset_mm(self) -> float:
        """``L − r``: add it to a reading to get the absolute length."""
        return self.base_length_mm - self.fixture_reading_mm

    def to_dict(self) -> dict:
        out = {"fixture_reading_mm": self.fixture_reading_mm, "fixture_length_mm": self.fixture_length_mm,
               "extensions_mm": list(self.extensions_mm), "transducer": self.transducer.name}
        if self.extension_names:
            out["extension_names"] = list(self.extension_names)
        return out

    @classmethod
    def from_dict(cls, data: dict) -> "LinkSetting":
        """The setting stored in a Run sidecar (``meta["link"]``); raises InputError if incomplete."""
        try:
            return cls(float(data["fixture_reading_mm"]), tuple(data.get("extensions_mm", ())),
                       float(data.get("fixture_length_mm", FIXTURE_LENGTH_MM)),
                       extension_names=tuple(data.get("extension_names", ())))
        except (KeyError, TypeError) as exc:
            raise InputError(f"link setting needs fixture_reading_mm (and optionally extensions_mm, "
                             f"fixture_length_mm): {exc!r}") from None


def set_link(fixture_reading_mm: float, extensions_mm=(), *, fixture_length_mm: float = FIXTURE_LENGTH_MM,
             transducer: Transducer = Transducer()) -> LinkSetting:
    """Set the link: the reading taken with the link in the fixture, and the extensions fitted after."""
    return LinkSetting(float(fixture_reading_mm), tuple(extensions_mm), fixture_length_mm, transducer)


def link_for(length_mm: float, *, kit_mm: dict | None = None, reading_at_length_mm: float | None = None,
             fixture_reading_mm: float | None = None) -> LinkSetting:
    """A link assembled from the kit for measuring lengths near ``length_mm``.

    Extensions are fitted (:func:`choose_extensions`) only when the bare link could not read
    ``length_mm`` inside the travel. The gauge is taken as set so that ``length_mm`` reads
    ``reading_at_length_mm`` (default: mid-travel), unless the reading actually taken in the
    fixture is given as ``fixture_reading_mm``.

    >>> link = link_for(352.0)
    >>> link.extension_names, round(link.length_mm(6.0), 3)
    (('E150',), 352.0)
    """
    kit = EXTENSION_KIT_MM if kit_mm is None else kit_mm
    length = positive(length_mm, "length_mm")
    travel = Transducer().travel_mm
    target = 0.5 * travel if reading_at_length_mm is None else float(reading_at_length_mm)
    bare = target - (length - FIXTURE_LENGTH_MM)
    # the link is set in the fixture, so a kit sum up to half the travel off still reads
    # ``length_mm`` at mid travel (the fixture reading then sits inside the travel too)
    names = () if 0.0 <= bare <= travel else choose_extensions(length, kit, max_error_mm=min(target, travel - target))
    extensions = tuple(kit[n] for n in names)
    if fixture_reading_mm is None:
        fixture_reading_mm = target - (length - FIXTURE_LENGTH_MM - sum(extensions))
    return LinkSetting(float(fixture_reading_mm), extensions, extension_names=names)


def choose_extensions(target_length_mm: float, kit_mm: dict | None = None, *,
                      fixture_length_mm: float = FIXTURE_LENGTH_MM, max_pieces: int = 3,
                      max_error_mm: float = 5.0) -> tuple[str, ...]:
    """Names of kit pieces whose sum brings the fixture length closest to ``target_length_mm``.

    Raises PlanError if no combination of at most ``max_pieces`` gets within ``max_error_mm``
    (5 mm: the link could then not be centred in the 12 mm travel; :func:`link_for` accepts up
    to half the travel, where the length still reads at mid travel).
    """
    from itertools import combinations_with_replacement

    kit = EXTENSION_KIT_MM if kit_mm is None else kit_mm
    need = positive(target_length_mm, "target_length_mm") - fixture_length_mm
    best, best_err = (), abs(need)
    for k in range(1, max_pieces + 1):  # fewest pieces that centre the link within ±3 mm of travel
        for combo in combinations_with_replacement(sorted(kit), k):
            err = abs(need - sum(kit[c] for c in combo))
            if err < best_err - 1e-12:
                best, best_err = combo, err
        if best_err <= 3.0:
            break
    if best_err > max_error_mm:
        raise PlanError(f"no set of ≤ {max_pieces} extension pieces brings the link within {max_error_mm:g} mm of "
                        f"{target_length_mm:.3f} mm (closest is {best_err:.3f} mm off)")
    return best
