"""Tests of ballbar_lab.analysis.zone: the minimum-zone step's small linear programme, solved by a
numpy simplex, against scipy's HiGHS on the same programmes."""

import numpy as np
import pytest
from scipy.optimize import linprog

from ballbar_lab.analysis.fit import minimum_zone_circle
from ballbar_lab.analysis.zone import band_lp, simplex_min, zone_step
from ballbar_lab.errors import FitError
from test_fit import brute_force_band

HIGHS = {"primal_feasibility_tolerance": 1e-10, "dual_feasibility_tolerance": 1e-10}


def highs_band(u_out, v_out, r_out, u_in, v_in, r_in, lim):
    """The optimum of the same programme through scipy.optimize.linprog (HiGHS dual simplex)."""
    a_ub = np.vstack([np.c_[-u_out, -v_out, -np.ones_like(u_out), np.zeros_like(u_out)],
                      np.c_[u_in, v_in, np.zeros_like(u_in), np.ones_like(u_in)]])
    res = linprog([0.0, 0.0, 1.0, -1.0], A_ub=a_ub, b_ub=np.r_[-r_out, r_in],
                  bounds=[(-lim, lim), (-lim, lim), (None, None), (None, None)],
                  method="highs-ds", options=HIGHS)
    assert res.status == 0
    # its objective at its step, t_out and t_in exact: HiGHS's t's may break rows by its 1e-10
    return band_at(np.clip(res.x[:2], -lim, lim), u_out, v_out, r_out, u_in, v_in, r_in)


def band_at(s, u_out, v_out, r_out, u_in, v_in, r_in):
    """The linearised band at step s: the programme's objective with t_out, t_in at their best."""
    return (r_out - u_out * s[0] - v_out * s[1]).max() - (r_in - u_in * s[0] - v_in * s[1]).min()


