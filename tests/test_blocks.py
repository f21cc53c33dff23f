"""Computations done in blocks of rows (for long records) equal their one-pass definitions,
across block boundaries."""

import numpy as np
import pytest

from ballbar_lab._checks import all_finite, finite_array
from ballbar_lab.errors import InputError, PlanError
from ballbar_lab.model import kinematics
from ballbar_lab.model.errormodel import ErrorModel
from ballbar_lab.model.link import Transducer, link_for
from ballbar_lab.model.robot import fanuc_like
from ballbar_lab.virtual.simulate import VirtualRobot, gauge_readings


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_all_finite_finds_one_bad_value_anywhere(bad):
    values = np.linspace(-1e300, 1e300, 10_001)
    assert all_finite(values) and all_finite(np.zeros(0))
    for where in (0, 4_999, 10_000):
        spoiled = values.copy()
        spoiled[where] = bad
        assert not all_finite(spoiled)
        assert not all_finite(spoiled.reshape(73, 137))
        with pytest.raises(InputError, match="NaN or infinite"):
            finite_array(spoiled, "values")


def test_distance_equals_the_norm_of_the_positions():
    arm = fanuc_like()
    q = np.random.default_rng(0).uniform(-40, 40, (3 * kinematics.POINT_BLOCK + 5, 6))
    point = np.array([900.0, -150.0, 400.0])
    expected = np.linalg.norm(arm.tool_position_mm(q) - point, axis=1)
    np.testing.assert_array_equal(arm.distance_mm(q, point), expected)
    robot = VirtualRobot(errors=ErrorModel(datum_deg={"U": 0.1}, backlash_deg={"W": 0.002}))
    np.testing.assert_array_equal(robot.distance_mm(q, point),
                                  np.linalg.norm(robot.ball_position_mm(q) - point, axis=1))


def test_physical_angles_without_gear_or_backlash_are_a_read_only_view():
    q = np.random.default_rng(1).uniform(-40, 40, (50, 6))
    names = fanuc_like().joint_names
    phys = ErrorModel(datum_deg={"U": 0.2}).physical_q_deg(q, names)
    np.testing.assert_array_equal(phys, q)
    assert not phys.flags.writeable and np.shares_memory(phys, q)
    played = ErrorModel(backlash_deg={"W": 0.01}).physical_q_deg(q, names)
    assert not np.shares_memory(played, q) and not np.array_equal(played, q)


def test_gauge_noise_in_blocks_is_the_one_call_draw():
    link = link_for(200.0)
    length = link.base_length_mm + np.linspace(-1.0, 1.0, 10_007)
    reading = gauge_readings(length, link, np.random.default_rng(7))
    tr = link.transducer
    noise = np.random.default_rng(7).normal(0.0, tr.noise_um * 1e-3, size=length.size)
    expected = tr.quantise(link.fixture_reading_mm + (length - link.base_length_mm) + noise)
    np.testing.assert_array_equal(reading, expected)


@pytest.mark.parametrize("jump_at", [1, 4_095, 4_096, 4_097, 9_999])
def test_velocity_check_sees_a_jump_at_any_block_boundary(jump_at):
    tr = Transducer()
    t = np.arange(10_000) * 1e-3
    r = np.full(t.size, 6.0)
    r[jump_at:] += 0.3   # 300 mm/s for one interval
    with pytest.raises(PlanError, match="300.0 mm/s"):
        tr.check_velocity(t, r)
    r = 6.0 + 0.1 * np.sin(t)
    assert tr.check_velocity(t, r) == pytest.approx(
        float(np.max(np.abs(np.diff(r)) / np.diff(t))), rel=0, abs=0)
