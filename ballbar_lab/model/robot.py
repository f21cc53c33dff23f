"""Robot model: a DH table as plain data, its parameter vector, forward kinematics and views.

A :class:`RobotModel` is frozen data (a standard DH table, joint names and the measuring-ball
offset in the flange frame). Its numbers can be read and changed by name as a flat parameter
vector (``"offset_deg.U"``, ``"a_mm.gamma"``, ``"tool_mm.z"`` …), which is what calibration fits.
Errors that are not geometry (gear transmission error, backlash) live in
:mod:`ballbar_lab.model.errormodel`.

A model also carries, as data, what the procedures need to know about the arm: its joint roles
(:class:`~ballbar_lab.model.roles.JointRoles`: base, shoulder/elbow pair, wrist roll/bend/flange,
tool-down pose), joint limits (deg) and speeds (deg/s), the controller's joint convention (a
JSON-able dict, read by :mod:`ballbar_lab.programs`) and a base transform (4x4, mm) from the world
frame to DH frame 0. Other descriptions come in through :meth:`RobotModel.from_dh` (standard or
modified DH), :meth:`RobotModel.from_urdf` and :func:`ballbar_lab.model.dh.from_roboticstoolbox`.

Conventions (docs/method.md, "Conventions"): millimetres and degrees at the boundary. On the
paper's arm (:func:`fanuc_like`) positive W leans the lower arm forward, positive U lifts the
forearm (opens the W–U angle beyond 90°), positive beta lifts the tool.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from . import kinematics as kin
from .._checks import finite_array
from ..errors import InputError
from .roles import ROLE_MEANING, JointRoles

_DH_FIELDS = ("a_mm", "alpha_deg", "d_mm", "offset_deg")
_ALL_FIELDS = _DH_FIELDS + ("beta_deg",)   # + the Hayati tilt
DEFAULT_LIMIT_DEG = (-360.0, 360.0)
DEFAULT_SPEED_DEG_S = 180.0


def _tuple(values, n: int, name: str) -> tuple:
    arr = finite_array(values, name, ndim=1)
    if arr.shape[0] != n:
        raise InputError(f"{name} must have {n} entries (one per joint), got {arr.shape[0]}")
    return tuple(float(v) for v in arr)


@dataclass(frozen=True)
class RobotModel:
    """A serial arm of revolute joints in standard DH form, with a measuring ball on its flange.

    Attributes are tuples with one entry per joint (``a_mm``, ``alpha_deg``, ``d_mm``,
    ``offset_deg``); ``tool_mm`` is the ball centre in the last frame. ``roles`` (JointRoles or
    None), ``limits_deg`` ((low, high) per joint, default ±360), ``speeds_deg_s`` (per joint,
    default 180), ``controller`` (dict, see :mod:`ballbar_lab.programs`) and ``base`` (4x4 world
    <- frame 0, mm; None is the identity) are data the kinematics of the chain do not use, except
    ``base``, which places the chain. ``str(model)`` prints the table.

    Examples
    --------
    >>> arm = RobotModel.from_dh([600, 700], [0, 0], [0, 0], [0, 0], ("W", "U"), (0, 0, 0))
    >>> arm.tool_position_mm([0, 90]).round(6).tolist()
    [600.0, 700.0, 0.0]
    """

    joint_names: tuple
    a_mm: tuple
    alpha_deg: tuple
    d_mm: tuple
    offset_deg: tuple
    tool_mm: tuple = (0.0, 0.0, 0.0)
    name: str = "robot"
    roles: JointRoles | None = None
    limits_deg: tuple | None = None
    speeds_deg_s: tuple | None = None
    controller: dict | None = None
    base: tuple | None = None
    #: Modified (Hayati) tilt of each joint's frame about its y axis, deg (empty: all 0).
    beta_deg: tuple = ()
    _arrays: tuple = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        n = len(self.joint_names)
        if n == 0:
            raise InputError("joint_names must name at least one joint")
        if len(set(self.joint_names)) != n:
            raise InputError(f"joint_names must be unique, got {self.joint_names}")
        for f in _DH_FIELDS:
            object.__setattr__(self, f, _tuple(getattr(self, f), n, f))
        object.__setattr__(self, "joint_names", tuple(str(j) for j in self.joint_names))
        object.__setattr__(self, "tool_mm", _tuple(self.tool_mm, 3, "tool_mm"))
        object.__setattr__(self, "beta_deg", _tuple(self.beta_deg if len(self.beta_deg) else np.zeros(n), n,
                                                        "beta_deg"))
        arrays = (np.array(self.a_mm), np.radians(self.alpha_deg), np.array(self.d_mm),
                  np.radians(self.offset_deg), np.array(self.tool_mm), np.radians(self.beta_deg))
        object.__setattr__(self, "_arrays", arrays)
        self._check_data(n)

    def _check_data(self, n: int) -> None:
        if self.roles is not None:
            if not isinstance(self.roles, JointRoles):
                raise InputError(f"roles must be a JointRoles or None, got {type(self.roles).__name__}")
            self.roles.check(self.joint_names)
        lim = [DEFAULT_LIMIT_DEG] * n if self.limits_deg is None else list(self.limits_deg)
        if len(lim) != n:
            raise InputError(f"limits_deg must have {n} (low, high) pairs, one per joint, got {len(lim)}")
        pairs = []
        for j, pair in zip(self.joint_names, lim):
            lo, hi = finite_array(pair, f"limits_deg[{j!r}]", shape=(2,))
            if not lo < hi:
                raise InputError(f"limits_deg[{j!r}] must be (low, high) with low < high, got {tuple(pair)}")
            pairs.append((float(lo), float(hi)))
        object.__setattr__(self, "limits_deg", tuple(pairs))
        speeds = (DEFAULT_SPEED_DEG_S,) * n if self.speeds_deg_s is None else self.speeds_deg_s
        speeds = _tuple(speeds, n, "speeds_deg_s")
        if min(speeds) <= 0:
            raise InputError(f"speeds_deg_s must be positive, got {speeds}")
        object.__setattr__(self, "speeds_deg_s", speeds)
        if self.controller is not None and not isinstance(self.controller, dict):
            raise InputError(f"controller must be a dict (vendor, joint_names, sign, zero_deg, coupling) "
                             f"or None, got {type(self.controller).__name__}")
        object.__setattr__(self, "controller", dict(self.controller or {}))
        if self.base is not None:
            b = finite_array(self.base, "base", shape=(4, 4))
            r = b[:3, :3]
            if not np.allclose(r.T @ r, np.eye(3), atol=1e-9) or np.linalg.det(r) < 0 or \
                    not np.allclose(b[3], [0, 0, 0, 1]):
                raise InputError("base must be a rigid 4x4 transform (rotation, translation in mm)")
            base = None if np.array_equal(b, np.eye(4)) else tuple(map(tuple, b.tolist()))
            object.__setattr__(self, "base", base)

    @classmethod
    def from_dh(cls, a_mm, alpha_deg, d_mm, offset_deg, joint_names, tool_mm=(0.0, 0.0, 0.0),
                name: str = "robot", *, convention: str = "standard", base=None, **data) -> "RobotModel":
        """Build a model from DH columns (one row per joint), mm and degrees.

        ``convention="standard"``: ``T_i = Rz(q_i + offset_i) Tz(d_i) Tx(a_i) Rx(alpha_i)``;
        ``"modified"`` (Craig): ``T_i = Rx(alpha_i) Tx(a_i) Rz(q_i + offset_i) Tz(d_i)``, converted
        exactly into the standard form with a base transform (:func:`ballbar_lab.model.dh.modified_to_standard`).
        ``base`` (4x4, mm) places frame 0 in the world; ``data`` takes ``roles``, ``limits_deg``,
        ``speeds_deg_s``, ``controller``.

        >>> m = RobotModel.from_dh([0, 600], [90, 0], [0, 0], [0, 0], ("A", "B"), convention="modified")
        >>> m.a_mm, m.alpha_deg
        ((600.0, 0.0), (0.0, 0.0))
        """
        from .dh import modified_to_standard

        if convention not in ("standard", "modified"):
            raise InputError(f"convention must be 'standard' or 'modified', got {convention!r}")
        if convention == "modified":
            a_mm, alpha_deg, d_mm, offset_deg, base = modified_to_standard(a_mm, alpha_deg, d_mm, offset_deg,
                                                                           base)
        return cls(tuple(joint_names), a_mm, alpha_deg, d_mm, offset_deg, tool_mm, name, base=base, **data)

    @classmethod
    def from_urdf(cls, path, tool_mm=(0.0, 0.0, 0.0), **kw) -> "RobotModel":
        """A model of a URDF file's revolute chain (:func:`ballbar_lab.model.urdf.from_urdf`)."""
        from .urdf import from_urdf

        return from_urdf(path, tool_mm=tool_mm, **kw)

    # ---- roles, limits --------------------------------------------------------------------
    def role(self, role: str) -> str:
        """The joint holding ``role`` (e.g. ``"wrist_bend"``); InputError if the model lacks it."""
        if role not in ROLE_MEANING:
            raise InputError(f"unknown role {role!r}; roles are {tuple(ROLE_MEANING)}")
        joint = None if self.roles is None else getattr(self.roles, role)
        if joint is None:
            raise InputError(f"robot {self.name!r} has no {role} joint ({ROLE_MEANING[role]}); give it "
                             f"roles=JointRoles({role}=...)")
        return joint

    def pose_deg(self, angles_deg: dict | None = None) -> np.ndarray:
        """A full pose ``(dof,)`` from ``{joint: deg}`` (others 0)."""
        q = np.zeros(self.dof)
        for j, v in (angles_deg or {}).items():
            q[self.joint_index(j)] = float(v)
        return q

    def tool_down_deg(self) -> dict:
        """The circle test's held joints (the roles' tool-down pose); InputError without roles."""
        if self.roles is None:
            raise InputError(f"robot {self.name!r} has no roles; give it roles=JointRoles(...) with a "
                             "tool_down_deg pose")
        return dict(self.roles.tool_down_deg)

    def outside_limits(self, q_deg) -> tuple | None:
        """``(pose index, joint, angle)`` of the first angle outside ``limits_deg``, or None."""
        q = np.atleast_2d(finite_array(q_deg, "q_deg"))
        lim = np.array(self.limits_deg)
        bad = np.argwhere((q < lim[:, 0] - 1e-9) | (q > lim[:, 1] + 1e-9))
        if bad.size == 0:
            return None
        i, k = bad[0]
        return int(i), self.joint_names[k], float(q[i, k])

    # ---- size and names -------------------------------------------------------------------
    @property
    def dof(self) -> int:
        return len(self.joint_names)

    def joint_index(self, joint: str) -> int:
        """Position of ``joint`` in the chain; raises InputError for an unknown name."""
        try:
            return self.joint_names.index(joint)
        except ValueError:
            raise InputError(f"unknown joint {joint!r}; this model has {self.joint_names}") from None

    # ---- parameter vector -----------------------------------------------------------------
    def parameter_names(self) -> list[str]:
        """Names of every geometric parameter, e.g. ``"a_mm.W"``, ``"offset_deg.U"``, ``"beta_deg.W"``
        (the Hayati tilt), ``"tool_mm.z"``."""
        names = [f"{f}.{j}" for j in self.joint_names for f in _ALL_FIELDS]
        return names + ["tool_mm.x", "tool_mm.y", "tool_mm.z"]

    def parameters(self) -> dict[str, float]:
        """The parameter vector as an ordered ``name -> value`` dict."""
        out = {}
        for i, j in enumerate(self.joint_names):
            for f in _ALL_FIELDS:
                out[f"{f}.{j}"] = getattr(self, f)[i]
        for axis, value in zip("xyz", self.tool_mm):
            out[f"tool_mm.{axis}"] = value
        return out

    def with_parameters(self, values: dict[str, float] | None = None, *, add: bool = False,
                        **kw) -> "RobotModel":
        """A copy with parameters set (or, with ``add=True``, incremented) by name.

        ``datum_deg.<joint>`` is accepted as an alias of ``offset_deg.<joint>`` (a datum error adds
        to the DH offset: physical angle = commanded + datum error).
        """
        changes = dict(values or {}, **kw)
        cols = {f: list(getattr(self, f)) for f in _ALL_FIELDS}
        tool = list(self.tool_mm)
        for key, value in changes.items():
            field_name, _, target = key.partition(".")
            if field_name == "datum_deg":
                field_name = "offset_deg"
            if field_name == "tool_mm" and target in ("x", "y", "z"):
                k = "xyz".index(target)
                tool[k] = tool[k] + value if add else value
            elif field_name in cols:
                i = self.joint_index(target)
                cols[field_name][i] = cols[field_name][i] + value if add else value
            else:
                raise InputError(f"unknown parameter {key!r}; known: {self.parameter_names()}")
        return replace(self, **{f: tuple(v) for f, v in cols.items()}, tool_mm=tuple(tool))

    def with_datum_errors(self, datum_deg: dict[str, float]) -> "RobotModel":
        """The physical arm whose joints sit ``datum_deg`` away from what the controller reports."""
        return self.with_parameters({f"offset_deg.{j}": v for j, v in datum_deg.items()}, add=True)

    def with_tool(self, tool_mm) -> "RobotModel":
        return replace(self, tool_mm=tuple(tool_mm))

    # ---- kinematics -----------------------------------------------------------------------
    def _q_rad(self, q_deg) -> tuple[np.ndarray, bool]:
        q = finite_array(q_deg, "q_deg")
        single = q.ndim == 1
        q = np.atleast_2d(q)
        if q.ndim != 2 or q.shape[1] != self.dof:
            raise InputError(f"q_deg must have shape (N, {self.dof}) or ({self.dof},), got {q.shape}")
        return np.radians(q), single

    def frames(self, q_deg) -> np.ndarray:
        """Frames 0..dof in the base frame for each pose, shape ``(N, dof + 1, 4, 4)``."""
        q, _ = self._q_rad(q_deg)
        a, alpha, d, offset, _tool, beta = self._arrays
        frames = kin.chain_frames(q, a, alpha, d, offset, beta)
        return frames if self.base is None else np.asarray(self.base) @ frames

    def tool_position_mm(self, q_deg) -> np.ndarray:
        """Ball centre in the base frame: ``(N, 3)`` for ``(N, dof)`` joint angles, ``(3,)`` for one pose."""
        rows = np.shape(q_deg)[0] if np.ndim(q_deg) == 2 else 1
        if rows > kin.POINT_BLOCK:  # in blocks: no N-sized temporaries (they would not stay in cache)
            q_deg = np.asarray(q_deg)
            out = np.empty((rows, 3))
            for k in range(0, rows, kin.POINT_BLOCK):
                out[k:k + kin.POINT_BLOCK] = self.tool_position_mm(q_deg[k:k + kin.POINT_BLOCK])
            return out
        q, single = self._q_rad(q_deg)
        a, alpha, d, offset, tool, beta = self._arrays
        p = kin.chain_point(q, a, alpha, d, offset, tool, beta)
        if self.base is not None:
            b = np.asarray(self.base)
            p = p @ b[:3, :3].T + b[:3, 3]
        return p[0] if single else p

    def distance_mm(self, q_deg, point_mm) -> np.ndarray:
        """Distance ``(N,)`` from the ball to a fixed point ``(3,)`` for ``(N, dof)`` joint angles,
        in blocks of poses (no ``(N, 3)`` positions are kept)."""
        q = np.atleast_2d(np.asarray(q_deg, dtype=float))
        point = finite_array(point_mm, "point_mm", shape=(3,))
        out = np.empty(q.shape[0])
        for k in range(0, q.shape[0], kin.POINT_BLOCK):
            out[k:k + kin.POINT_BLOCK] = np.linalg.norm(
                self.tool_position_mm(q[k:k + kin.POINT_BLOCK]) - point, axis=1)
        return out

    def jacobian_mm_per_deg(self, q_deg) -> np.ndarray:
        """d(ball centre)/d(joint angle): ``(N, 3, dof)`` mm per degree (``(3, dof)`` for one pose)."""
        _z, _o, _p, jac = self.axes(q_deg, jacobian=True)
        return jac

    def axes(self, q_deg, *, jacobian: bool = False):
        """Joint axes ``z (N, dof, 3)``, their origins ``o (N, dof, 3)`` and the ball ``(N, 3)``.

        Joint ``k`` turns about ``z[:, k]`` through ``o[:, k]``. With ``jacobian=True`` the
        position Jacobian (mm per degree, as :meth:`jacobian_mm_per_deg`) is returned fourth.
        Single poses give arrays without the leading axis.
        """
        q, single = self._q_rad(q_deg)
        a, alpha, d, offset, tool, beta = self._arrays
        z, o, p = kin.joint_axes(q, a, alpha, d, offset, tool, beta)
        if self.base is not None:
            b = np.asarray(self.base)
            z, o, p = z @ b[:3, :3].T, o @ b[:3, :3].T + b[:3, 3], p @ b[:3, :3].T + b[:3, 3]
        out = [z, o, p]
        if jacobian:
            out.append(kin.axes_jacobian(z, o, p) * (np.pi / 180.0))
        return tuple(x[0] for x in out) if single else tuple(out)

    # ---- views ----------------------------------------------------------------------------
    def view(self, moving, fixed_deg: dict[str, float] | None = None) -> "JointView":
        """The same arm with only the ``moving`` joints free and the rest held at ``fixed_deg`` (0)."""
        return JointView(self, tuple(moving), dict(fixed_deg or {}))

    def __str__(self) -> str:
        head = f"{self.name}: {self.dof}-joint DH model (standard), mm and deg"
        width = max(6, *(len(j) for j in self.joint_names))
        rows = [f"{'joint':>{width}} {'a_mm':>9} {'alpha_deg':>10} {'d_mm':>9} {'offset_deg':>11} "
                f"{'limits_deg':>16} {'deg_s':>6}  role"]
        for i, j in enumerate(self.joint_names):
            lo, hi = self.limits_deg[i]
            role = (self.roles.role_of(j) if self.roles else None) or "-"
            rows.append(f"{j:>{width}} {self.a_mm[i]:9.3f} {self.alpha_deg[i]:10.4f} {self.d_mm[i]:9.3f} "
                        f"{self.offset_deg[i]:11.4f} {f'{lo:g}..{hi:g}':>16} {self.speeds_deg_s[i]:6g}  {role}")
        tool = ", ".join(f"{v:.3f}" for v in self.tool_mm)
        tilts = [f"{j} {b:+.4f}" for j, b in zip(self.joint_names, self.beta_deg) if b]
        out = [head, *rows, f"  tool ball (flange frame): ({tool}) mm"]
        if tilts:
            out.append(f"  Hayati tilt beta_deg: {', '.join(tilts)}")
        if self.roles is not None and self.roles.tool_down_deg:
            out.append("  tool down: " + ", ".join(f"{j} {v:g}" for j, v in self.roles.tool_down_deg.items()))
        if self.base is not None:
            out.append("  base (world <- frame 0): " + str(np.round(np.asarray(self.base), 4).tolist()))
        if self.controller.get("vendor"):
            out.append(f"  controller: {self.controller['vendor']}")
        return "\n".join(out)

    def __repr__(self) -> str:
        return f"RobotModel(name={self.name!r}, joints={self.joint_names})"


