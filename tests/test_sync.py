"""Synchronisation on synthetic tangent-approach data: entry/exit found within 2 samples."""

import numpy as np
import pytest

from ballbar_lab.errors import InputError, NoContourError
from ballbar_lab.files.run import Run, load_run, save_run
from ballbar_lab.analysis import _runs
from ballbar_lab.analysis.sync import Contour, assign_angles, find_contour, synchronise


def tangent_run(rng, radius_mm=200.0, n_circle=3600, lead_mm=35.0, noise_mm=0.0005,
                quantum_mm=0.0005, steps_mm=(0.003, -0.002, 0.004, -0.003),
                centre_mm=(0.02, -0.015), tail_stop_mm=None):
    """Link lengths along: a tangent approach line, a full circle, a tangent exit line.

    The path is sampled every delta = 2 pi R / n_circle of arc length, starting at a random
    fraction of a sample, so the tangent points fall between samples. Returns the lengths and
    the true first and last sample indices on the circle.
    """
    delta = 2 * np.pi * radius_mm / n_circle
    u_in = lead_mm                                  # arc-length position of the entry point
    u_out = u_in + 2 * np.pi * radius_mm            # of the exit point
    u = rng.uniform(0, delta) + delta * np.arange(int((u_out + lead_mm) / delta))
    if tail_stop_mm is not None:                     # the robot stops after the exit
        u = np.minimum(u, u_out + tail_stop_mm)
    phi = (u - u_in) / radius_mm
    x = np.where(u < u_in, radius_mm, np.where(u > u_out, radius_mm, radius_mm * np.cos(phi)))
    y = np.where(u < u_in, u - u_in, np.where(u > u_out, u - u_out, radius_mm * np.sin(phi)))
    # base ball slightly off the circle centre (set-up error)
    length = np.hypot(x - centre_mm[0], y - centre_mm[1])
    on = (u >= u_in) & (u <= u_out)
    # backlash-like steps: the reading shifts by a few µm at four places on the circle
    where = np.flatnonzero(on)
    for frac, h in zip((0.07, 0.44, 0.57, 0.9), steps_mm):
        length[where[int(frac * where.size)]:] += h
    length = length + rng.normal(0, noise_mm, u.size)
    if quantum_mm:
        length = np.round(length / quantum_mm) * quantum_mm
    return length, int(where[0]), int(where[-1])


@pytest.mark.parametrize("n_circle", [720, 1800, 3600])
def test_entry_and_exit_within_two_samples_over_many_seeds(n_circle):
    worst = 0
    for seed in range(40):
        rng = np.random.default_rng(seed)
        length, start, end = tangent_run(rng, n_circle=n_circle)
        c = find_contour(length, 200.0, slope_threshold_mm=0.002)
        worst = max(worst, abs(c.start - start), abs(c.end - end))
        assert abs(c.start_exact - start) < 2.0 and abs(c.end_exact - end) < 2.0
    assert worst <= 2


def test_other_radius_and_robot_stopping_after_the_exit():
    for seed in range(10):
        rng = np.random.default_rng(100 + seed)
        length, start, end = tangent_run(rng, radius_mm=350.0, n_circle=2000, tail_stop_mm=20.0)
        c = find_contour(length, 350.0, slope_threshold_mm=0.002)
        assert abs(c.start - start) <= 2 and abs(c.end - end) <= 2


def test_dwell_inside_the_window_before_and_after_the_circle():
    rng = np.random.default_rng(21)
    length, start, end = tangent_run(rng, radius_mm=500.0, n_circle=1800, lead_mm=40.0)
    # 40 mm of tangent approach on a 500 mm circle ends 1.6 mm from nominal: inside the window
    assert abs(length[0] - 500.0) < 2.0
    dwell = 60
    pad = np.concatenate([np.full(dwell, length[0]), length, np.full(dwell, length[-1])])
    pad = pad + np.round(rng.normal(0, 0.0005, pad.size) / 0.0005) * 0.0005
    c = find_contour(pad, 500.0, slope_threshold_mm=0.002)
    assert abs(c.start - (start + dwell)) <= 2 and abs(c.end - (end + dwell)) <= 2
    assert "longest of 3 flat segments" in c.message


