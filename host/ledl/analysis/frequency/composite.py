"""Composite frequency responses from several window lengths (CIFER's method, Tischler &
Remple, *Aircraft and Rotorcraft System Identification*, ch. 7), on arrays.

Per window length T: overlapped Tukey-tapered segments, their spectra on a log-spaced
frequency grid (a direct DFT at those frequencies: the chirp-z transform's result without
its equal spacing), averaged into Gxx, Gyy, Gxy. Per frequency and window:

    H = Gxy / Gxx,   coherence g2 = |Gxy|^2 / (Gxx Gyy),
    random error  e = sqrt(1 - g2) / (sqrt(g2) sqrt(2 n_d))      (Bendat & Piersol 9.52)

n_d is the number of independent averages that carry input at that frequency: a sweep
passes each frequency in only a few segments, so n_d is the participation number of the
segments' input power, (sum P)^2 / sum P^2, times the overlap's efficiency (Welch). A
window serves the frequencies with at least two periods in it and n_d >= 2 (one segment
gives coherence 1 whatever the noise). The composite averages the windows' spectra
weighted by 1 / e^2 of each, where their coherence is usable (CIFER's composite weights
the windows by their random error).
"""
import functools

import numpy as np

from .settings import RESPONSE


def frequency_grid(s=RESPONSE):
    return np.geomspace(s.f_min_hz, s.f_max_hz, s.n_freq)


def _segments(n_total, n_win, overlap):
    step = max(1, int(round(n_win * (1.0 - overlap))))
    starts = list(range(0, n_total - n_win + 1, step))
    if starts and starts[-1] != n_total - n_win:
        starts.append(n_total - n_win)           # the record's end is not left out
    return np.array(starts, int)


def _overlap_efficiency(w, starts):
    """Equivalent independent segments per segment, for overlapped windows w (Welch
    1967: variance of the average of correlated periodograms)."""
    k = len(starts)
    if k < 2:
        return 1.0
    n, e2 = len(w), float(np.sum(w ** 2))
    total = 0.0
    for j in range(1, k):
        lag = starts[j] - starts[0]
        if lag >= n:
            break
        rho = float(np.sum(w[:n - lag] * w[lag:])) / e2
        total += (1.0 - j / k) * rho ** 2
    return 1.0 / (1.0 + 2.0 * total)


def _detrend(seg):
    """Each row less its least-squares line: a drift (the spiral mode, a trim change)
    leaks into every bin through the window's sidelobes, and the steep fall of a response
    (yaw rate: -25 dB by 2 Hz) puts the bins above 1.5 Hz within reach of it."""
    n = seg.shape[1]
    t = np.arange(n) - (n - 1) / 2.0
    slope = seg @ t / float(t @ t)
    return seg - seg.mean(axis=1, keepdims=True) - slope[:, None] * t


def tukey(n, alpha):
    """scipy.signal.windows.tukey(n, alpha) (symmetric), written out: importing
    scipy.signal costs ~2 s, most of a debrief page's sweeps."""
    if n < 2 or alpha <= 0:
        return np.ones(n)
    alpha = min(alpha, 1.0)
    k = np.arange(n)
    width = int(np.floor(alpha * (n - 1) / 2.0))
    w = np.ones(n)
    lo, hi = k[:width + 1], k[n - width - 1:]
    w[:width + 1] = 0.5 * (1 + np.cos(np.pi * (-1 + 2.0 * lo / alpha / (n - 1))))
    w[n - width - 1:] = 0.5 * (1 + np.cos(np.pi * (-2.0 / alpha + 1
                                                   + 2.0 * hi / alpha / (n - 1))))
    return w


@functools.lru_cache(maxsize=8)
def _kernel(n, rate_hz, taper, freq_bytes):
    """The tapered DFT at `freq` of an n-sample window: the same for every response of a
    sweep (a sweep's outputs share its frequencies and windows), so made once."""
    freq = np.frombuffer(freq_bytes)
    kernel = np.exp(-2j * np.pi * np.outer(freq, np.arange(n) / rate_hz)) * tukey(n, taper)
    kernel.flags.writeable = False
    return kernel


