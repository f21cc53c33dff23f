"""Tests of ballbar_lab.analysis.fit: circle fits and the minimum-zone circle."""

import itertools
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.linalg import eig
from scipy.optimize import least_squares

from ballbar_lab.errors import FitError, InputError
from ballbar_lab.analysis.fit import METHODS, fit_circle, minimum_zone_circle


def arc_points(rng, n, radius_mm, arc_deg, centre_mm=(0.0, 0.0), noise_mm=0.0, start_deg=0.0):
    """n points at random angles on an arc, with Gaussian noise on both coordinates."""
    t = np.radians(start_deg + rng.uniform(0.0, arc_deg, n))
    p = np.c_[centre_mm[0] + radius_mm * np.cos(t), centre_mm[1] + radius_mm * np.sin(t)]
    return p + rng.normal(0.0, noise_mm, p.shape) if noise_mm else p


# ---------------------------------------------------------------- circle fits

@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("n, arc_deg", [(3, 180.0), (50, 360.0), (40, 220.0),
                                        (100_000, 60.0)])
def test_exact_circle_recovered_by_every_method(method, n, arc_deg):
    rng = np.random.default_rng(1)
    p = arc_points(rng, n, 200.0, arc_deg, centre_mm=(1000.0, -1000.0))
    f = fit_circle(p, method)
    assert np.abs(f.centre_mm - [1000.0, -1000.0]).max() < 1e-9
    assert abs(f.radius_mm - 200.0) < 1e-9
    assert f.residuals_mm.shape == (n,) and f.rms_mm < 1e-9
    assert f.method == method and f.converged


def test_geometric_matches_scipy_least_squares_on_noisy_short_arc():
    rng = np.random.default_rng(2)
    p = arc_points(rng, 2000, 150.0, 60.0, centre_mm=(300.0, 40.0), noise_mm=0.01)
    f = fit_circle(p)

    def res(th):
        return np.hypot(p[:, 0] - th[0], p[:, 1] - th[1]) - th[2]

    ref = least_squares(res, [299.0, 41.0, 149.0], xtol=1e-15, ftol=1e-15, gtol=1e-15).x
    assert np.abs(np.r_[f.centre_mm, f.radius_mm] - ref).max() < 1e-8
    np.testing.assert_allclose(f.residuals_mm, res(ref), atol=1e-8)
    assert f.iterations >= 1 and "converged" in f.message


def algebraic_reference(p, method):
    """Textbook form on raw coordinates: min v'Mv s.t. v'Nv = 1, v = (A, B, C, D), with the
    constraint matrices written with the data means (Chernov, 'Circular and linear regression')."""
    x, y = p[:, 0], p[:, 1]
    z = x * x + y * y
    zz = np.c_[z, x, y, np.ones_like(x)]
    m = zz.T @ zz / len(x)
    xm, ym, zm = x.mean(), y.mean(), z.mean()
    taubin = np.array([[4 * zm, 2 * xm, 2 * ym, 0], [2 * xm, 1, 0, 0], [2 * ym, 0, 1, 0],
                       [0, 0, 0, 0]])
    pratt = np.array([[0, 0, 0, -2], [0, 1, 0, 0], [0, 0, 1, 0], [-2, 0, 0, 0]], dtype=float)
    n = {"taubin": taubin, "pratt": pratt, "hyper": 2 * taubin - pratt}[method]
    eta, vec = eig(m, n)
    eta, vec = eta.real, vec.real
    ok = np.isfinite(eta) & (np.einsum("ij,ik,kj->j", vec, n, vec) > 0)
    a, b, c, d = vec[:, np.flatnonzero(ok)[np.argmin(eta[ok])]]
    return np.array([-b / (2 * a), -c / (2 * a), np.sqrt(b * b + c * c - 4 * a * d) / (2 * abs(a))])


@pytest.mark.parametrize("method", ["taubin", "pratt", "hyper"])
def test_algebraic_fits_match_their_textbook_definition(method):
    rng = np.random.default_rng(9)
    p = arc_points(rng, 200, 10.0, 90.0, centre_mm=(3.0, -2.0), noise_mm=0.5)
    f = fit_circle(p, method)
    ref = algebraic_reference(p, method)
    np.testing.assert_allclose(np.r_[f.centre_mm, f.radius_mm], ref, atol=1e-9)
    # The three differ from each other (and from Kasa) by far more than that on this noisy arc.
    others = [fit_circle(p, m).radius_mm for m in ("kasa", "taubin", "pratt", "hyper")
              if m != method]
    assert min(abs(f.radius_mm - r) for r in others) > 1e-4


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2 ** 32 - 1), method=st.sampled_from(METHODS),
       scale=st.floats(0.1, 1000.0), arc_deg=st.floats(90.0, 360.0),
       shift=st.tuples(st.floats(-1000, 1000), st.floats(-1000, 1000)))
