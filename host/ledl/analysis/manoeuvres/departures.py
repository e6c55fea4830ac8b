"""A control's departures from trim: the signal-processing half of the manoeuvre finder
(manoeuvres.py names and groups them).

Trim is a 2-minute running mode, refined by the median of the samples near it; the
threshold is max(a physical floor, 6 x the control's activity in trimmed flight, 8 x
its noise); a departure is a run beyond a third of the threshold that reaches it, runs
closer than 1.5 s joined; its lobes are the runs of one sign beyond a fifth of its peak.
"""
import dataclasses
import typing
import warnings

import numpy as np

DEGREE_FLOOR = 0.5        # degrees: smaller departures are never a manoeuvre input
COUNT_FLOOR = 41          # counts (1 % of the 12-bit range) when a control is uncalibrated
ACTIVITY_FACTOR = 6.0


class Lobe(typing.NamedTuple):
    """A run of one sign of a departure."""
    sign: int
    i0: int
    i1: int
    peak: float


@dataclasses.dataclass
class Departure:
    control: str
    i0: int                       # first sample past the low threshold
    i1: int                       # one past the last
    lobes: list                   # Lobe: runs of one sign
    onset: int                    # the walked-back start sample
    peak: float                   # largest |departure|, control units
    threshold: float
    values: np.ndarray            # the departure from trim over i0..i1
    x: np.ndarray = None          # the whole control channel (for onsets of later lobes)
    tol: float = 0.0              # per-sample motion that counts as moving (onset walk)
    d: np.ndarray = None          # the whole departure from trim
    low: float = 0.0              # the level lobes are counted from

    def split(self, at):
        """Two departures, before and from sample `at` (a pilot mark: a new manoeuvre)."""
        parts = []
        for a, b, onset in ((self.i0, at, self.onset), (at, self.i1, at)):
            if b - a < 2:
                continue
            seg = self.d[a:b]
            peak = float(np.nanmax(np.abs(seg))) if np.isfinite(seg).any() else 0.0
            if peak <= self.threshold:
                continue
            lobes = _lobes(self.d, a, b, max(self.low, 0.2 * peak))
            parts.append(dataclasses.replace(self, i0=a, i1=b, lobes=lobes, onset=onset,
                                             peak=peak, values=seg))
        return parts

    def onset_of(self, lobe, rate_hz):
        """Onset of one lobe: its threshold crossing walked back to the held value."""
        s, a, b, _ = lobe
        seg = np.abs(np.nan_to_num(self.values[a - self.i0:b - self.i0]))
        first = a + int(np.argmax(seg > self.threshold)) if (seg > self.threshold).any() else a
        return max(self.i0, _onset(self.x, first, s, self.tol, int(3 * rate_hz)))


