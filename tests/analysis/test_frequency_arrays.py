"""The frequency room's algorithms on arrays with known answers (no flight files):
composite responses of a known filter, transfer-function fits of a known transfer
function, SSI-COV on synthetic modes (and pyOMA2 on the same signal), pedalling lines."""
import dataclasses
import json

import numpy as np
import pytest
from scipy.signal import butter, cont2discrete, lfilter

from ledl.analysis.frequency import composite, harmonics, modes, oma, ssi, tffit
from ledl.analysis.frequency.response import FrequencyResponse
from ledl.analysis.frequency.settings import FIT, MODAL, RESPONSE

FS = 20.0
ISSUE_RESPONSE_KEYS = {"input", "output", "units", "frequency_hz", "magnitude_db",
                       "phase_deg", "coherence", "random_error"}


def _second_order(f0, zeta, fs=FS):
    w = 2 * np.pi * f0
    b, a, _ = cont2discrete(([w * w], [1, 2 * zeta * w, w * w]), 1 / fs, method="zoh")
    return b.ravel(), a


def _digital_response(b, a, freq, fs=FS):
    z = np.exp(-2j * np.pi * freq / fs)
    return np.polyval(b[::-1], z) / np.polyval(a[::-1], z)


def test_composite_recovers_a_known_filter_and_its_coherence_falls_with_noise():
    rng = np.random.default_rng(1)
    b, a = _second_order(1.0, 0.3)
    u = rng.standard_normal(int(120 * FS))
    y = lfilter(b, a, u)
    freq = composite.frequency_grid(RESPONSE)
    truth = _digital_response(b, a, freq)
    H, g2, err = composite.composite(u, y, FS, freq, RESPONSE)
    band = (freq >= 0.2) & (freq <= 3.0)
    assert np.all(g2[band] > 0.9)          # the window's bias near the resonance
    assert np.max(np.abs(20 * np.log10(np.abs(H[band] / truth[band])))) < 0.5
    assert np.max(np.abs(np.degrees(np.angle(H[band] / truth[band])))) < 5.0
    noisy = y + rng.standard_normal(len(y)) * np.std(y)
    H2, g2n, err2 = composite.composite(u, noisy, FS, freq, RESPONSE)
    assert np.all((g2n >= 0) & (g2n <= 1))
    assert np.median(g2n[band]) < 0.8 < np.median(g2[band])
    assert np.median(err2[band]) > 3 * np.median(err[band])
    # the error it reports is the size of the error it makes (within a factor two)
    rel = np.abs(H2[band] / truth[band] - 1)
    assert 0.5 < np.median(rel) / np.median(err2[band]) < 2.0


@pytest.mark.parametrize("n", [1, 2, 3, 8, 101, 400])
def test_the_window_is_scipys_tukey(n):
    from scipy.signal.windows import tukey

    for alpha in (0.0, 0.1, 0.5, 1.0, 1.5):
        assert np.allclose(composite.tukey(n, alpha), tukey(n, alpha)), (n, alpha)


def test_random_error_is_bendat_and_piersol():
    g2 = np.array([0.25, 0.64, 0.9])
    e = composite.random_error(g2, np.array([4.0, 4.0, 10.0]))
    expected = np.sqrt(1 - g2) / (np.sqrt(g2) * np.sqrt(2 * np.array([4.0, 4.0, 10.0])))
    assert np.allclose(e, expected)
    assert composite.random_error(np.array([0.0]), np.array([4.0]))[0] == np.inf


def _response(H, freq, g2=0.95):
    return FrequencyResponse("rudder", "yaw rate", "gyro1", "degree", "degree/s", freq, H,
                             np.full(len(freq), g2), np.full(len(freq), 0.02))


def test_tffit_recovers_a_known_transfer_function_with_its_delay():
    freq = composite.frequency_grid(RESPONSE)
    K, z, w, zeta, tau = 2.0, 1.5, 6.0, 0.35, 0.08
    s = 2j * np.pi * freq
    H = K * (s + z) / (s * s + 2 * zeta * w * s + w * w) * np.exp(-s * tau)
    rng = np.random.default_rng(2)
    H = H * (1 + 0.01 * (rng.standard_normal(len(freq)) + 1j * rng.standard_normal(len(freq))))
    fit = tffit.fit(_response(H, freq), 1, 2)
    p = fit.params()
    assert fit.cost < 1.0
    assert p["tau"] == pytest.approx(tau, abs=0.005)
    assert p["wn1"] == pytest.approx(w, rel=0.02)
    assert p["zeta1"] == pytest.approx(zeta, rel=0.05)
    assert p["z1"] == pytest.approx(z, rel=0.05)
    for n, v, c in zip(fit.names, fit.values, fit.cr_bounds):
        assert np.isfinite(c) and c < 0.2 * abs(v) + 0.01, n
    poles = fit.poles()
    assert np.all(poles.real < 0)
    assert np.allclose(sorted(np.abs(poles)), [w, w], rtol=0.02)


