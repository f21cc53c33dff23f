"""Error model of a physical arm: datum errors, link-length errors, gear transmission error, backlash.

The controller moves the joints to the *commanded* angles of its nominal model; the arm's joints
end up at the *physical* angles::

    s_j      = q_cmd_j + delta_j                        (the shaft's angle, physical frame)
    q_phys_j = play(s_j; backlash_j) + gear_j(s_j)

where ``delta_j = physical − reported`` is the datum (zero) error, ``gear_j`` the transmission error
and ``play`` the backlash hysteresis (the joint lags half the backlash behind the motor while
moving and holds still through a reversal). Gear error and backlash belong to the gears, so they
are functions of the *physical* shaft angle: after a zero change ``a`` (``delta -> delta + a``) the
commanded angle ``q`` meets the teeth where ``q + a`` did before (docs/method.md, "Gear
transmission error"). ``play`` is shift-invariant, so only the gear's argument carries ``delta``.
Link-length errors change the DH table itself (e.g. ``"a_mm.gamma"`` is the beta–gamma offset).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .._checks import finite_array
from ..errors import InputError
from .kinematics import play_operator
from .robot import RobotModel


@dataclass(frozen=True)
class GearError:
    """Transmission error of one joint, in joint degrees, as a harmonic series and/or a table.

    ::

        e(q) = sum_k amplitude_deg[k] · sin(order[k] · q + phase_deg[k])  +  interp(q; table)

    ``order`` counts cycles per joint revolution (it may be non-integer, e.g. a gear ratio).

    Examples
    --------
    >>> g = GearError(orders=(2.0,), amplitude_deg=(0.01,), phase_deg=(0.0,))
    >>> round(float(g.error_deg(45.0)), 6)
    0.01
    """

    orders: tuple = ()
    amplitude_deg: tuple = ()
    phase_deg: tuple = ()
    table_angle_deg: tuple = ()
    table_error_deg: tuple = ()

    def __post_init__(self):
        for name in ("orders", "amplitude_deg", "phase_deg", "table_angle_deg", "table_error_deg"):
            object.__setattr__(self, name, tuple(float(v) for v in
                                                 finite_array(getattr(self, name), name, ndim=1)))
        if not len(self.orders) == len(self.amplitude_deg) == len(self.phase_deg):
            raise InputError("orders, amplitude_deg and phase_deg must have the same length")
        if len(self.table_angle_deg) != len(self.table_error_deg):
            raise InputError("table_angle_deg and table_error_deg must have the same length")
        if len(self.table_angle_deg) == 1:
            raise InputError("a gear error table needs at least 2 rows")
        if np.any(np.diff(self.table_angle_deg) <= 0):
            raise InputError("table_angle_deg must be strictly increasing")

    def error_deg(self, q_deg) -> np.ndarray:
        """Transmission error at joint angle(s) ``q_deg`` (degrees in, degrees out)."""
        q = np.asarray(q_deg, dtype=float)
        out = np.zeros_like(q)
        q_rad = np.radians(q)
        for k, a, p in zip(self.orders, self.amplitude_deg, self.phase_deg):
            out = out + a * np.sin(k * q_rad + np.radians(p))
        if self.table_angle_deg:
            out = out + np.interp(q, self.table_angle_deg, self.table_error_deg)
        return out

    @property
    def is_zero(self) -> bool:
        return not any(self.amplitude_deg) and not any(self.table_error_deg)

    def shifted(self, shift_deg: float) -> "GearError":
        """The same teeth keyed to an angle ``shift_deg`` behind: ``new(q) = old(q + shift_deg)``.

        E.g. the physical-frame gear of a joint with datum error ``delta`` as the controller's
        commanded angle meets it: ``gear.shifted(delta)``.

        Examples
        --------
        >>> g = GearError(orders=(72.0,), amplitude_deg=(0.01,), phase_deg=(0.0,))
        >>> q = np.array([1.0, 2.0])
        >>> bool(np.allclose(g.shifted(0.3).error_deg(q), g.error_deg(q + 0.3)))
        True
        """
        a = float(shift_deg)
        if not np.isfinite(a):
            raise InputError(f"shift_deg must be finite, got {shift_deg!r}")
        return GearError(self.orders, self.amplitude_deg,
                         tuple((p + k * a) % 360.0 for k, p in zip(self.orders, self.phase_deg)),
                         tuple(t - a for t in self.table_angle_deg), self.table_error_deg)


@dataclass(frozen=True)
class ErrorModel:
    """What separates a physical arm from its nominal model.

    Attributes
    ----------
    datum_deg : dict joint -> degrees (physical − reported)
    geometry : dict parameter name -> increment (e.g. ``{"a_mm.gamma": 0.015}``), see
        :meth:`RobotModel.parameter_names`
    gear : dict joint -> :class:`GearError`
    backlash_deg : dict joint -> full backlash width in degrees
    """

    datum_deg: dict = field(default_factory=dict)
    geometry: dict = field(default_factory=dict)
    gear: dict = field(default_factory=dict)
    backlash_deg: dict = field(default_factory=dict)

    def __post_init__(self):
        for joint, width in self.backlash_deg.items():
            if not np.isfinite(width) or width < 0:
                raise InputError(f"backlash_deg[{joint!r}] must be ≥ 0, got {width!r}")
        for joint, g in self.gear.items():
            if not isinstance(g, GearError):
                raise InputError(f"gear[{joint!r}] must be a GearError, got {type(g).__name__}")

    def physical_model(self, nominal: RobotModel) -> RobotModel:
        """The nominal DH table with the datum and link-length errors applied."""
        for joint in (*self.datum_deg, *self.gear, *self.backlash_deg):
            nominal.joint_index(joint)  # unknown joints fail here, with their name
        model = nominal.with_parameters(self.geometry, add=True) if self.geometry else nominal
        return model.with_datum_errors(self.datum_deg)

    def physical_q_deg(self, q_cmd_deg, joint_names) -> np.ndarray:
        """Joint angles after gear error and backlash (datum errors live in the DH offsets).

        ``play(q) + gear(q + delta)``: the DH offsets add ``delta``, the gear is read at the
        physical shaft angle. ``q_cmd_deg`` is the ``(N, dof)`` commanded trajectory in time
        order: backlash depends on it.
        """
        q = finite_array(q_cmd_deg, "q_cmd_deg", ndim=2)
        names = tuple(joint_names)
        if q.shape[1] != len(names):
            raise InputError(f"q_cmd_deg has {q.shape[1]} columns for {len(names)} joints")
        if not any(self.backlash_deg.get(name, 0.0) or name in self.gear for name in names):
            view = q.view()   # nothing to add: a read-only view instead of a copy
            view.flags.writeable = False
            return view
        out = np.array(q)   # one copy: the commanded angles are only read
        for j, name in enumerate(names):
            width = self.backlash_deg.get(name, 0.0)
            if width:
                out[:, j] = play_operator(q[:, j], width)
            if name in self.gear:
                out[:, j] += self.gear[name].error_deg(q[:, j] + self.datum_deg.get(name, 0.0))
        return out

    def commanded_gear(self) -> dict:
        """Each joint's gear error keyed to its *commanded* angle at the current zero.

        What a joint sweep at the current zero measures: ``gear_j.shifted(delta_j)``. Give this,
        not :attr:`gear`, to a compensation that works in commanded angles.
        """
        return {j: g.shifted(self.datum_deg.get(j, 0.0)) for j, g in self.gear.items()}

    def ball_position_mm(self, nominal: RobotModel, q_cmd_deg) -> np.ndarray:
        """Where the physical ball really is, ``(N, 3)``, for a commanded trajectory ``(N, dof)``."""
        model = self.physical_model(nominal)
        return model.tool_position_mm(self.physical_q_deg(q_cmd_deg, model.joint_names))

    def distance_mm(self, nominal: RobotModel, q_cmd_deg, point_mm) -> np.ndarray:
        """Distances ``(N,)`` from the physical ball to a fixed point (a base ball) along a
        commanded trajectory ``(N, dof)``: :meth:`ball_position_mm` without its ``(N, 3)`` array."""
        model = self.physical_model(nominal)
        return model.distance_mm(self.physical_q_deg(q_cmd_deg, model.joint_names), point_mm)

    def with_datum(self, joint: str, delta_deg: float) -> "ErrorModel":
        """A copy whose datum error of ``joint`` is increased by ``delta_deg`` (e.g. a zero change)."""
        datum = dict(self.datum_deg)
        datum[joint] = datum.get(joint, 0.0) + float(delta_deg)
        return ErrorModel(datum, dict(self.geometry), dict(self.gear), dict(self.backlash_deg))

    def remastered(self, correction_deg: dict[str, float]) -> "ErrorModel":
        """The arm after its controller's zeros are changed by ``correction_deg`` (e.g. ``−delta``)."""
        model = self
        for joint, value in correction_deg.items():
            model = model.with_datum(joint, value)
        return model

    def to_dict(self) -> dict:
        """Plain JSON-ready description (for Run sidecars and reports)."""
        return {
            "datum_deg": dict(self.datum_deg),
            "geometry": dict(self.geometry),
            "gear": {j: {"orders": list(g.orders), "amplitude_deg": list(g.amplitude_deg),
                         "phase_deg": list(g.phase_deg), "table_angle_deg": list(g.table_angle_deg),
                         "table_error_deg": list(g.table_error_deg)} for j, g in self.gear.items()},
            "backlash_deg": dict(self.backlash_deg),
        }

    @classmethod
    def from_dict(cls, data: dict) -> "ErrorModel":
        gear = {j: GearError(**g) for j, g in data.get("gear", {}).items()}
        return cls(dict(data.get("datum_deg", {})), dict(data.get("geometry", {})), gear,
                   dict(data.get("backlash_deg", {})))

    def __str__(self) -> str:
        rows = ["error model"]
        rows += [f"  datum {j:>6}: {v:+.4f} deg" for j, v in self.datum_deg.items()]
        rows += [f"  geometry {k}: {v:+.4f}" for k, v in self.geometry.items()]
        for j, g in self.gear.items():
            amp = max((abs(a) for a in g.amplitude_deg), default=0.0)
            rows.append(f"  gear  {j:>6}: {len(g.orders)} harmonic(s), max {amp:.4f} deg"
                        + (f", table of {len(g.table_angle_deg)} rows" if g.table_angle_deg else ""))
        rows += [f"  backlash {j:>3}: {v:.4f} deg" for j, v in self.backlash_deg.items()]
        return "\n".join(rows)