def test_backlash_steps_do_not_end_the_contour():
    rng = np.random.default_rng(7)
    length, start, end = tangent_run(rng, steps_mm=(0.008, -0.008, 0.008, -0.008))
    c = find_contour(length, 200.0, slope_threshold_mm=0.0025)
    assert abs(c.end - end) <= 2


def test_no_circle_raises():
    rng = np.random.default_rng(3)
    s = np.arange(-60.0, 60.0, 0.35)
    far = np.hypot(150.0, s) + rng.normal(0, 0.0005, s.size)       # never near 200 mm
    with pytest.raises(NoContourError, match="never come within window_mm=2"):
        find_contour(far, 200.0, 0.002)
    past = np.hypot(199.0, s) + rng.normal(0, 0.0005, s.size)      # passes through the window
    with pytest.raises(NoContourError):
        find_contour(past, 200.0, 0.002)
    steep = 199.0 + 0.01 * np.arange(300)                           # always moving
    with pytest.raises(NoContourError, match="never stays below"):
        find_contour(steep, 200.0, 0.002)
    with pytest.raises(NoContourError, match="too few"):
        find_contour([200.0] * 5, 200.0, 0.002)


def test_bad_arguments():
    with pytest.raises(InputError, match="reading_mm"):
        find_contour([200.0, np.nan] * 20, 200.0, 0.002)
    with pytest.raises(InputError, match="slope_threshold_mm"):
        find_contour(np.full(50, 200.0), 200.0, 0.0)
    with pytest.raises(InputError, match="smooth"):
        find_contour(np.full(50, 200.0), 200.0, 0.002, smooth=0)
    with pytest.raises(InputError, match="direction"):
        assign_angles(Contour(0, 9, 0.0, 9.0, 0.002), direction="up")


def test_assign_angles_uniform_and_direction():
    c = Contour(5, 9, 5.0, 9.0, 0.002)
    assert assign_angles(c, 0, 360).tolist() == [0.0, 90.0, 180.0, 270.0, 360.0]
    assert assign_angles(c, 90, 180, "cw").tolist() == [90.0, 45.0, 0.0, -45.0, -90.0]
    frac = Contour(5, 9, 4.5, 9.5, 0.002)  # tangent points between samples
    assert assign_angles(frac, 0, 100).tolist() == [10.0, 30.0, 50.0, 70.0, 90.0]


def test_synchronise_gives_a_circle_run_that_round_trips(tmp_path):
    rng = np.random.default_rng(11)
    length, start, end = tangent_run(rng, n_circle=900)
    n = length.size
    raw = Run.from_columns({"time_s": np.arange(n) * 0.01, "reading_mm": length - 194.0,
                            "length_mm": length, "q_deg.W": np.linspace(0, 1, n)},
                           procedure="circle", nominal_radius_mm=200.0, simulated=True)
    circle = synchronise(raw, slope_threshold_mm=0.002)
    assert circle.procedure == "circle" and circle.simulated
    assert circle.columns == ["time_s", "angle_deg", "radius_mm", "q_deg.W"]
    assert abs(circle.meta["sync"]["start"] - start) <= 2
    assert abs(len(circle) - (end - start + 1)) <= 3
    assert abs(circle.angle_deg[0]) < 0.6 and abs(circle.angle_deg[-1] - 360) < 0.6
    # radial values on the circle stay within the set-up error + steps + noise of nominal
    assert np.all(np.abs(circle.radius_mm - 200.0) < 0.06)
    # the same from the relative reading plus the link offset
    again = synchronise(raw.with_meta(), 0.002, length_offset_mm=194.0)
    np.testing.assert_allclose(again.radius_mm, circle.radius_mm, atol=1e-9)
    csv_path, _ = save_run(circle, tmp_path / "sync")
    assert load_run(csv_path) == circle