def test_fits_are_translation_and_scale_invariant(seed, method, scale, shift, arc_deg):
    rng = np.random.default_rng(seed)
    p = arc_points(rng, 30, 1.0, arc_deg, noise_mm=0.01)
    a = fit_circle(p, method)
    b = fit_circle(scale * p + np.asarray(shift), method)
    tol = 1e-9 * scale
    assert np.abs(b.centre_mm - (scale * a.centre_mm + shift)).max() < tol
    assert abs(b.radius_mm - scale * a.radius_mm) < tol
    assert np.abs(b.residuals_mm - scale * a.residuals_mm).max() < tol
    assert abs(b.std_radius_mm - scale * a.std_radius_mm) < 1e-6 * b.std_radius_mm


def test_geometric_radius_within_three_standard_errors_on_220_deg_arc():
    rng = np.random.default_rng(3)
    p = arc_points(rng, 3000, 200.0, 220.0, centre_mm=(500.0, 250.0), noise_mm=0.5e-3)
    f = fit_circle(p)
    assert 1e-6 < f.std_radius_mm < 1e-4
    assert abs(f.radius_mm - 200.0) < 3 * f.std_radius_mm
    assert np.all(np.abs(f.centre_mm - [500.0, 250.0]) < 3 * f.std_centre_mm)
    assert f.rms_mm == pytest.approx(0.5e-3, rel=0.05)  # one coordinate's noise projects radially


def test_reported_standard_errors_match_monte_carlo():
    rng = np.random.default_rng(4)
    fits = [fit_circle(arc_points(rng, 200, 200.0, 220.0, noise_mm=0.5e-3)) for _ in range(300)]
    radius = np.array([f.radius_mm for f in fits])
    centre = np.array([f.centre_mm for f in fits])
    # The spread of 300 estimates is known to about 4 %: allow 15 %.
    mean_std = np.mean([f.std_radius_mm for f in fits])
    assert np.std(radius, ddof=1) / mean_std == pytest.approx(1.0, abs=0.15)
    ratio = np.std(centre, axis=0, ddof=1) / np.mean([f.std_centre_mm for f in fits], axis=0)
    np.testing.assert_allclose(ratio, 1.0, atol=0.15)


def test_kasa_bias_on_short_arc_exceeds_geometric():
    rng = np.random.default_rng(5)
    kasa, geo = [], []
    for _ in range(30):
        p = arc_points(rng, 500, 100.0, 30.0, noise_mm=0.2)
        kasa.append(fit_circle(p, "kasa").radius_mm - 100.0)
        geo.append(fit_circle(p).radius_mm - 100.0)
    kasa, geo = np.array(kasa), np.array(geo)
    se = geo.std(ddof=1) / np.sqrt(geo.size)
    assert kasa.mean() < -2.0                      # Kasa shrinks the circle by ~3.7 mm here
    assert abs(geo.mean()) < 3 * se                # the geometric fit shows no bias at this level
    assert abs(kasa.mean()) > 10 * max(abs(geo.mean()), se)


def test_non_convergence_is_reported():
    rng = np.random.default_rng(6)
    f = fit_circle(arc_points(rng, 100, 50.0, 40.0, noise_mm=0.5), max_iter=1)
    assert not f.converged and "not converged" in f.message and f.iterations == 1


def test_three_points_have_no_standard_error_and_repr_is_short():
    f = fit_circle([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0]], "taubin")
    assert np.isinf(f.std_radius_mm) and "N = 3" in f.message
    assert repr(f).startswith("CircleFit(method='taubin', centre_mm=(0.000000, 0.000000)")
    with pytest.raises(ValueError):
        f.residuals_mm[0] = 1.0


@pytest.mark.parametrize("func", [fit_circle, minimum_zone_circle])
@pytest.mark.parametrize("points, error", [
    ([[0.0, 0.0], [1.0, 1.0]], FitError),                        # fewer than 3
    ([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0], [3.0, 3.0]], FitError),  # collinear
    ([[1.0, 2.0]] * 5, FitError),                                # identical
    ([[0.0, 0.0], [1.0, 0.0], [0.0, np.nan]], InputError),
    ([[0.0, 0.0], [1.0, 0.0], [0.0, np.inf]], InputError),
    (np.zeros((5, 3)), InputError),
    (np.zeros(6), InputError),
    ([["a", "b"], ["c", "d"], ["e", "f"]], InputError),
])
def test_degenerate_points_raise(func, points, error):
    with pytest.raises(error):
        func(points)


def test_input_array_is_left_untouched_whatever_its_layout():
    rng = np.random.default_rng(10)
    p = np.asfortranarray(arc_points(rng, 50, 20.0, 180.0, centre_mm=(5.0, 6.0), noise_mm=0.1))
    before = p.copy()
    fit_circle(p)
    minimum_zone_circle(p)
    np.testing.assert_array_equal(p, before)


def test_nearly_collinear_points_raise_and_unknown_method_raises():
    x = np.linspace(0.0, 100.0, 20)
    with pytest.raises(FitError):
        fit_circle(np.c_[x, 1e-3 + 1e-14 * np.sin(x)], "hyper")
    with pytest.raises(InputError, match="method"):
        fit_circle(np.eye(3)[:, :2] + [[0, 0], [0, 0], [1, 1]], "ransac")