@dataclass(frozen=True)
class JointView:
    """A robot with some joints held still: ``q_deg`` holds only the moving joints.

    This is how the package gets its 2-DOF (W, U) and 3-DOF (theta, W, U) models from the full arm
    without redrawing the geometry.
    """

    model: RobotModel
    moving: tuple
    fixed_deg: dict

    def __post_init__(self):
        idx = [self.model.joint_index(j) for j in self.moving]
        if len(set(idx)) != len(idx):
            raise InputError(f"moving joints must be distinct, got {self.moving}")
        for j in self.fixed_deg:
            self.model.joint_index(j)

    @property
    def dof(self) -> int:
        return len(self.moving)

    @property
    def joint_names(self) -> tuple:
        return self.moving

    def full_q_deg(self, q_deg) -> np.ndarray:
        """Scatter ``(N, dof_view)`` angles into ``(N, dof_model)`` with the held joints filled in."""
        q = finite_array(q_deg, "q_deg")
        single = q.ndim == 1
        q = np.atleast_2d(q)
        if q.ndim != 2 or q.shape[1] != self.dof:
            raise InputError(f"q_deg must have shape (N, {self.dof}), got {q.shape}")
        full = np.zeros((q.shape[0], self.model.dof))
        for j, v in self.fixed_deg.items():
            full[:, self.model.joint_index(j)] = v
        for k, j in enumerate(self.moving):
            full[:, self.model.joint_index(j)] = q[:, k]
        return full[0] if single else full

    def tool_position_mm(self, q_deg) -> np.ndarray:
        return self.model.tool_position_mm(self.full_q_deg(q_deg))

    def jacobian_mm_per_deg(self, q_deg) -> np.ndarray:
        full = self.full_q_deg(q_deg)
        cols = [self.model.joint_index(j) for j in self.moving]
        return self.model.jacobian_mm_per_deg(full)[..., cols]

    def __str__(self) -> str:
        held = ", ".join(f"{j}={v:g}°" for j, v in self.fixed_deg.items()) or "others at 0°"
        return f"{self.dof}-DOF view ({', '.join(self.moving)}; {held}) of\n{self.model}"


def fanuc_like(**kw) -> RobotModel:
    """The paper's arm, the default virtual robot (:mod:`ballbar_lab.model.catalogue.fanuc_like`).

    >>> fanuc_like().tool_position_mm([0, 0, 0, 0, 0, 0]).round(6).tolist()
    [1000.0, -100.0, 1050.0]
    """
    from .catalogue.fanuc_like import robot

    return robot(**kw)