def test_tffit_cost_is_the_cifer_cost_and_weights_by_coherence():
    """A 1 dB gain error at 20 frequencies, phase right: J = 20/n sum W_g 1 = 20 W_g."""
    freq = np.geomspace(0.2, 2.5, 20)
    s = 2j * np.pi * freq
    resp = _response(1.0 / (s + 2.0), freq)
    layout = tffit.Layout(0, 0, 1, 0)
    res, _ = tffit._weighted(layout, freq, resp.H, tffit.gamma_weight(resp.coherence), FIT)
    J = np.sum(res(np.array([10 ** (1 / 20), 2.0, 0.0])) ** 2)
    assert J == pytest.approx(20 * tffit.gamma_weight(0.95), rel=1e-6)
    assert tffit.gamma_weight(1.0) == pytest.approx((1.58 * (1 - np.exp(-1))) ** 2)
    assert tffit.gamma_weight(0.5) < tffit.gamma_weight(0.9)


def test_response_json_has_the_issue_keys_and_nulls_where_unserved():
    freq = np.geomspace(0.15, 4, 10)
    H = np.full(10, 1 + 1j)
    H[0] = np.nan
    resp = dataclasses.replace(_response(H, freq), random_error=np.r_[np.inf, np.ones(9)])
    d = resp.to_dict()
    assert ISSUE_RESPONSE_KEYS <= set(d)
    assert d["units"] == "degree/s per degree"
    assert d["magnitude_db"][0] is None and d["random_error"][0] is None
    assert d["magnitude_db"][1] == pytest.approx(20 * np.log10(np.sqrt(2)), abs=1e-3)
    json.dumps(d)


def synthetic(modes, seconds=300.0, channels=6, seed=0, noise=0.05):
    """Outputs of independent white-noise-driven modes with random shapes, plus noise."""
    rng = np.random.default_rng(seed)
    n = int(seconds * FS)
    Y = np.zeros((n, channels))
    for f0, zeta in modes:
        b, a = _second_order(f0, zeta)
        x = lfilter(b, a, rng.standard_normal(n + 2000))[2000:]
        Y += np.outer(x / x.std(), rng.standard_normal(channels))
    Y += noise * Y.std(axis=0) * rng.standard_normal(Y.shape)
    return Y / Y.std(axis=0)


def test_ssi_poles_of_one_mode_are_exact_at_its_order():
    b, a = _second_order(0.7, 0.05)
    rng = np.random.default_rng(3)
    x = lfilter(b, a, rng.standard_normal(40000))
    Y = np.column_stack([x, 0.5 * x + 0.01 * rng.standard_normal(len(x))])
    R = ssi.block_correlations(Y, 40, 600).mean(axis=0)
    P = ssi.poles(ssi.decompose(R, 20, 10), 2, FS)
    assert P.freq_hz[0] == pytest.approx(0.7, rel=0.01)
    assert P.damping[0] == pytest.approx(0.05, rel=0.2)
    assert ssi.mac(P.shapes[0], np.array([1.0, 0.5]))[0, 0] > 0.99


KNOWN = [(0.68, 0.04), (1.3, 0.06), (2.6, 0.03), (3.6, 0.05)]
PYOMA_ORDER = 16         # pyOMA2 read at one order (its "find_min" finds none here)