def test_synchronise_needs_a_length():
    run = Run.from_columns({"time_s": [0.0, 1.0], "reading_mm": [1.0, 1.0]}, procedure="raw")
    with pytest.raises(InputError, match="length_mm column"):
        synchronise(run, 0.002, 200.0)
    with pytest.raises(InputError, match="nominal"):
        synchronise(run, 0.002, length_offset_mm=199.0)


# ------------------------------------------------------------------ planned sample count

def planned_circle_run(n_samples=1800, seed=0, gear_order=120.0, gear_deg=0.01):
    """A simulated circle with a taught base ball, a U datum error of 0.25 deg and gear error."""
    from ballbar_lab.model.errormodel import ErrorModel, GearError
    from ballbar_lab.virtual.simulate import VirtualRobot, default_base_ball_mm, simulate_circle, taught_base_ball_mm

    gear = GearError((gear_order,), (gear_deg,), (30.0,))
    robot = VirtualRobot(errors=ErrorModel(datum_deg={"U": 0.25}, gear={"U": gear, "W": gear}))
    return simulate_circle(robot, taught_base_ball_mm(robot), programmed_centre_mm=default_base_ball_mm(),
                           rng=np.random.default_rng(seed), n_samples=n_samples)


def planned_threshold(n_samples):
    from ballbar_lab.analysis.sync import PLANNED_SLOPE_FRACTION, slope_threshold_for
    return slope_threshold_for(200.0, n_samples, PLANNED_SLOPE_FRACTION)


def source_rows(raw, circle):
    return np.searchsorted(raw.time_s, circle.time_s)


def test_planned_count_fixes_a_contour_the_shape_lengthened():
    n = 1800
    raw = planned_circle_run(n)
    truth = raw.meta["truth"]
    plain = synchronise(raw, planned_threshold(n)).meta["sync"]
    assert abs(plain["end_exact"] - plain["start_exact"] - n) > 2      # the shape fools the sync
    assert plain["start"] < truth["arc_start_index"]                    # an approach sample is in
    planned = synchronise(raw, planned_threshold(n), expected_samples=n)
    sync = planned.meta["sync"]
    assert abs(sync["end_exact"] - sync["start_exact"] - n) <= 1.0
    assert abs(len(planned) - n) <= 1 and sync["expected_samples"] == n
    assert "planned sample count" in sync["message"]
    trimmed = synchronise(raw, planned_threshold(n), expected_samples=n, trim_deg=1.0)
    rows = source_rows(raw, trimmed)
    assert abs(len(trimmed) - (n - 2 * n / 360)) <= 1                   # 1790 of 1800
    assert rows[0] >= truth["arc_start_index"] and rows[-1] <= truth["arc_end_index"]
    assert np.all(np.diff(rows) == 1)


def test_planned_count_leaves_a_good_contour_alone():
    raw = planned_circle_run(1200, seed=3, gear_order=72.0, gear_deg=0.008)
    plain = synchronise(raw, planned_threshold(1200))
    assert abs(plain.meta["sync"]["end_exact"] - plain.meta["sync"]["start_exact"] - 1200) < 1
    planned = synchronise(raw, planned_threshold(1200), expected_samples=1200)
    assert plain.meta["sync"]["start_exact"] == planned.meta["sync"]["start_exact"]
    np.testing.assert_array_equal(plain.angle_deg, planned.angle_deg)


def test_a_contour_far_shorter_than_planned_raises():
    n = 1800
    raw = planned_circle_run(n)
    stop = raw.meta["truth"]["arc_start_index"] + n // 2          # recording stopped halfway round
    cut = Run.from_columns({c: raw.column(c)[:stop] for c in raw.columns}, **raw.meta)
    synchronise(cut, planned_threshold(n))                         # the half circle alone is found
    with pytest.raises(NoContourError, match=r"spans 9\d\d of the planned 1800 samples.*stops short.*centre the base"):
        synchronise(cut, planned_threshold(n), expected_samples=n)


