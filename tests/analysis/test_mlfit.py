"""The spectral fit (frequency/mlfit.py, mlpass.py) on arrays with known modes: the
expected Welch estimate is the model exactly, so a long record recovers the modes; a
five-minute one recovers them within their bounds; white noise gives no mode."""
import numpy as np
import pytest
from scipy.signal import lfilter

from ledl.analysis.frequency import mlfit, mlpass
from ledl.analysis.frequency.oma import IdentifiedMode, OmaResult
from ledl.analysis.frequency.settings import MODAL

FS = 20.0
MODES = ((0.68, 0.10), (1.18, 0.20), (2.60, 0.12))      # heavily damped, as a sailplane's
SHAPES = (np.array([1.0, 0.5]), np.array([0.3, 1.0]), np.array([1.0, -0.8]))


def record(seconds, seed, modes=MODES, shapes=SHAPES, noise=0.2):
    """(n, 2): each mode a discrete second-order filter of its own white noise (its
    correlations are exactly mu^tau terms), unit variance, times its shape, plus noise."""
    rng = np.random.default_rng(seed)
    n = int(seconds * FS)
    Y = np.zeros((n, len(shapes[0])))
    for (f, z), shape in zip(modes, shapes):
        w = 2 * np.pi * f
        mu = np.exp((-z * w + 1j * w * np.sqrt(1 - z * z)) / FS)
        x = lfilter([1.0], [1.0, -2 * mu.real, abs(mu) ** 2], rng.standard_normal(n + 2000))
        Y += np.outer(x[2000:] / x[2000:].std(), shape)
    return Y + noise * rng.standard_normal(Y.shape)


def _fit(Y, starts=((0.72, 0.05), (1.10, 0.10), (2.50, 0.08))):
    sp = mlfit.segment_spectra(Y, FS, 30.0)
    data = mlfit.fit_data(sp, (0.4, 5.0))
    f0, z0 = zip(*starts)
    limits = [(f * 0.8, f * 1.25) for f in f0]
    first = mlfit.fit(sp, data, f0, z0, limits, [(0.005, 0.4)] * len(f0))
    weighted = mlfit.model_weights(sp, data, first.model)
    return mlfit.fit(sp, weighted, first.freq_hz, first.damping, limits,
                     [(0.005, 0.4)] * len(f0))


def test_the_model_is_the_expected_welch_estimate():
    """A long record's fit lands on the modes (no leakage bias: the lag window is in the
    model), within 1.5 % and 10 %."""
    res = _fit(record(3000.0, seed=1))
    f, z = np.array(MODES).T
    assert np.all(np.abs(res.freq_hz / f - 1) < 0.015), res.freq_hz
    assert np.all(np.abs(res.damping / z - 1) < 0.1), res.damping
    assert np.all(res.share > 0.1) and res.dof > 100


@pytest.mark.parametrize("seed", [2, 3])
def test_five_minutes_recover_the_modes_within_their_bounds(seed):
    """From starts 4-8 % off, each frequency and damping within 3 of its bounds, and
    the bounds informative (the frequency's under 5 %, the damping's under half)."""
    res = _fit(record(300.0, seed))
    f, z = np.array(MODES).T
    assert np.all(np.abs(res.freq_hz - f) <= 3 * res.freq_bound), (res.freq_hz, res.freq_bound)
    assert np.all(np.abs(res.damping - z) <= 3 * res.damping_bound), (res.damping,
                                                                      res.damping_bound)
    assert np.all(res.freq_bound < 0.05 * f) and np.all(res.damping_bound < 0.5 * z)


def _candidates(starts, nch):
    shape = np.ones(nch, complex) / np.sqrt(nch)
    ms = [IdentifiedMode(f, z, np.nan, np.nan, shape, (), 0.6, 0.05) for f, z in starts]
    return (OmaResult([], [], ms),)


def test_the_pass_reports_what_the_data_hold_and_nothing_from_noise():
    """mlpass on SSI-like starts (rejected clusters 3-5 % off): the modes of the record
    come back with shapes that say which channel sees them; on white noise from the
    same starts, none is reported."""
    starts = ((0.70, 0.12), (1.14, 0.17), (2.70, 0.10))
    got = mlpass.identify(record(300.0, seed=4), FS, _candidates(starts, 2), [], MODAL)
    reported = mlpass.reported(got, MODAL)
    assert len(reported) >= 2
    for m in reported:
        k = int(np.argmin([abs(m.freq_hz - f) for f, _ in MODES]))
        assert abs(m.freq_hz / MODES[k][0] - 1) < 0.05, m
        assert abs(m.damping / MODES[k][1] - 1) < 0.5, m
        truth = SHAPES[k] / np.linalg.norm(SHAPES[k])
        assert abs(np.vdot(truth, m.shape)) ** 2 > 0.8, (m.shape, truth)
    noise = np.random.default_rng(5).standard_normal((int(300 * FS), 2))
    got = mlpass.identify(noise, FS, _candidates(starts, 2), [], MODAL)
    assert mlpass.reported(got, MODAL) == []


def test_bins_near_a_line_are_left_out():
    sp = mlfit.segment_spectra(record(120.0, seed=6), FS, 30.0)
    data = mlfit.fit_data(sp, (0.4, 5.0), excluded=[(1.9, 2.1)])
    f = sp.freq[data.keep]
    assert f.min() >= 0.4 and f.max() <= 5.0 and not np.any((f >= 1.9) & (f <= 2.1))
    assert len(data.y) == 4 * len(f) and np.all(np.isfinite(data.weight))
