"""Pedalling: the periodic signal the pilot-powerplant puts on every channel ("about
2 Hz ... coinciding with a natural structural frequency", seed II), found, reported as
harmonics, and taken out before the modal analysis.

A harmonic is a line, not a resonance: one narrow peak in the spectra of most channels at
once, a multiple of a fundamental in the pedalling band, and (Brincker's test) a
band-passed signal whose distribution is that of a sine (kurtosis near 1.5) rather than
of a random response (3). The cadence wanders by a few per cent, so the line is followed
in time: the fundamental's phase from the strongest channel band-passed around it
(Hilbert), smoothed; then every channel regressed on each harmonic's carrier times a
few powers of the instantaneous cadence, and the fit subtracted. The response to a line
that wanders across a resonance changes in amplitude and phase with where the line is,
as fast as the cadence wanders (0.01-0.05 Hz): a function of the cadence, not of time.
A low-pass of the demodulated amplitude (the removal before, 0.02 Hz) was too slow for
that and left the 4-Hz line 4-14 dB above its neighbourhood on the simulator's cruises
(a wider one notches the modes); the regression leaves 0-4 dB, with 8 numbers a
harmonic and channel, so next to nothing of the modes' random response is taken.
"""
from dataclasses import dataclass

import numpy as np

from .settings import MODAL

LINE_RESOLUTION_HZ = 0.02     # the spectra that find the lines: 50-s segments
LINE_PROMINENCE = 8.0         # a line stands this many times above its neighbourhood
NEIGHBOURHOOD_HZ = 0.4        # ... the median of the spectrum within +-this
TRACK_HALF_BAND_HZ = 0.25     # band-pass around the fundamental for its phase
PHASE_SMOOTH_HZ = 0.2         # the tracked phase low-passed here (the cadence wanders at
#                               0.01-0.05 Hz; faster is the band-pass's noise)
CADENCE_DEGREE = 3            # each harmonic's amplitude: a cubic in the cadence (1 and 5
#                               measured alike on the 4-Hz line's residue)
STRENGTH_SMOOTH_HZ = 0.02     # the fundamental's envelope, low-passed here (50-s scale) ...
STRENGTH_CHANGE = 1.5         # ... its 90th percentile this many times its 10th: the pilot
#                               pedalled harder and softer (1.03-1.05 on the
#                               simulator's cruises, whose pilot pedals evenly) ...
TIME_STEP_S = 30.0            # ... and the amplitudes get a Legendre term per 30 s (a basis
MAX_TIME_TERMS = 40           #     in time takes some of the modes' response: only then)
MAX_HARMONIC = 3              # fundamental, 2nd, 3rd (the crank's kinematics)
SINE_KURTOSIS = 2.2           # below: a sine's band (1.5); a random response's is 3
KURTOSIS_WINDOW_S = 30.0      # a line in part of the record: its windows' kurtosis ...
OFF_SHARE = 0.1               # ... where the rest holds a tenth of the power or less


@dataclass(frozen=True)
class Harmonic:
    number: int                   # 1 the fundamental, 2, 3
    freq_hz: float
    damping: float                # apparent, from the line's half-power width
    channels: tuple               # where the line stands out
    kurtosis: float


def _psd(y, rate_hz):
    from scipy.signal import welch

    n = min(len(y), int(round(rate_hz / LINE_RESOLUTION_HZ)))
    return welch(y, fs=rate_hz, nperseg=n, axis=0, detrend="linear")


def _prominence(f, p, i):
    near = np.abs(f - f[i]) <= NEIGHBOURHOOD_HZ
    return p[i] / max(float(np.median(p[near])), 1e-300)


def _width_damping(f, p, i):
    """Half-power bandwidth damping of the peak at i (interpolated edges), on the
    channel where the line stands strongest (in the sum a weak harmonic sits on the
    modes' bells, and their width is not its own)."""
    half = p[i] / 2.0
    lo = i
    while lo > 0 and p[lo] > half:
        lo -= 1
    hi = i
    while hi < len(p) - 1 and p[hi] > half:
        hi += 1
    return max(float(f[hi] - f[lo]), f[1] - f[0]) / (2.0 * f[i])