def random_errors(rng: np.random.Generator, *, datum_range_deg: dict | None = None,
                  geometry_range: dict | None = None, gear_amplitude_deg: dict | None = None,
                  gear_orders: tuple = (36.0, 72.0), backlash_range_deg: dict | None = None
                  ) -> ErrorModel:
    """Draw a seeded error model: uniform datum/geometry errors in ±range, random-phase gears.

    Examples
    --------
    >>> e = random_errors(np.random.default_rng(1), datum_range_deg={"U": 0.3})
    >>> abs(e.datum_deg["U"]) <= 0.3
    True
    """
    if not isinstance(rng, np.random.Generator):
        raise InputError("rng must be a numpy.random.Generator (e.g. np.random.default_rng(seed))")
    datum = {j: float(rng.uniform(-r, r)) for j, r in (datum_range_deg or {}).items()}
    geometry = {k: float(rng.uniform(-r, r)) for k, r in (geometry_range or {}).items()}
    gear = {}
    for j, amp in (gear_amplitude_deg or {}).items():
        gear[j] = GearError(orders=gear_orders,
                            amplitude_deg=tuple(float(a) for a in amp * rng.uniform(0.5, 1.0, len(gear_orders))),
                            phase_deg=tuple(float(p) for p in rng.uniform(0, 360, len(gear_orders))))
    backlash = {j: float(rng.uniform(lo, hi)) for j, (lo, hi) in (backlash_range_deg or {}).items()}
    return ErrorModel(datum, geometry, gear, backlash)
