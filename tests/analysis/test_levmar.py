"""The transfer-function fits' Levenberg-Marquardt (frequency/levmar.py) reaches the
minimum scipy.optimize.least_squares reaches, with and without an active bound."""
import numpy as np
import pytest
from scipy.optimize import least_squares

from ledl.analysis.frequency import levmar


def _problem(seed):
    """A damped sinusoid's four parameters from 200 noisy samples."""
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 6.0, 200)
    truth = np.array([1.5, 0.4, 3.0, 0.3])          # amplitude, decay, rad/s, phase

    def model(p):
        return p[0] * np.exp(-p[1] * t) * np.cos(p[2] * t + p[3])

    y = model(truth) + 0.05 * rng.standard_normal(len(t))

    def fun(p):
        return model(p) - y

    def jac(p):
        e, c = np.exp(-p[1] * t), np.cos(p[2] * t + p[3])
        s = np.sin(p[2] * t + p[3])
        return np.column_stack([e * c, -t * p[0] * e * c, -t * p[0] * e * s, -p[0] * e * s])

    return fun, jac, truth


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("decay_max", [np.inf, 0.3])       # 0.3: the bound holds the fit
def test_same_minimum_as_scipy(seed, decay_max):
    fun, jac, truth = _problem(seed)
    lo = np.array([0.0, 0.0, 2.0, -np.pi])
    hi = np.array([10.0, decay_max, 4.0, np.pi])
    x0 = np.array([1.0, 0.2, 2.8, 0.0])
    ours = levmar.minimise(fun, jac, x0, lo, hi)
    ref = least_squares(fun, x0, jac=jac, bounds=(lo, hi), method="trf", x_scale="jac")
    assert np.all(ours.x >= lo) and np.all(ours.x <= hi)
    assert np.sum(ours.fun ** 2) <= np.sum(ref.fun ** 2) * (1 + 1e-6)
    assert np.allclose(ours.x, ref.x, rtol=1e-4, atol=1e-6)
    if decay_max < truth[1]:
        assert ours.x[1] == pytest.approx(decay_max)
    assert ours.nfev < 100
