"""Power spectra of the strain-gauge and rate channels, the structural modes of the
seed's Table 4 beside the peaks found in flight.

Welch over the flight's stretches without gaps, averaged weighted by their length, so a
gap never smears a step into the spectrum. Welch and the peak prominences are numpy
versions of scipy.signal's `welch` (Hann, half overlap, density) and `find_peaks`
(`prominence=`), the same numbers (tests/analysis/test_report.py compares them): importing
scipy.signal costs 0.8 s, a third of the debrief pack's time.
"""
import dataclasses

import numpy as np

# Seed Table 4: finite-element estimates of the Light Eagle's natural frequencies (Hz)
TABLE4_MODES = (
    (7, 0.559, "1st symmetric wing bending"),
    (8, 0.677, "tail-boom rotation"),
    (9, 0.879, "1st asymmetric wing bending"),
    (10, 1.134, "1st symmetric wing bending (fore-aft)"),
    (11, 1.183, "1st tail-boom bending (X-Y plane)"),
    (12, 2.267, "1st tail-boom bending (X-Z plane)"),
    (13, 2.336, "2nd symmetric wing bending"),
    (14, 2.603, "2nd asymmetric wing bending"),
    (15, 2.919, "1st wing asymmetric torsion"),
    (16, 4.147, "3rd wing symmetric bending"),
)
STRAINS = ("rwing", "lwing", "tail_up", "tail_side")
SEGMENT_S = 25.6          # 512 samples at 20 Hz: 0.04 Hz resolution
MATCH_TOLERANCE = 0.15    # a peak within 15 % of a predicted mode is "that mode"
PEAK_BAND = (0.3, 5.0)    # Hz: where the structural modes are


@dataclasses.dataclass
class Spectrum:
    channel: str
    freq: np.ndarray      # Hz
    psd: np.ndarray       # units**2/Hz
    units: str
    peaks: list           # Hz, strongest first


def spectrum_channels(fl):
    """Strain gauges and rate gyros of a flight, in table order."""
    strains = [c for c in STRAINS if c in fl.channels]
    rates = [c for c in fl.channels if c.startswith("gyro")]
    return strains + rates


def _stretches(x, n_min):
    ok = np.isfinite(x)
    edges = np.flatnonzero(np.diff(np.concatenate([[0], ok.astype(np.int8), [0]])))
    return [(a, b) for a, b in zip(edges[::2], edges[1::2]) if b - a >= n_min]


def welch_psd(x, rate_hz, segment_s=SEGMENT_S):
    """(freq, psd) of x, NaN gaps skipped; (None, None) when too little data."""
    x = np.asarray(x, float)
    nper = int(segment_s * rate_hz)
    spans = _stretches(x, nper)
    if not spans:
        spans = _stretches(x, max(16, len(x) // 4))
        nper = min((b - a for a, b in spans), default=0)
    if not spans or nper < 16:
        return None, None
    total, weight, freq = 0.0, 0, None
    for a, b in spans:
        freq, p = welch(x[a:b], rate_hz, nper)
        total = total + p * (b - a)
        weight += b - a
    return freq, total / weight


def welch(x, rate_hz, nper):
    """scipy.signal.welch(x, rate_hz, nperseg=nper, detrend="linear") of a 1-d x:
    periodic Hann window, half-overlapping segments, each detrended, one-sided density
    (importing scipy.signal costs ~0.7 s, most of a catalogue update)."""
    step = nper - nper // 2
    segs = np.lib.stride_tricks.sliding_window_view(x, nper)[::step]
    t = np.arange(nper) - (nper - 1) / 2
    segs = segs - segs.mean(axis=1, keepdims=True)
    segs = segs - np.outer(segs @ t / (t @ t), t)
    window = 0.5 - 0.5 * np.cos(2 * np.pi * np.arange(nper) / nper)
    p = np.abs(np.fft.rfft(segs * window, axis=1)) ** 2 / (rate_hz * (window @ window))
    p[:, 1:(nper + 1) // 2] *= 2           # one-sided: all but DC (and Nyquist, even n)
    return np.fft.rfftfreq(nper, 1 / rate_hz), p.mean(axis=0)


def _prominent_peaks(y, minimum):
    """(indices, prominences) of y's local maxima at least `minimum` prominent, as
    scipy.signal.find_peaks(y, prominence=minimum): a flat top counts at its middle."""
    idx, prom = [], []
    i, last = 1, len(y) - 1
    while i < last:
        if y[i - 1] < y[i]:
            ahead = i + 1
            while ahead < last and y[ahead] == y[i]:
                ahead += 1
            if y[ahead] < y[i]:
                peak = (i + ahead - 1) // 2
                p = y[peak] - max(_base(y[peak::-1], y[peak]), _base(y[peak:], y[peak]))
                if p >= minimum:
                    idx.append(peak)
                    prom.append(p)
                i = ahead
        i += 1
    return np.array(idx, int), np.array(prom)


def _base(side, top):
    """Lowest point of `side` (starting at the peak) before it rises above the peak."""
    higher = np.flatnonzero(side > top)
    return side[:higher[0] if len(higher) else len(side)].min()


def find_peaks(freq, psd, band=PEAK_BAND, n=8):
    """Peak frequencies in band, strongest (by prominence in log power) first."""
    sel = (freq >= band[0]) & (freq <= band[1]) & (psd > 0)
    if sel.sum() < 3:
        return []
    f, lp = freq[sel], np.log10(psd[sel])
    idx, prominences = _prominent_peaks(lp, 0.3)
    order = np.argsort(prominences)[::-1][:n]
    return [float(f[i]) for i in idx[order]]


def flight_spectra(fl):
    out = []
    for name in spectrum_channels(fl):
        freq, psd = welch_psd(fl.channels[name], fl.rate_hz)
        if freq is None:
            continue
        out.append(Spectrum(name, freq, psd, fl.units.get(name, "count"), find_peaks(freq, psd)))
    return out


def mode_table(spectra, modes=TABLE4_MODES, tolerance=MATCH_TOLERANCE):
    """Per Table 4 mode: (number, predicted Hz, description, found Hz or None, channels)."""
    rows = []
    for number, f0, desc in modes:
        hits = [(abs(p - f0), p, s.channel) for s in spectra for p in s.peaks
                if abs(p - f0) <= tolerance * f0]
        if hits:
            best = min(hits)[1]
            chans = sorted({c for _, p, c in hits if abs(p - best) <= 0.05 * f0 + 0.02})
            rows.append((number, f0, desc, best, chans))
        else:
            rows.append((number, f0, desc, None, []))
    return rows


def unmatched_peaks(spectra, modes=TABLE4_MODES, tolerance=MATCH_TOLERANCE):
    """Peaks no Table 4 mode explains (pedalling near 2 Hz, say): (Hz, channels)."""
    out = {}
    for s in spectra:
        for p in s.peaks:
            if all(abs(p - f0) > tolerance * f0 for _, f0, _ in modes):
                out.setdefault(round(p, 2), set()).add(s.channel)
    return sorted((f, sorted(c)) for f, c in out.items())