def test_oma_finds_synthetic_modes_and_pyoma2_agrees(seed=3):
    """Ours within 2 % and 35 % of the known modes, at most one extra; pyOMA2's SSI-cov
    (an independent implementation, read at one order: four times the modes) within 4 %
    and 50 % of the
    truth, and within 4 % of ours in frequency."""
    pyoma = pytest.importorskip("pyoma2")
    import logging
    import warnings

    Y = synthetic(KNOWN, seed=seed)
    found = oma.identify(Y, FS, int(30 * FS), MODAL).modes
    ours = []
    for f0, z0 in KNOWN:
        m = min(found, key=lambda m: abs(m.freq_hz - f0))
        assert m.freq_hz == pytest.approx(f0, rel=0.02)
        assert m.damping == pytest.approx(z0, rel=0.35)
        assert m.freq_bound < 0.05 * f0 and m.damping_bound < m.damping
        ours.append(m)
    assert len(found) <= len(KNOWN) + 1
    from pyoma2.algorithms import SSI
    from pyoma2.setup import SingleSetup

    logging.getLogger("pyoma2").setLevel(logging.ERROR)
    setup = SingleSetup(Y, fs=FS)
    setup.add_algorithms(SSI(name="cov", method="cov", br=MODAL.block_rows, ordmax=80))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        setup.run_by_name("cov")
        setup.mpe("cov", sel_freq=[m.freq_hz for m in ours], order_in=PYOMA_ORDER)
    theirs = setup["cov"].result
    assert pyoma.__name__ == "pyoma2"
    for m, f, z, (f0, z0) in zip(ours, theirs.Fn, theirs.Xi, KNOWN):
        assert f == pytest.approx(m.freq_hz, rel=0.04)
        assert f == pytest.approx(f0, rel=0.04)
        assert z == pytest.approx(z0, rel=0.5)


def test_pedalling_lines_are_found_as_harmonics_and_taken_out():
    rng = np.random.default_rng(5)
    n = int(200 * FS)
    t = np.arange(n) / FS
    phase = 2 * np.pi * 2.0 * (t + 0.3 * np.sin(2 * np.pi * 0.02 * t) / (2 * np.pi * 0.02)
                               * 0.03)
    Y = synthetic([(1.1, 0.05), (2.6, 0.04)], seconds=200, channels=4, seed=6)
    line = np.column_stack([np.sin(phase + k) * 3 + 0.8 * np.sin(2 * phase + 2 * k)
                            for k in range(4)])
    Y = Y + line + 0.05 * rng.standard_normal(Y.shape)
    names = ["a", "b", "c", "d"]
    found = harmonics.find(Y, names, FS, MODAL)
    assert [h.number for h in found] == [1, 2]
    assert found[0].freq_hz == pytest.approx(2.0, abs=0.05)
    assert found[1].freq_hz == pytest.approx(4.0, abs=0.1)
    assert all(h.kurtosis < harmonics.SINE_KURTOSIS for h in found)
    clean = harmonics.remove(Y, FS, found)
    f, before = harmonics._psd(Y, FS)
    _, after = harmonics._psd(clean, FS)
    at2 = np.argmin(np.abs(f - found[0].freq_hz))
    at11 = np.argmin(np.abs(f - 1.1))
    assert np.all(after[at2] < 0.05 * before[at2])          # the line is gone ...
    assert np.allclose(after[at11], before[at11], rtol=0.2)  # ... the mode is not
    assert harmonics.find(synthetic(KNOWN, seconds=120, seed=7), list("abcdef"), FS,
                          MODAL) == []


def test_a_steep_spectrum_is_whitened_and_its_modes_found_where_they_are():
    """spectral_slope reads a spectrum's fall (white 0, a random walk -2); a group under
    a load falling as f^-4 above 0.25 Hz is differenced first (whiten_slope) and both
    its modes come out within 3 % on each of six records, their damping within 40 %
    on most (the simulator's wing gauges are where the difference gains: FREQUENCY.md)."""
    rng = np.random.default_rng(4)
    n = int(300 * FS)
    assert modes.spectral_slope(rng.standard_normal((n, 2)), FS) == pytest.approx(0, abs=0.2)
    walk = np.cumsum(rng.standard_normal((n, 2)), axis=0)
    assert modes.spectral_slope(walk, FS) == pytest.approx(-2, abs=0.3)
    b, a = butter(2, 0.25, fs=FS)
    truth = [(1.3, 0.06), (2.6, 0.04)]
    damped = []
    for seed in range(6):
        rng = np.random.default_rng(seed)
        load = lfilter(b, a, rng.standard_normal(n + 4000))
        Y = np.zeros((n, 2))
        for f0, zeta in truth:
            x = lfilter(*_second_order(f0, zeta), load)[4000:]
            Y += np.outer(x / x.std(), rng.standard_normal(2))
        Y += 0.02 * Y.std(axis=0) * rng.standard_normal(Y.shape)
        assert modes.spectral_slope(Y, FS) < MODAL.whiten_slope
        found = modes.identify_group(Y, FS).modes
        for f0, zeta in truth:
            m = min(found, key=lambda m: abs(m.freq_hz - f0))
            assert m.freq_hz == pytest.approx(f0, rel=0.03), (seed, f0, found)
            damped.append(abs(m.damping / zeta - 1) <= 0.4)
    assert sum(damped) >= 10, damped


