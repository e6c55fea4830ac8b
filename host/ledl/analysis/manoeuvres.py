"""Manoeuvres from the pilot's event marks and from the control inputs themselves.

A control departs from trim when it moves more than `threshold` from its trim value (a
running median over `trim_window_s`): max(a physical floor, 6 x the control's typical
activity in trimmed flight). Departures of all controls that overlap (or lie within
`merge_s`) make one candidate; its shape names it:

    sweep        six or more alternating lobes whose half-periods shrink (f rising)
    doublet      two or more alternating lobes of like size and length (an aileron
                 "doublet" of four cycles is one); rudder and aileron together: dutch_roll
    steady_turn  rudder or aileron held to one side for >= 10 s
    step         one lobe held near its peak (a plateau) for >= 1 s
    mark         a pilot mark with no recognised input after it

Anything else (the pilot's own corrections in trimmed flight, the recovery after a
manoeuvre) is not a manoeuvre. A manoeuvre starts at the pilot's mark when one lies
within `mark_window_s` before the input's onset, else at the onset: the input's
threshold crossing walked back to where the control left its held value.
"""
import dataclasses

import numpy as np

CONTROLS = ("elevator", "rudder", "aileron")
AXIS_NAMES = {"x": "roll", "y": "pitch", "z": "yaw"}
ACCEL_NAMES = {"x": "longitudinal", "y": "lateral", "z": "normal"}
AXIS_ORDER = ("roll", "pitch", "yaw", "longitudinal", "lateral", "normal")
DEGREE_FLOOR = 0.5        # degrees: smaller departures are never a manoeuvre input
COUNT_FLOOR = 41          # counts (1 % of the 12-bit range) when a control is uncalibrated
ACTIVITY_FACTOR = 6.0
MIN_CLARITY = 2.5         # a manoeuvre's input peaks at >= this many thresholds
SHARP_S = 0.5             # s: a doublet's or step's input reaches its amplitude this fast


@dataclasses.dataclass
class Manoeuvre:
    start: float                  # s, flight time axis
    end: float                    # s
    type: str                     # rudder_doublet, elevator_sweep, steady_turn, step, mark ...
    inputs: tuple = ()            # control channels that moved
    axes: tuple = ()              # body axes excited: roll, pitch, yaw
    mark: float = None            # the pilot mark it starts at, if any
    amplitude: dict = dataclasses.field(default_factory=dict)  # control -> peak departure
    clarity: float = 0.0          # the input's peak in detection thresholds
    verdict: str = ""             # filled in by quality.judge
    reasons: tuple = ()

    @property
    def duration(self):
        return self.end - self.start


@dataclasses.dataclass
class Departure:
    control: str
    i0: int                       # first sample past the low threshold
    i1: int                       # one past the last
    lobes: list                   # (sign, i0, i1, peak) runs of one sign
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
            parts.append(Departure(self.control, a, b, lobes, onset, peak, self.threshold,
                                   seg, self.x, self.tol, self.d, self.low))
        return parts

    def onset_of(self, lobe, rate_hz):
        """Onset of one lobe: its threshold crossing walked back to the held value."""
        s, a, b, _ = lobe
        seg = np.abs(np.nan_to_num(self.values[a - self.i0:b - self.i0]))
        first = a + int(np.argmax(seg > self.threshold)) if (seg > self.threshold).any() else a
        return max(self.i0, _onset(self.x, first, s, self.tol, int(3 * rate_hz)))


