"""Levenberg–Marquardt on the streamed factor: the minimum scipy's MINPACK finds, damping where
Gauss–Newton overshoots, its stopping rules, and identification across chunks of samples."""

import numpy as np
import pytest
from scipy.optimize import least_squares

from ballbar_lab.identification.identify import identify
from ballbar_lab.identification.lengthmodel import length_jacobian, parse_free
from ballbar_lab.identification.streamed_lm import levenberg_marquardt
from ballbar_lab.model.robot import fanuc_like


def _factor_of(residuals, jacobian):
    return lambda z: np.linalg.qr(np.column_stack([jacobian(z), residuals(z)]), mode="r")


def test_the_minimum_of_a_noisy_exponential_is_minpacks():
    rng = np.random.default_rng(3)
    t = np.linspace(0.0, 4.0, 400)
    y = 3.0 * np.exp(-0.7 * t) + 0.5 + rng.normal(0.0, 0.01, t.size)
    f = lambda z: z[0] * np.exp(-z[1] * t) + z[2] - y                         # noqa: E731
    jac = lambda z: np.column_stack([np.exp(-z[1] * t), -z[0] * t * np.exp(-z[1] * t),  # noqa: E731
                                     np.ones_like(t)])
    fit = levenberg_marquardt(_factor_of(f, jac), [1.0, 1.0, 0.0])
    ref = least_squares(f, [1.0, 1.0, 0.0], jac=jac, method="lm", xtol=1e-12, ftol=1e-12)
    assert fit.status > 0 and fit.nfev < 20
    np.testing.assert_allclose(fit.x, ref.x, rtol=0, atol=1e-8)
    assert fit.cost == pytest.approx(2 * ref.cost, rel=1e-10)   # scipy's cost is half |f|**2


def test_damping_carries_it_down_the_rosenbrock_valley():
    f = lambda z: np.array([10.0 * (z[1] - z[0] ** 2), 1.0 - z[0]])           # noqa: E731
    jac = lambda z: np.array([[-20.0 * z[0], 10.0], [-1.0, 0.0]])             # noqa: E731
    fit = levenberg_marquardt(_factor_of(f, jac), [-1.2, 1.0], max_nfev=500)
    np.testing.assert_allclose(fit.x, [1.0, 1.0], atol=1e-8)
    assert fit.status > 0


def test_the_budget_and_a_given_first_factor():
    f = lambda z: np.array([10.0 * (z[1] - z[0] ** 2), 1.0 - z[0]])           # noqa: E731
    jac = lambda z: np.array([[-20.0 * z[0], 10.0], [-1.0, 0.0]])             # noqa: E731
    factor = _factor_of(f, jac)
    short = levenberg_marquardt(factor, [-1.2, 1.0], max_nfev=3)
    assert short.status == 0 and short.nfev == 3 and "maximum" in short.message
    calls = []
    counted = lambda z: calls.append(1) or factor(z)                           # noqa: E731
    given = levenberg_marquardt(counted, [-1.2, 1.0], max_nfev=500,
                                factor0=factor(np.array([-1.2, 1.0])))
    plain = levenberg_marquardt(factor, [-1.2, 1.0], max_nfev=500)
    np.testing.assert_array_equal(given.x, plain.x)
    assert len(calls) == plain.nfev - 1


def test_identification_over_several_chunks_is_minpacks_fit():
    """150 000 samples: the streamed factor spans three chunks of 65 536 rows."""
    arm = fanuc_like()
    rng = np.random.default_rng(11)
    q = rng.uniform(-25.0, 25.0, (150_000, 6)) + np.array([0.0, 0.0, -90.0, 0.0, -90.0, 0.0])
    ball = np.array([1100.0, -50.0, 500.0])
    free = ["datum_deg.W", "datum_deg.U", "link_length_mm"]
    params = parse_free(arm, free)
    truth = np.array([0.05, -0.08, 0.3])
    length = length_jacobian(arm, q, ball, params, truth)[0] + rng.normal(0.0, 2e-4, q.shape[0])
    fit = identify(arm, q, length, ball, free)

    def residuals(z):
        return length - length_jacobian(arm, q, ball, params, z)[0]

    def jacobian(z):
        return -length_jacobian(arm, q, ball, params, z)[1]
    ref = least_squares(residuals, np.zeros(3), jac=jacobian, method="lm", xtol=1e-12, ftol=1e-12)
    assert fit.success
    np.testing.assert_allclose([fit.values[name] for name in free], ref.x, rtol=0, atol=1e-9)