def test_pedalling_that_stops_halfway_is_taken_out_where_it_was():
    """A pilot who stops pedalling: the line's strength changes, so the removal's
    amplitudes follow time as well as the cadence (harmonics.STRENGTH_CHANGE)."""
    rng = np.random.default_rng(8)
    n = int(300 * FS)
    t = np.arange(n) / FS
    phase = 2 * np.pi * 2.0 * (t + 0.02 * np.sin(2 * np.pi * 0.03 * t) / (2 * np.pi * 0.03))
    pedalling = (t < 150).astype(float)
    Y = synthetic([(1.1, 0.05), (2.6, 0.04)], seconds=300, channels=4, seed=9)
    line = np.column_stack([pedalling * (3 * np.sin(phase + k) + 0.8 * np.sin(2 * phase))
                            for k in range(4)])
    Y = Y + line + 0.05 * rng.standard_normal(Y.shape)
    found = harmonics.find(Y, list("abcd"), FS, MODAL)
    assert [h.number for h in found] == [1, 2]
    clean = harmonics.remove(Y, FS, found)
    first = slice(0, n // 2)
    f, before = harmonics._psd(Y[first], FS)
    _, after = harmonics._psd(clean[first], FS)
    for h in found:
        at = np.argmin(np.abs(f - h.freq_hz))
        assert np.all(after[at] < 0.05 * before[at]), h      # gone where it was
    _, quiet = harmonics._psd(Y[n // 2:], FS)
    _, quiet_after = harmonics._psd(clean[n // 2:], FS)
    at11 = np.argmin(np.abs(f - 1.1))
    assert np.allclose(quiet_after[at11], quiet[at11], rtol=0.2)     # the mode is kept
    at2 = np.argmin(np.abs(f - found[0].freq_hz))
    assert np.all(quiet_after[at2] < 3 * quiet[at2])        # nothing put where it was not


def test_bode_page_leaves_out_a_response_with_nothing_reliable_and_says_so():
    from types import SimpleNamespace

    from ledl.analysis.frequency.plots import bode_figure
    from ledl.analysis.frequency.sweeps import Sweep

    freq = np.geomspace(0.1, 3.0, 60)
    good = _response(1.0 / (2j * np.pi * freq + 2.0), freq)
    noise = dataclasses.replace(good, output="sideslip", channel="beta",
                                coherence=np.full(60, 0.5))
    sweep = Sweep(6, SimpleNamespace(verdict="estimation"), "rudder", 10.0, 70.0,
                  responses=[good, noise])
    fig = bode_figure(sweep)
    assert len(fig.axes) == 3                       # one column: magnitude, phase, coherence
    assert "not drawn" in fig._suptitle.get_text() and "sideslip" in fig._suptitle.get_text()
    everything_grey = dataclasses.replace(sweep, responses=[noise])
    assert len(bode_figure(everything_grey).axes) == 3       # nothing hidden when all is grey


def test_the_short_lag_pass_finds_a_damped_low_mode():
    """modes.short_lag_pass (docs/FREQUENCY.md "Measured"): with its 28 block rows on two
    channels it finds a 20 %-damped 0.6 Hz mode beside lighter ones, within the issue's
    3 % and 40 %; short_lag_rows=0 turns it off."""
    known = [(0.6, 0.2), (1.2, 0.15), (2.6, 0.05)]
    Y = synthetic(known, seconds=300, channels=2, seed=4)
    assert modes.short_lag_pass(Y, FS, dataclasses.replace(MODAL, short_lag_rows=0)) is None
    found = modes.short_lag_pass(Y, FS, MODAL).modes
    for f0, z0 in known:
        m = min(found, key=lambda m: abs(m.freq_hz - f0))
        assert m.freq_hz == pytest.approx(f0, rel=0.03)
        assert m.damping == pytest.approx(z0, rel=0.4)
    assert len(found) <= len(known) + 1