def random_programme(rng, kind):
    """Data of one programme: unit directions and scaled radii of outer and inner candidates."""
    n = int(rng.integers(3, 5)) if kind == "few" else int(rng.integers(6, 40))
    arc = rng.uniform(5.0, 60.0) if kind == "arc" else 360.0
    ang = np.radians(rng.uniform(0.0, arc, n) + rng.uniform(0.0, 360.0))
    if kind == "grid":  # a regular polygon: symmetric, many ties among the multipliers
        ang = 2 * np.pi * np.arange(n) / n
    rs = rng.uniform(0.0, 1.0, n)
    if kind in ("ties", "grid", "few"):
        # several points exactly on the outer and the inner circle: degenerate vertices
        rs[rng.permutation(n)[:max(2, n // 3)]] = 1.0
        rs[rng.permutation(n)[:max(2, n // 3)]] = 0.0
    u, v = np.cos(ang), np.sin(ang)
    if kind == "few":
        out = inn = np.arange(n)       # as zone_step does for 3 or 4 points: every point both ways
    else:
        k = max(3, n // 2)
        out, inn = np.argsort(-rs, kind="stable")[:k], np.argsort(rs, kind="stable")[:k]
    lim = 10 ** rng.uniform(-10, 2)   # trust boxes from a collapsing one to a wide one
    return (u[out], v[out], rs[out], u[inn], v[inn], rs[inn]), lim


@pytest.mark.parametrize("kind", ["circle", "ties", "arc", "few", "grid"])
def test_band_programme_matches_highs_on_random_programmes(kind):
    rng = np.random.default_rng(["circle", "ties", "arc", "few", "grid"].index(kind))
    worst = 0.0
    for _ in range(60):  # 5 kinds x 60 = 300 programmes
        data, lim = random_programme(rng, kind)
        s0 = rng.uniform(-lim, lim, 2) if rng.random() < 0.5 else (0.0, 0.0)  # warm or cold start
        s, t_out, t_in = band_lp(*data, lim, s0)
        assert np.abs(s).max() <= lim * (1 + 1e-12)  # a vertex recomputed from its rows
        # the vertex is feasible: t_out, t_in are the extreme linearised radii at s
        assert t_out - t_in == pytest.approx(band_at(s, *data), abs=1e-12)
        worst = max(worst, abs(band_at(s, *data) - highs_band(*data, lim)))
    assert worst < 1e-12


def test_zone_step_stays_in_its_trust_box_and_lowers_the_linearised_band():
    rng = np.random.default_rng(5)
    for _ in range(100):
        n = int(rng.integers(3, 300))
        t = rng.uniform(0.0, np.radians(rng.uniform(10.0, 360.0)), n)
        rad = 1.0 + rng.normal(0.0, 10 ** rng.uniform(-6, -1), n)
        x, y = rad * np.cos(t), rad * np.sin(t)
        c = rng.normal(0.0, 1e-3, 2)
        r = np.hypot(x - c[0], y - c[1])
        box = (r.max() - r.min()) * 10 ** rng.uniform(-12, 1)
        step = zone_step(x, y, c, r, box)
        assert np.abs(step).max() <= box * (1 + 1e-12)
        u, v = (x - c[0]) / r, (y - c[1]) / r
        lin = r - u * step[0] - v * step[1]
        assert lin.max() - lin.min() <= (r.max() - r.min()) * (1 + 1e-12)


def test_four_repeated_points_far_from_their_zone_centre_converge():
    # The zone centre is ~20 m away: nearly parallel rows and a trust box that collapses to 4e-9
    # of the band. Unscaled, the box rows fell under the pivot tolerance and the step left the box.
    a, b = (-6.49942293521978, -49.90694337135768), (-53.77901846750493, -111.4739904928735)
    c, d = (14.667399892882576, 90.90092882213379), (-32.142040104590336, 29.17890560411749)
    z = minimum_zone_circle(np.array([a, b, c, d, a, a, a, d, b, d, c, a, d, a]))
    assert "converged" in z.message and z.iterations < 100
    assert abs(z.band_mm - brute_force_band(np.array([a, b, c, d]))) < 1e-9


def test_band_programme_on_a_square_is_centred_and_degenerate():
    # outer points at 0, 90, 180, 270 deg, inner ones between: eight rows active at s = 0
    ang = np.radians([0.0, 90.0, 180.0, 270.0])
    s, t_out, t_in = band_lp(np.cos(ang), np.sin(ang), np.ones(4),
                             np.cos(ang + np.pi / 4), np.sin(ang + np.pi / 4), np.zeros(4), 5.0,
                             s0=(3.0, -4.0))
    assert np.abs(s).max() < 1e-14 and t_out - t_in == pytest.approx(1.0, abs=1e-14)


def test_beale_cycling_example_terminates_at_its_optimum():
    # Beale (1955): the textbook simplex rule cycles from the degenerate vertex x = 0.
    c = np.array([-0.75, 20.0, -0.5, 6.0])
    rows = np.array([[0.25, -8.0, -1.0, 9.0], [0.5, -12.0, -0.5, 3.0], [0.0, 0.0, 1.0, 0.0]])
    g = np.vstack([rows, -np.eye(4)])
    h = np.r_[0.0, 0.0, 1.0, np.zeros(4)]
    x, active, pivots = simplex_min(c, g, h, np.zeros(4))
    assert c @ x == pytest.approx(-1.25, abs=1e-14)
    np.testing.assert_allclose(x, [1.0, 0.0, 1.0, 0.0], atol=1e-14)
    assert (g @ x - h).max() < 1e-14 and len(set(active.tolist())) == 4
    # one pivot short of the optimum is reported, not returned as if optimal
    with pytest.raises(FitError, match="no progress"):
        simplex_min(c, g, h, np.zeros(4), max_pivots=pivots - 1)


def test_failures_are_fit_errors_not_loops():
    g = np.array([[-1.0, 0.0], [0.0, -1.0], [1.0, 1.0]])
    with pytest.raises(FitError, match="infeasible"):
        simplex_min([1.0, 1.0], g, [0.0, 0.0, 1.0], [2.0, 2.0])
    with pytest.raises(FitError, match="unbounded"):
        simplex_min([1.0, 1.0], -g[:2], [1.0, 1.0], [0.0, 0.0])   # x <= 1, y <= 1, min x + y
    with pytest.raises(FitError, match="no vertex"):
        simplex_min([1.0, 0.0], [[-1.0, 0.0], [1.0, 0.0]], [0.0, 1.0], [0.5, 0.0])  # y is free
    with pytest.raises(FitError, match="candidate"):
        band_lp([], [], [], [1.0], [0.0], [0.0], 1.0)