# ---------------------------------------------------------------- minimum zone

def brute_force_band(p):
    """Smallest band over every candidate centre fixed by four points: circumcentres of triples
    (3 outer + 1 inner or 1 + 3) and crossings of two disjoint chords' bisectors (2 + 2)."""
    n = len(p)
    rows, rhs = [], []
    for i, j, k in itertools.combinations(range(n), 3):
        rows.append([p[j] - p[i], p[k] - p[i]])
        rhs.append([p[j] @ p[j] - p[i] @ p[i], p[k] @ p[k] - p[i] @ p[i]])
    for (i, j), (k, m) in itertools.combinations(itertools.combinations(range(n), 2), 2):
        if len({i, j, k, m}) == 4:
            rows.append([p[j] - p[i], p[m] - p[k]])
            rhs.append([p[j] @ p[j] - p[i] @ p[i], p[m] @ p[m] - p[k] @ p[k]])
    a, b = 2.0 * np.array(rows), np.array(rhs)
    ok = np.abs(np.linalg.det(a)) > 1e-9
    centres = np.linalg.solve(a[ok], b[ok][..., None])[..., 0]
    r = np.linalg.norm(p[None, :, :] - centres[:, None, :], axis=2)
    return (r.max(axis=1) - r.min(axis=1)).min()


@pytest.mark.parametrize("seed", range(25))
def test_minimum_zone_equals_brute_force_on_small_inputs(seed):
    rng = np.random.default_rng(100 + seed)
    n, radius, arc = rng.integers(5, 10), rng.uniform(100, 1000), rng.uniform(120, 360)
    t = np.radians(rng.uniform(0, arc, n))
    r = radius + rng.normal(0.0, 10 ** rng.uniform(-3, 0), n)  # µm to mm deviations
    p = np.c_[r * np.cos(t), r * np.sin(t)] + rng.uniform(-500, 500, 2)
    z = minimum_zone_circle(p)
    assert abs(z.band_mm - brute_force_band(p)) < 1e-9
    rz = np.linalg.norm(p - z.centre_mm, axis=1)
    assert rz.max() - rz.min() == pytest.approx(z.band_mm, abs=1e-12)
    assert z.outer_radius_mm - z.inner_radius_mm == pytest.approx(z.band_mm, abs=1e-12)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2 ** 32 - 1), n=st.integers(4, 200), arc_deg=st.floats(30.0, 360.0),
       log_dev=st.floats(-4.0, 1.0))
def test_minimum_zone_band_never_exceeds_least_squares_band(seed, n, arc_deg, log_dev):
    rng = np.random.default_rng(seed)
    t = np.radians(rng.uniform(0, arc_deg, n))
    r = 200.0 + rng.normal(0.0, 10 ** log_dev, n)
    p = np.c_[r * np.cos(t), r * np.sin(t)]
    z = minimum_zone_circle(p)
    ls = fit_circle(p).residuals_mm
    assert z.band_mm <= ls.max() - ls.min() + 1e-12
    assert z.ls_band_mm == pytest.approx(ls.max() - ls.min(), abs=1e-9)


def test_minimum_zone_of_a_shape_with_known_zone():
    # r = R + e cos(3 t) about (x0, y0): the MZC is that centre and the band 2 e.
    t = np.radians(np.arange(0.0, 360.0, 0.5))
    r = 400.0 + 0.004 * np.cos(3 * t)
    z = minimum_zone_circle(np.c_[-700 + r * np.cos(t), 900 + r * np.sin(t)])
    assert z.band_mm == pytest.approx(0.008, abs=1e-12)
    assert np.abs(z.centre_mm - [-700.0, 900.0]).max() < 1e-9
    assert "converged" in z.message and z.iterations >= 1
    bumpy = np.c_[r * np.cos(t) + 0.003 * np.cos(2 * t), r * np.sin(t)]
    capped = minimum_zone_circle(bumpy, max_iter=1)
    assert "stopped" in capped.message and capped.band_mm <= capped.ls_band_mm


def test_the_analysis_path_runs_without_loading_scipy():
    # every fit, the minimum zone, analyse_circle and ISO 230-4 in a fresh interpreter
    code = ("import sys, numpy as np\n"
            "from ballbar_lab.analysis.fit import METHODS, fit_circle, minimum_zone_circle\n"
            "from ballbar_lab.analysis.contour import analyse_circle\n"
            "from ballbar_lab.analysis.iso230 import iso230_4\n"
            "th = np.arange(0.0, 360.0, 0.5); r = 150 + 0.002 * np.cos(np.radians(3 * th))\n"
            "pts = np.c_[r * np.cos(np.radians(th)), r * np.sin(np.radians(th))]\n"
            "[fit_circle(pts, m) for m in METHODS]; minimum_zone_circle(pts)\n"
            "analyse_circle(th, r, 150.0); iso230_4(th, r, 150.0)\n"
            "print(sorted(m for m in sys.modules if m.split('.')[0] == 'scipy'))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
