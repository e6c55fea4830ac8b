"""Manoeuvres from the pilot's event marks and from the control inputs themselves.

Each control's departures from trim (departures.py), split at pilot marks, are named
by their shape:

    sweep        six or more alternating lobes whose half-periods shrink (f rising)
    doublet      two or more sharp, alternating lobes of like size and length (an
                 aileron "doublet" of four cycles is one); rudder and aileron: dutch_roll
    steady_turn  rudder or aileron held at a steady level >= 10 s with the yaw rate held
    step         one sharp lobe held near its peak for >= 1 s (an elevator hold too)
    mark         a pilot mark with no recognised input after it

The controls' named departures that overlap make one manoeuvre (a mark between them, or
the same control moving again, starts the next). Anything else (the pilot's own
corrections in trimmed flight, the recovery after a manoeuvre) is not a manoeuvre, nor
is an input peaking below MIN_CLARITY thresholds (2 x that without a mark when the
flight has marks: the pilot marks what is flown). A manoeuvre starts at the pilot's
mark when one lies within `mark_window_s` of the input's onset, else at the onset: the
threshold crossing walked back to where the control left its held value.
"""
import dataclasses

import numpy as np

from ...vocab import ACCEL_AXIS_NAMES, AXIS_ORDER, CONTROLS, RATE_AXIS_NAMES
from .departures import bridge, departures, noise_level, running_median, typical_activity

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
    verdict: str = ""             # filled in by verdicts.judge
    reasons: tuple = ()

    @property
    def duration(self):
        return self.end - self.start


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
    return RATE_AXIS_NAMES if name.startswith("gyro") else \
        ACCEL_AXIS_NAMES if name.startswith("accel") else None


def _axes_excited(time, channels, axes, i0, i1, rate_hz, noise):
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
        if np.nanstd(during) > 2 * max(quiet, noise[name]):
            found.append(kind[axis])
    return tuple(sorted(set(found), key=AXIS_ORDER.index))


def find_manoeuvres(time, channels=None, units=None, marks=(), axes=None, rate_hz=None,
                    controls=CONTROLS, mark_window_s=(3.0, 1.0), mark_length_s=10.0):
    """The manoeuvres of a flight, in time order.

    time: s; channels: name -> array (controls and, for the axes excited, gyros);
    units: name -> unit string; marks: pilot-mark times (s); axes: name -> body axis.
    mark_window_s: (before, after) the onset within which a mark is the start.
    Found, not judged: table.analyse(flight) finds and judges a whole flight.
    """
    time = np.asarray(time, float)
    units, axes = units or {}, axes or {}
    if rate_hz is None:
        rate_hz = 1.0 / np.median(np.diff(time)) if len(time) > 1 else 20.0
    deps = []
    for c in controls:
        if c in channels and np.isfinite(channels[c]).sum() > 10:
            x = bridge(np.asarray(channels[c], float))
            for dep in departures(time, x, c, units.get(c, "count"), rate_hz):
                deps += _split_at_marks(dep, np.searchsorted(time, marks))
    noise = {n: noise_level(np.asarray(channels[n], float)) for n in axes
             if n in channels and _sensor_kind(n)}  # asked per manoeuvre and sensor
    shaped = []
    for dep in deps:
        shape, span = _shape(dep, rate_hz)
        if shape == "hold" and dep.control != "elevator" and \
                not _yaw_rate_held(channels, axes, span[0], span[1], rate_hz, noise):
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
                               _axes_excited(time, channels, axes, i0, i1, rate_hz, noise),
                               amplitude=amp, clarity=float(clarity)))
    found = _with_marks(found, np.asarray(marks, float), time, channels, axes, rate_hz,
                        mark_window_s, mark_length_s, noise)
    if len(marks):
        # the pilot marks what is flown: an input with no mark must be twice as clear
        found = [m for m in found if m.mark is not None or m.clarity >= 2 * MIN_CLARITY]
    return found


def _yaw_rate_held(channels, axes, i0, i1, rate_hz, noise):
    """A turn holds a yaw rate: the z gyro's mean during the hold is >= 10x its
    trimmed-flight activity (True when there is no z gyro to ask)."""
    gyros = [n for n, a in axes.items() if a == "z" and n.startswith("gyro") and n in channels]
    if not gyros:
        return True
    r = np.asarray(channels[gyros[0]], float)
    base = running_median(r, int(120 * rate_hz))
    held = np.nanmean((r - base)[i0:i1]) if i1 > i0 else 0.0
    quiet = typical_activity(r - base, rate_hz)
    return abs(held) >= 10 * max(quiet, noise[gyros[0]])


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


def _with_marks(found, marks, time, channels, axes, rate_hz, window, length, noise):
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
                             _axes_excited(time, channels, axes, i0, i1, rate_hz, noise),
                             mark=float(t)))
    return sorted(out, key=lambda m: m.start)