def running_median(x, n):
    """Median over a centred window of n samples (NaN ignored), by blocks: cheap and
    smooth enough for a trim that drifts over tens of seconds."""
    if len(x) == 0:
        return x.copy()
    block = max(1, n // 4)
    centres, meds = [], []
    for k in range(0, len(x), block):
        lo, hi = max(0, k + block // 2 - n // 2), min(len(x), k + block // 2 + n // 2)
        seg = x[lo:hi]
        seg = seg[np.isfinite(seg)]
        if seg.size:
            centres.append(min(len(x) - 1, k + block // 2))
            meds.append(np.median(seg))
    if not meds:
        return np.zeros_like(x)
    return np.interp(np.arange(len(x)), centres, meds)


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
            lobes[-1] = (s, la, i0 + b, max(lp, peak))
        else:
            lobes.append((s, i0 + a, i0 + b, peak))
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
    """The control's trim: a running median, again with the departures left out."""
    n = int(trim_window_s * rate_hz)
    trim = running_median(x, n)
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
        out.append(Departure(control, a, b, lobes, onset, peak, thr, d[a:b], x, tol, d,
                             low))
    return out


def _shape(dep, rate_hz):
    """'sweep', 'doublet', 'hold' (long one-sided), 'step', or None."""
    lobes = dep.lobes
    if not lobes:
        return None, (dep.i0, dep.i1)
    area = [float(np.sum(np.abs(dep.values[a - dep.i0:b - dep.i0]))) for _, a, b, _ in lobes]
    big = int(np.argmax(area))
    s, a, b, peak = lobes[big]
    held = np.abs(np.nan_to_num(dep.values[a - dep.i0:b - dep.i0]))
    if (b - a) >= 10 * rate_hz and area[big] >= 0.7 * sum(area) and \
            np.median(held) >= 2 * dep.threshold and \
            np.mean(np.abs(held - np.median(held)) <= 0.5 * np.median(held)) >= 0.7:
        return "hold", (dep.onset_of(lobes[big], rate_hz), b)
    # a pilot's doublet or step moves the control its whole amplitude within half a
    # second; the pilot's own corrections in trimmed flight are slower
    rates = np.abs(np.diff(np.nan_to_num(dep.values))) * rate_hz
    sharp = rates.size > 0 and rates.max() >= dep.peak / SHARP_S
    if len(lobes) >= 2:
        peaks = np.array([lp for *_, lp in lobes])
        main = np.flatnonzero(peaks >= 0.4 * peaks.max())
        span = (dep.onset_of(lobes[main[0]], rate_hz), lobes[main[-1]][2])
        peaks = peaks[main]
        lengths = np.array([lobes[k][2] - lobes[k][1] for k in main], float)
        if len(peaks) >= 6:
            k = max(2, len(lengths) // 4)
            if np.median(lengths[:k]) >= 2.0 * np.median(lengths[-k:]):
                return "sweep", span
        if len(peaks) >= 2 and peaks.max() <= 2 * peaks.min() and sharp and \
                peaks.min() >= 2 * dep.threshold and lengths.max() <= 3.5 * max(lengths.min(), 1):
            return "doublet", span
    if len(lobes) == 1 or area[big] >= 0.9 * sum(area):
        if (b - a) >= rate_hz and sharp and peak >= 2 * dep.threshold and \
                np.mean(held >= 0.7 * peak) >= 0.7:
            return "step", (dep.onset_of(lobes[big], rate_hz), b)
    return None, (dep.i0, dep.i1)


def _name(shapes):
    """Manoeuvre type from {control: shape} of the controls that moved together."""
    kinds = set(shapes.values())
    if "sweep" in kinds:
        return next(f"{c}_sweep" for c, k in shapes.items() if k == "sweep")
    if shapes.get("rudder") == "doublet" and shapes.get("aileron") == "doublet":
        return "dutch_roll"
    if "hold" in kinds:
        held = [c for c, k in shapes.items() if k == "hold"]
        return "steady_turn" if set(held) & {"rudder", "aileron"} else "step"
    if "doublet" in kinds:
        return next(f"{c}_doublet" for c, k in shapes.items() if k == "doublet")
    return "step"


def _sensor_kind(name):
    return AXIS_NAMES if name.startswith("gyro") else \
        ACCEL_NAMES if name.startswith("accel") else None


def _axes_excited(time, channels, axes, i0, i1, rate_hz):
    """Body axes whose gyro or accelerometer moves at least twice as much during the
    manoeuvre as in the 5 s before it."""
    lead = max(0, i0 - int(5 * rate_hz))
    found = []
    for name, axis in axes.items():
        kind = _sensor_kind(name)
        if kind is None or axis not in kind or name not in channels:
            continue
        x = channels[name]
        during, before = x[i0:i1], x[lead:i0]
        if np.isfinite(during).sum() < 2:
            continue
        quiet = np.nanstd(before) if np.isfinite(before).sum() > 2 else 0.0
        if np.nanstd(during) > 2 * max(quiet, noise_level(x)):
            found.append(kind[axis])
    return tuple(sorted(set(found), key=AXIS_ORDER.index))


def find_manoeuvres(time, channels, units=None, marks=(), axes=None, rate_hz=None,
                    controls=CONTROLS, mark_window_s=(3.0, 1.0), mark_length_s=10.0):
    """The manoeuvres of a flight, in time order.

    time: s; channels: name -> array (controls and, for the axes excited, gyros);
    units: name -> unit string; marks: pilot-mark times (s); axes: name -> body axis.
    mark_window_s: (before, after) the onset within which a mark is the start.
    """
    time = np.asarray(time, float)
    units, axes = units or {}, axes or {}
    if rate_hz is None:
        rate_hz = 1.0 / np.median(np.diff(time)) if len(time) > 1 else 20.0
    deps = []
    for c in controls:
        if c in channels and np.isfinite(channels[c]).sum() > 10:
            x = _bridge(np.asarray(channels[c], float))
            for dep in departures(time, x, c, units.get(c, "count"), rate_hz):
                deps += _split_at_marks(dep, np.searchsorted(time, marks))
    shaped = []
    for dep in deps:
        shape, span = _shape(dep, rate_hz)
        if shape == "hold" and dep.control != "elevator" and \
                not _yaw_rate_held(channels, axes, span[0], span[1], rate_hz):
            continue  # a correction held for a while, not a turn
        if shape:
            shaped.append((dep, shape, span))
    found = []
    for group in _groups(shaped, rate_hz, np.searchsorted(time, marks)):
        shapes = {dep.control: shape for dep, shape, _ in group}
        i0 = min(span[0] for *_, span in group)
        i1 = max(span[1] for *_, span in group)
        amp = {dep.control: dep.peak for dep, *_ in group}
        clarity = max(dep.peak / dep.threshold for dep, *_ in group)
        if clarity < MIN_CLARITY:
            continue
        found.append(Manoeuvre(float(time[i0]), float(time[min(i1, len(time) - 1)]),
                               _name(shapes), tuple(c for c in controls if c in shapes),
                               _axes_excited(time, channels, axes, i0, i1, rate_hz),
                               amplitude=amp, clarity=float(clarity)))
    found = _with_marks(found, np.asarray(marks, float), time, channels, axes, rate_hz,
                        mark_window_s, mark_length_s)
    if len(marks):
        # the pilot marks what is flown: an input with no mark must be twice as clear
        found = [m for m in found if m.mark is not None or m.clarity >= 2 * MIN_CLARITY]
    return found


def _yaw_rate_held(channels, axes, i0, i1, rate_hz):
    """A turn holds a yaw rate: the z gyro's mean during the hold is >= 10x its
    trimmed-flight activity (True when there is no z gyro to ask)."""
    gyros = [n for n, a in axes.items() if a == "z" and n.startswith("gyro") and n in channels]
    if not gyros:
        return True
    r = np.asarray(channels[gyros[0]], float)
    base = running_median(r, int(120 * rate_hz))
    held = np.nanmean((r - base)[i0:i1]) if i1 > i0 else 0.0
    quiet = typical_activity(r - base, rate_hz)
    return abs(held) >= 10 * max(quiet, noise_level(r))


def _bridge(x):
    """Missing frames joined by straight lines, so a gap does not cut an input's lobe
    (quality.py judges the gap itself)."""
    ok = np.isfinite(x)
    if ok.all() or not ok.any():
        return x
    idx = np.arange(len(x))
    return np.interp(idx, idx[ok], x[ok])


def _split_at_marks(dep, mark_idx):
    """A departure that runs across a pilot mark is two manoeuvres (a sweep flown
    before the recovery from a turn has settled)."""
    parts = [dep]
    for k in mark_idx:
        last = parts[-1]
        if last.i0 + 2 < k < last.i1:
            parts = parts[:-1] + last.split(int(k))
    return parts


def _groups(shaped, rate_hz, mark_idx=(), gap_s=1.0):
    """Classified departures of the controls that move together (overlapping, or within
    gap_s) as one manoeuvre; a control moving again, or a pilot mark between, starts
    the next."""
    groups = []
    for item in sorted(shaped, key=lambda it: it[2][0]):
        dep, _, (a, b) = item
        if groups:
            g = groups[-1]
            g0, g1 = min(it[2][0] for it in g), max(it[2][1] for it in g)
            marked = any(g0 < k <= a for k in mark_idx)
            if a <= g1 + gap_s * rate_hz and not marked and \
                    dep.control not in {it[0].control for it in g}:
                g.append(item)
                continue
        groups.append([item])
    return groups


def _with_marks(found, marks, time, channels, axes, rate_hz, window, length):
    used = set()
    for m in found:
        near = [t for t in marks if m.start - window[0] <= t <= m.start + window[1]]
        if near:
            t = min(near, key=lambda t: abs(t - m.start))
            used.add(float(t))
            m.mark, m.start = float(t), float(t)
    out = list(found)
    for k, t in enumerate(marks):
        if float(t) in used:
            continue
        later = [n for n in marks if n > t] + [m.start for m in found if m.start > t]
        end = min([t + length, *later, time[-1] if len(time) else t])
        i0, i1 = np.searchsorted(time, [t, end])
        out.append(Manoeuvre(float(t), float(end), "mark", (),
                             _axes_excited(time, channels, axes, i0, i1, rate_hz),
                             mark=float(t)))
    return sorted(out, key=lambda m: m.start)
