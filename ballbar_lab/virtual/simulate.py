"""The virtual robot and virtual link: Runs exactly as the hardware would record them.

The controller plans with the *nominal* model (inverse kinematics of the programmed path about
the programmed base-ball position). The *physical* arm — nominal model plus an
:class:`~ballbar_lab.model.errormodel.ErrorModel` — puts the ball somewhere slightly different. The link
measures the true centre distance to the true base ball; the gauge adds noise, quantises to its
resolution and reports a relative reading. A Run holds time stamps, readings and the commanded
joint angles, as an acquisition would; the truth is kept in ``meta["truth"]`` for teaching and
tests, and every Run says ``simulated: true``.

Randomness comes only from the ``rng`` argument.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .._checks import finite_array, positive
from ..model.errormodel import ErrorModel
from ..errors import InputError
from ..model.inverse import PlanarChain, planar_ik
from ..files.checks import normalise_in_place
from ..files.run import Run
from ..model.link import LinkSetting, link_for
from ..model.paths import circle_path, sampling_plan, timed_path
from ..model.robot import RobotModel, fanuc_like
from ..model.wrist_geometry import circle_joints, teach_pose_deg


#: The paper's arm's tool-down pose (its roles' ``tool_down_deg``), for callers that plan for that arm;
#: every function here reads the robot's own.
CIRCLE_FIXED_DEG = fanuc_like().tool_down_deg()


@dataclass(frozen=True)
class VirtualRobot:
    """A nominal model (what the controller believes) and the errors of the physical arm."""

    nominal: RobotModel = field(default_factory=fanuc_like)
    errors: ErrorModel = field(default_factory=ErrorModel)

    @property
    def physical(self) -> RobotModel:
        return self.errors.physical_model(self.nominal)

    def ball_position_mm(self, q_cmd_deg) -> np.ndarray:
        """True ball centres ``(N, 3)`` for a commanded trajectory ``(N, dof)`` in time order."""
        return self.errors.ball_position_mm(self.nominal, q_cmd_deg)

    def distance_mm(self, q_cmd_deg, point_mm) -> np.ndarray:
        """True distances ``(N,)`` from the ball to ``point_mm`` (the base ball) for a commanded
        trajectory ``(N, dof)`` in time order."""
        return self.errors.distance_mm(self.nominal, q_cmd_deg, point_mm)

    def with_zero_change(self, joint: str, change_deg: float) -> "VirtualRobot":
        """The robot after its controller's zero of ``joint`` is changed by ``change_deg``.

        The physical angle becomes ``commanded + delta + change`` (docs/method.md, "U datum
        sweep"). Gear error and backlash stay on the physical shaft: commanding ``q`` after the
        change puts the ball where commanding ``q + change`` did before.
        """
        self.nominal.joint_index(joint)
        return VirtualRobot(self.nominal, self.errors.with_datum(joint, change_deg))

    def remastered(self, correction_deg: dict) -> "VirtualRobot":
        return VirtualRobot(self.nominal, self.errors.remastered(correction_deg))


#: Samples per block of the noise draws and the joint columns.
_ROW_BLOCK = 4096


def gauge_readings(length_mm: np.ndarray, link: LinkSetting, rng: np.random.Generator) -> np.ndarray:
    """What the gauge shows for true lengths: noise, quantisation, and the travel check."""
    if not isinstance(rng, np.random.Generator):
        raise InputError("rng must be a numpy.random.Generator (e.g. np.random.default_rng(seed))")
    tr = link.transducer
    reading = np.asarray(length_mm, dtype=float) - link.base_length_mm   # in place from here
    reading += link.fixture_reading_mm
    flat = reading.reshape(-1)
    for k in range(0, flat.size, _ROW_BLOCK):   # the same draws as one call, without an N-sized one
        block = flat[k:k + _ROW_BLOCK]
        block += rng.normal(0.0, tr.noise_um * 1e-3, size=block.shape)
    tr.quantise(reading, out=reading)
    tr.check_travel(reading, "simulated reading_mm")
    return reading


def simulate_motion(robot: VirtualRobot, time_s, q_cmd_deg, base_ball_mm, link: LinkSetting,
                    rng: np.random.Generator, *, procedure: str = "raw", **meta) -> Run:
    """Record a commanded joint trajectory with the link between the ball and the base ball.

    ``time_s (N,)`` and ``q_cmd_deg (N, dof)`` in time order; ``base_ball_mm (3,)`` is the *true*
    base-ball centre. Extra keywords go into the sidecar.
    """
    t = finite_array(time_s, "time_s", ndim=1, min_len=2)
    q = finite_array(q_cmd_deg, "q_cmd_deg", shape=(t.size, robot.nominal.dof))
    base = finite_array(base_ball_mm, "base_ball_mm", shape=(3,))
    length = robot.distance_mm(q, base)
    reading = gauge_readings(length, link, rng)
    link.transducer.check_velocity(t, reading)
    joints = _joint_columns(q)
    # the readings and joint columns are this function's own: rounded in place, not copied
    columns = {"time_s": t, **normalise_in_place(
        {"reading_mm": reading, **{f"q_deg.{j}": joints[i]
                                   for i, j in enumerate(robot.nominal.joint_names)}})}
    truth = dict(meta.pop("truth", {}))
    truth.update(errors=robot.errors.to_dict(), base_ball_mm=base.tolist())
    return Run.from_columns(columns, procedure=procedure, simulated=True, acquired=False,
                            link=link.to_dict(), robot=robot.nominal.name, truth=truth, **meta)


def _joint_columns(q: np.ndarray) -> np.ndarray:
    """Joint angles ``(N, dof)`` as contiguous columns ``(dof, N)``, copied a block of rows at a
    time: each column slice of the ``(N, dof)`` array would stride through all of it."""
    columns = np.empty((q.shape[1], q.shape[0]))
    for k in range(0, q.shape[0], _ROW_BLOCK):
        columns[:, k:k + _ROW_BLOCK] = q[k:k + _ROW_BLOCK].T
    return columns


def simulate_circle(robot: VirtualRobot, base_ball_mm, *, radius_mm: float = 200.0,
                    link: LinkSetting | None = None, rng: np.random.Generator,
                    feedrate_mm_min: float = 1000.0, n_samples: int = 3600, joints=None,
                    fixed_deg: dict | None = None, programmed_centre_mm=None, start_deg: float = 0.0,
                    sweep_deg: float = 360.0, approach_mm: float = 40.0, dwell_s: float = 0.5) -> Run:
    """A circle test as recorded: tangential approach, circle, tangential exit, gauge readings.

    The controller programs a circle of ``radius_mm`` in the plane of ``joints`` about
    ``programmed_centre_mm`` (default: the true base ball, i.e. no set-up error) using the nominal
    model's closed-form inverse kinematics; the physical arm runs it.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> run = simulate_circle(VirtualRobot(), default_base_ball_mm(), rng=rng, n_samples=720)
    >>> run.procedure, run.simulated, run.meta["nominal_radius_mm"]
    ('circle', True, 200.0)
    """
    radius = positive(radius_mm, "radius_mm")
    fixed = dict(robot.nominal.tool_down_deg() if fixed_deg is None else fixed_deg)
    joints = circle_joints(robot.nominal) if joints is None else tuple(joints)
    chain = PlanarChain.of(robot.nominal, joints, fixed)
    base = finite_array(base_ball_mm, "base_ball_mm", shape=(3,))
    centre = base if programmed_centre_mm is None else finite_array(programmed_centre_mm,
                                                                    "programmed_centre_mm", shape=(3,))
    centre = chain.from_plane(chain.to_plane(centre))[0]  # the ball cannot leave its plane
    link = link_for(radius) if link is None else link
    plan = sampling_plan(radius, feedrate_mm_min, n_samples, link.transducer.min_read_interval_s)
    path = circle_path(centre, radius, chain.basis, start_deg=start_deg, sweep_deg=sweep_deg,
                       approach_mm=approach_mm)
    t, points, angle, segment = timed_path(path, plan, dwell_s=dwell_s)
    q = planar_ik(chain, points)
    # the segment code never decreases along the path: the arc's ends by bisection
    arc_start, arc_stop = np.searchsorted(segment, 1), np.searchsorted(segment, 1, side="right")
    truth = {"arc_start_index": int(arc_start), "arc_end_index": int(arc_stop) - 1,
             "programmed_centre_mm": centre.tolist()}
    return simulate_motion(
        robot, t, q, base, link, rng, procedure="circle", nominal_radius_mm=radius,
        plan={"link_length_mm": radius, "feedrate_mm_min": plan.feedrate_mm_min,
              "n_samples": plan.n_samples, "interval_s": plan.interval_s,
              "contour_time_s": plan.contour_time_s},
        path={"centre_mm": centre.tolist(), "basis": chain.basis.tolist(), "start_deg": start_deg,
              "sweep_deg": sweep_deg, "direction": path.direction, "approach_mm": approach_mm,
              "joints": list(joints), "fixed_deg": fixed, "dwell_s": dwell_s},
        truth=truth)


def circle_teach_pose_deg(model: RobotModel) -> np.ndarray:
    """The pose at which the circle test's centre is taught: tool down, shoulder/elbow at the roles'
    ``teach_deg`` (:func:`~ballbar_lab.model.wrist_geometry.teach_pose_deg`)."""
    return teach_pose_deg(model)


def default_base_ball_mm(robot: RobotModel | None = None) -> np.ndarray:
    """Nominal base-ball centre of the default circle test: the ball's place at the teach pose."""
    model = fanuc_like() if robot is None else robot
    return model.tool_position_mm(circle_teach_pose_deg(model))


def taught_base_ball_mm(robot: VirtualRobot, q_teach_deg=None) -> np.ndarray:
    """Where the base ball really is when its centre is taught with the robot itself.

    The operator jogs the robot until its ball coincides with the base ball, so the base ball sits
    where the *physical* arm puts the ball at the teach pose, while the controller records the
    *nominal* position there; the difference is the set-up error the circle analysis removes.
    """
    q = circle_teach_pose_deg(robot.nominal) if q_teach_deg is None else finite_array(
        q_teach_deg, "q_teach_deg", shape=(robot.nominal.dof,))
    return robot.ball_position_mm(q[None])[0]