def _blocks(x, n, stat):
    """stat(window) over windows of n samples centred where they can be (NaN left out),
    one per n/4 samples, interpolated between: cheap and smooth enough for a slowly
    drifting trim."""
    if len(x) == 0:
        return x.copy()
    block = max(1, n // 4)
    centres, values = [], []
    for k in range(0, len(x), block):
        # a full window even at the ends of the flight (shifted inwards, not cut short)
        lo = max(0, min(k + block // 2 - n // 2, len(x) - n))
        hi = min(len(x), lo + n)
        seg = x[lo:hi]
        seg = seg[np.isfinite(seg)]
        if seg.size:
            centres.append(min(len(x) - 1, k + block // 2))
            values.append(stat(seg))
    if not values:
        return np.zeros_like(x)
    return np.interp(np.arange(len(x)), centres, values)


def running_median(x, n):
    return _blocks(x, n, np.median)


def _mode(seg, width):
    """The densest value of seg (histogram of bins `width` wide), refined as the median
    of the samples within two bins of it."""
    lo, hi = seg.min(), seg.max()
    width = max(width, (hi - lo) / 2000, 1e-12)
    counts, edges = np.histogram(seg, bins=max(1, int(np.ceil((hi - lo) / width))))
    k = int(np.argmax(counts))
    centre = (edges[k] + edges[k + 1]) / 2
    near = seg[np.abs(seg - centre) <= 2 * width]
    return float(np.median(near)) if near.size else float(centre)


def running_mode(x, n, width):
    """The densest value over centred windows: where the control sits most of the time.
    Unlike a median it is not pulled by a long hold or a manoeuvre that fills half the
    window, as at either end of a flight where the window is cut short."""
    return _blocks(x, n, lambda seg: _mode(seg, width))


def noise_level(x, window=100):
    """White-noise standard deviation from first differences, robust to motion: the
    20th percentile over windows of their median absolute difference."""
    d = np.diff(x[np.isfinite(x)])
    if d.size < 2:
        return 0.0
    m = d.size // window
    if m < 3:
        return float(1.4826 * np.median(np.abs(d - np.median(d))) / np.sqrt(2))
    w = d[: m * window].reshape(m, window)
    mad = np.median(np.abs(w - np.median(w, axis=1, keepdims=True)), axis=1)
    return float(1.4826 * np.percentile(mad, 20) / np.sqrt(2))


def typical_activity(d, rate_hz, window_s=5.0):
    """Trimmed flight's activity: the median over 5-s windows of the standard deviation,
    leaving out windows livelier than 3x the 20th percentile (manoeuvres; a short flight
    may be mostly manoeuvre)."""
    n = max(2, int(window_s * rate_hz))
    m = len(d) // n
    if m == 0:
        return float(np.nanstd(d)) if len(d) else 0.0
    w = d[: m * n].reshape(m, n)
    with warnings.catch_warnings():  # a window wholly inside a gap is NaN, and left out
        warnings.simplefilter("ignore", RuntimeWarning)
        stds = np.nanstd(w, axis=1)
    stds = stds[np.isfinite(stds)]
    if not stds.size:
        return 0.0
    return float(np.median(stds[stds <= 3 * np.percentile(stds, 20)]))


def threshold_for(d, units, rate_hz):
    floor = DEGREE_FLOOR if units in ("degree", "degrees", "deg") else \
        COUNT_FLOOR if units in ("count", "counts") else 4 * noise_level(d)
    return max(floor, ACTIVITY_FACTOR * typical_activity(d, rate_hz), 8 * noise_level(d))


def _runs(mask):
    """(start, stop) index pairs of the True runs of a bool array."""
    m = np.concatenate([[False], mask, [False]]).astype(np.int8)
    edges = np.flatnonzero(np.diff(m))
    return list(zip(edges[::2], edges[1::2]))


def _lobes(d, i0, i1, low):
    """Runs of one sign beyond the low threshold; runs of the same sign in a row (a
    wiggle back inside the band) are one lobe."""
    seg = np.nan_to_num(d[i0:i1])
    runs = [(1, a, b) for a, b in _runs(seg > low)] + [(-1, a, b) for a, b in _runs(seg < -low)]
    lobes = []
    for s, a, b in sorted(runs, key=lambda r: r[1]):
        peak = float(np.max(np.abs(seg[a:b])))
        if lobes and lobes[-1][0] == s:
            _, la, _, lp = lobes[-1]
            lobes[-1] = Lobe(s, la, i0 + b, max(lp, peak))
        else:
            lobes.append(Lobe(s, i0 + a, i0 + b, peak))
    return lobes


def _onset(x, i, sign, tol, max_back):
    """Walk back from sample i while the control keeps moving towards the input by more
    than tol a sample: where it stops is where the pilot started the input."""
    y = sign * x
    k = i
    while k > max(0, i - max_back) and np.isfinite(y[k - 1]) and y[k] - y[k - 1] > tol:
        k -= 1
    return k


def trim_values(x, rate_hz, trim_window_s=120.0):
    """The control's trim: a running mode, then the running median of what lies within
    a third of the threshold of it (the departures left out)."""
    n = int(trim_window_s * rate_hz)
    finite = x[np.isfinite(x)]
    if finite.size < 2:
        return np.zeros_like(x)
    spread = np.percentile(finite, 99) - np.percentile(finite, 1)
    trim = running_mode(x, n, max(4 * noise_level(x), spread / 200))
    d = x - trim
    thr = threshold_for(d, "", rate_hz)
    quiet = x.copy()
    quiet[np.abs(np.nan_to_num(d)) > thr / 3] = np.nan
    return running_median(quiet, n)


def departures(time, x, control, units, rate_hz, trim_window_s=120.0, merge_s=1.5):
    """Where one control departs from trim: a list of Departure."""
    d = x - trim_values(x, rate_hz, trim_window_s)
    thr = threshold_for(d, units, rate_hz)
    low = thr / 3
    noise = noise_level(x)
    out = []
    runs = [r for r in _runs(np.abs(np.nan_to_num(d)) > low)
            if np.nanmax(np.abs(d[r[0]:r[1]])) > thr]
    merged = []
    for a, b in runs:
        if merged and a - merged[-1][1] <= merge_s * rate_hz:
            merged[-1] = (merged[-1][0], b)
        else:
            merged.append((a, b))
    for a, b in merged:
        first = a + int(np.argmax(np.abs(np.nan_to_num(d[a:b])) > thr))
        sign = 1 if d[first] > 0 else -1
        tol = max(2 * noise, 0.01 * thr)
        onset = _onset(x, first, sign, tol, int(3 * rate_hz))
        peak = float(np.nanmax(np.abs(d[a:b])))
        # lobes at a fifth of the peak: the pilot's own small corrections just before
        # an input are not part of its first lobe
        lobes = _lobes(d, a, b, max(low, 0.2 * peak))
        out.append(Departure(control=control, i0=a, i1=b, lobes=lobes, onset=onset,
                             peak=peak, threshold=thr, values=d[a:b], x=x, tol=tol, d=d,
                             low=low))
    return out


def bridge(x):
    """Missing frames joined by straight lines, so a gap does not cut an input's lobe
    (verdicts.py judges the gap itself)."""
    ok = np.isfinite(x)
    if ok.all() or not ok.any():
        return x
    idx = np.arange(len(x))
    return np.interp(idx, idx[ok], x[ok])