def _kurtosis_in_band(y, rate_hz, f0):
    """The band-passed signal's kurtosis around f0: the whole record's, or, when the
    line is there in part of it only (a pilot who stopped pedalling: a sine and silence
    together have a random response's 3), the median over the KURTOSIS_WINDOW_S windows
    where the band is strong, if the others are OFF_SHARE as strong or less."""
    from scipy.signal import butter, sosfiltfilt

    lo, hi = f0 * 0.95, min(f0 * 1.05, 0.45 * rate_hz)
    sos = butter(4, [lo, hi], "bandpass", fs=rate_hz, output="sos")
    x = sosfiltfilt(sos, y)
    x = x - x.mean()
    whole = _kurtosis(x)
    w = int(KURTOSIS_WINDOW_S * rate_hz)
    if whole <= SINE_KURTOSIS or len(x) < 3 * w:
        return whole
    parts = x[:len(x) // w * w].reshape(-1, w)
    power = np.mean(parts ** 2, axis=1)
    strong = power >= 0.5 * power.max()
    if power[~strong].size == 0 or power[~strong].max() > OFF_SHARE * power[strong].min():
        return whole
    return float(np.median([_kurtosis(p) for p in parts[strong]]))


def _kurtosis(x):
    v = np.mean(x ** 2)
    return float(np.mean(x ** 4) / v ** 2) if v > 0 else 3.0


def find(Y, names, rate_hz, s=MODAL):
    """The pedalling harmonics in Y (n, channels), fundamental first; [] when none."""
    f, P = _psd(Y, rate_hz)
    P = P / np.maximum(np.median(P, axis=0), 1e-300)        # channels on one footing
    band = np.flatnonzero((f >= s.pedal_band_hz[0]) & (f <= s.pedal_band_hz[1]))
    if not band.size:
        return []
    total = P.sum(axis=1)
    i0 = int(band[np.argmax(total[band])])
    if _prominence(f, total, i0) < LINE_PROMINENCE:
        return []
    out = []
    for k in range(1, MAX_HARMONIC + 1):
        target = k * f[i0]
        if target > min(s.band_hz[1], 0.45 * rate_hz):
            break
        near = np.flatnonzero(np.abs(f - target) <= s.harmonic_tolerance * target)
        if not near.size:
            continue
        i = int(near[np.argmax(total[near])])
        seen = tuple(n for j, n in enumerate(names) if _prominence(f, P[:, j], i) >=
                     LINE_PROMINENCE)
        if k > 1 and not seen:
            continue
        best = int(np.argmax(P[i]))
        kurt = _kurtosis_in_band(Y[:, best], rate_hz, f[i])
        if kurt > SINE_KURTOSIS:
            if k == 1:
                return []                # a lightly damped mode, not a pilot pedalling
            continue                     # a resonance near the multiple, not a line
        out.append(Harmonic(k, float(f[i]), _width_damping(f, P[:, best], i), seen, kurt))
    return out


def remove(Y, rate_hz, harmonics):
    """Y less its pedalling: per channel, the least-squares fit of every harmonic's
    carrier (the tracked phase times its number) times powers of the instantaneous
    cadence, subtracted; and, when the pedalling's strength changes over the record (a
    pilot who eases off or stops), times slow functions of time as well."""
    if not harmonics:
        return Y
    phase, strength = _tracked_phase(Y, rate_hz, harmonics[0].freq_hz)
    cadence = np.gradient(phase) * rate_hz / (2.0 * np.pi)
    # clipped: where the line fades, the band-passed phase is noise and so its rate
    x = np.clip((cadence - cadence.mean()) / max(float(cadence.std()), 1e-9), -6.0, 6.0)
    basis = [x ** d for d in range(CADENCE_DEGREE + 1)]
    lo, hi = np.percentile(strength, [10, 90])
    if hi > STRENGTH_CHANGE * max(lo, 1e-12 * hi):
        basis += _time_basis(len(Y), rate_hz)
    X = np.column_stack([b * trig(h.number * phase) for h in harmonics for b in basis
                         for trig in (np.cos, np.sin)])
    coef, *_ = np.linalg.lstsq(X, Y, rcond=None)
    return Y - X @ coef


def _time_basis(n, rate_hz):
    """Legendre polynomials over the record, one for every TIME_STEP_S of it."""
    from numpy.polynomial import legendre

    u = np.linspace(-1.0, 1.0, n)
    terms = int(np.clip(np.ceil(n / rate_hz / TIME_STEP_S), 1, MAX_TIME_TERMS))
    return [legendre.Legendre.basis(k)(u) for k in range(1, terms + 1)]


def _tracked_phase(Y, rate_hz, f0):
    """(phase, strength) of the crank per sample: the channel where the fundamental
    stands strongest, band-passed around it; its Hilbert phase (rad) low-passed about
    its trend, and its envelope low-passed at STRENGTH_SMOOTH_HZ."""
    from scipy.signal import butter, hilbert, sosfiltfilt

    band = [f0 - TRACK_HALF_BAND_HZ, f0 + TRACK_HALF_BAND_HZ]
    sos = butter(4, band, "bandpass", fs=rate_hz, output="sos")
    narrow = sosfiltfilt(sos, Y, axis=0)
    ref = narrow[:, int(np.argmax(np.std(narrow, axis=0) / np.std(Y, axis=0)))]
    analytic = hilbert(ref)
    phase = np.unwrap(np.angle(analytic))
    t = np.arange(len(phase)) / rate_hz
    trend = np.polyval(np.polyfit(t, phase, 1), t)
    lp = butter(2, PHASE_SMOOTH_HZ, "lowpass", fs=rate_hz, output="sos")
    slow = butter(2, STRENGTH_SMOOTH_HZ, "lowpass", fs=rate_hz, output="sos")
    return trend + sosfiltfilt(lp, phase - trend), sosfiltfilt(slow, np.abs(analytic))