def window_spectra(x, y, rate_hz, freq, length_s, s=RESPONSE):
    """Averaged spectra of one window length: (Gxx, Gyy, Gxy, n_d, f_lowest), each
    per frequency; None when the record is shorter than the window."""
    n = int(round(length_s * rate_hz))
    if n > len(x) or n < 8:
        return None
    starts = _segments(len(x), n, s.overlap)
    w = tukey(n, s.taper)
    kernel = _kernel(n, float(rate_hz), float(s.taper), np.asarray(freq, float).tobytes())
    idx = starts[:, None] + np.arange(n)
    xs, ys = _detrend(x[idx]), _detrend(y[idx])
    X, Y = xs @ kernel.T, ys @ kernel.T                  # (segments, freq)
    Pxx = np.abs(X) ** 2
    norm = rate_hz * float(np.sum(w ** 2)) * len(starts) / 2.0   # one-sided PSD units
    Gxx, Gyy = Pxx.sum(0) / norm, (np.abs(Y) ** 2).sum(0) / norm
    Gxy = (np.conj(X) * Y).sum(0) / norm
    n_d = np.full(len(freq), len(starts) * _overlap_efficiency(w, starts))
    return Gxx, Gyy, Gxy, n_d, s.periods_per_window / length_s


def coherence(Gxx, Gyy, Gxy):
    with np.errstate(invalid="ignore", divide="ignore"):
        g2 = np.abs(Gxy) ** 2 / (Gxx * Gyy)
    return np.clip(np.nan_to_num(g2), 0.0, 1.0)


def random_error(g2, n_d):
    """Normalised random error of |H| (Bendat & Piersol): 1 sigma, as a fraction."""
    with np.errstate(invalid="ignore", divide="ignore"):
        e = np.sqrt(1.0 - g2) / (np.sqrt(g2) * np.sqrt(2.0 * np.maximum(n_d, 1e-9)))
    return np.where(g2 > 0, e, np.inf)


def composite(x, y, rate_hz, freq, s=RESPONSE):
    """(H, coherence, random error) per frequency of output y to input x, composited
    over the settings' window lengths. Frequencies no window serves get H NaN,
    coherence 0 and error inf."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    acc = {k: np.zeros(len(freq), complex if k == "xy" else float)
           for k in ("xx", "yy", "xy", "w", "nd")}
    fallback = None
    for length in s.windows_s:
        got = window_spectra(x, y, rate_hz, freq, length, s)
        if got is None:
            continue
        Gxx, Gyy, Gxy, n_d, f_low = got
        g2 = coherence(Gxx, Gyy, Gxy)
        err = random_error(g2, n_d)
        serves = (freq >= f_low) & (n_d >= s.min_averages)
        if fallback is None:
            fallback = (Gxx, Gyy, Gxy, n_d, serves)
        weight = np.where(serves & (g2 >= s.usable_coherence) & np.isfinite(err),
                          1.0 / np.maximum(err, 1e-6) ** 2, 0.0)
        acc["xx"] += weight * Gxx
        acc["yy"] += weight * Gyy
        acc["xy"] += weight * Gxy
        acc["nd"] += weight * n_d
        acc["w"] += weight
    if fallback is None:
        raise ValueError("record shorter than every window")
    used = acc["w"] > 0
    # where no window is usable, show the longest window's (unusable) estimate
    Gxx0, Gyy0, Gxy0, nd0, serves0 = fallback
    W = np.where(used, acc["w"], 1.0)
    Gxx = np.where(used, acc["xx"] / W, Gxx0)
    Gyy = np.where(used, acc["yy"] / W, Gyy0)
    Gxy = np.where(used, acc["xy"] / W, Gxy0)
    n_d = np.where(used, acc["nd"] / W, nd0)
    g2 = coherence(Gxx, Gyy, Gxy)
    with np.errstate(invalid="ignore", divide="ignore"):
        H = np.where(Gxx > 0, Gxy / Gxx, np.nan)
    served = used | serves0
    H = np.where(served, H, np.nan)
    g2 = np.where(served, g2, 0.0)
    return H, g2, np.where(served, random_error(g2, n_d), np.inf)