def test_trim_removes_the_samples_near_the_tangent_points():
    n = 1800
    raw = planned_circle_run(n)
    full = synchronise(raw, planned_threshold(n), expected_samples=n)
    trimmed = synchronise(raw, planned_threshold(n), expected_samples=n, trim_deg=2.0)
    keep = (full.angle_deg >= 2.0) & (full.angle_deg <= 358.0)
    assert len(full) - len(trimmed) == np.count_nonzero(~keep)
    assert abs((len(full) - len(trimmed)) - 2 * 2.0 * n / 360) <= 1    # 20 samples of 0.2 deg
    np.testing.assert_array_equal(trimmed.angle_deg, full.angle_deg[keep])
    np.testing.assert_array_equal(trimmed.radius_mm, full.radius_mm[keep])
    assert trimmed.meta["sync"]["trim_deg"] == 2.0 and trimmed.angle_deg.min() >= 2.0
    cw = synchronise(raw, planned_threshold(n), start_deg=90.0, direction="cw", trim_deg=2.0)
    assert 88.0 >= cw.angle_deg.max() and cw.angle_deg.min() >= 90.0 - 358.0
    for bad in (-1.0, 180.0, float("nan")):
        with pytest.raises(InputError, match="trim_deg"):
            synchronise(raw, planned_threshold(n), trim_deg=bad)
    with pytest.raises(InputError, match="expected_samples"):
        synchronise(raw, planned_threshold(n), expected_samples=0.0)


def _random_masks(rng):
    """Masks with long and short runs, all true, all false, empty and one entry."""
    yield from (np.zeros(0, bool), np.ones(1, bool), np.zeros(1, bool), np.ones(40, bool),
                np.zeros(40, bool))
    for _ in range(100):
        size, p_change = int(rng.integers(1, 80)), rng.choice([0.05, 0.3, 0.7])
        yield (rng.random() < 0.5) ^ (np.cumsum(rng.random(size) < p_change) % 2 == 1)


@pytest.mark.parametrize("chunk", [1, 7, 1 << 16])
def test_interval_holds_match_their_brute_force_definition(monkeypatch, chunk):
    # chunks smaller than the masks put run bounds on every chunk boundary
    monkeypatch.setattr(_runs, "_CHUNK", chunk)
    rng = np.random.default_rng(17)
    for mask in _random_masks(rng):
        n = mask.size
        starts, ends = _runs.true_runs(mask)
        for bounds, value in ((starts, ends), True), (_runs.false_runs(starts, ends, n), False):
            truth = [(i, i + len(g)) for i, g in _grouped(mask) if g[0] == value]
            assert list(zip(bounds[0].tolist(), bounds[1].tolist())) == truth
        for hold in (1, 2, 6, 50):
            for holds, want in ((_runs.Holds(starts, ends, hold), mask),
                                (_runs.Holds(*_runs.false_runs(starts, ends, n), hold), ~mask)):
                at = [j for j in range(n - hold + 1) if want[j:j + hold].all()]
                for p in range(-1, n + 2):
                    assert holds.first(p) == next((j for j in at if j >= p), None), (mask, hold, p)
                    assert holds.last(p) == next((j for j in at[::-1] if j + hold <= p), None)
        for lo in range(0, n + 1, max(n // 7, 1)):
            for hi in (lo, min((lo + n) // 2 + 1, n), n):
                falses = [i for i in range(lo, hi) if not mask[i]]
                assert _runs.first_false(mask, lo, hi) == (falses[0] if falses else None)
                assert _runs.last_false(mask, lo, hi) == (falses[-1] if falses else None)


def _grouped(mask):
    """(first index, entries) of each stretch of equal entries."""
    i = 0
    while i < mask.size:
        j = i
        while j < mask.size and mask[j] == mask[i]:
            j += 1
        yield i, mask[i:j]
        i = j
