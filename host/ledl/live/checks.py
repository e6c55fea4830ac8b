"""Data-quality checks on live frames: pure functions over numpy arrays.

The vocabulary is QARTOD's (U.S. IOOS, "Manual for Real-Time Quality Control"): each
test gives a flag GOOD (1), NOT_EVALUATED (2), SUSPECT (3) or FAIL (4), and a channel's
flag is the worst of its tests. Inputs are 20 Hz frames of one channel in ADC counts
(as recorded: 12-bit, after the logger's 5 Hz filter), `fs` frames a second. Thresholds
are arguments with defaults that suit the logger's sensors at rest; docs/HOST.md lists
them. Nothing here reads a port or a clock.
"""
from dataclasses import dataclass

import numpy as np

from ..formats import ADC_MAX
from ..vocab import Flag


@dataclass
class Result:
    test: str
    flag: Flag
    value: float  # what was measured (units in `text`)
    text: str


def worst(results):
    """The worst flag of `results` (NOT_EVALUATED only when nothing was evaluated)."""
    flags = [r.flag for r in results if r.flag != Flag.NOT_EVALUATED]
    return max(flags) if flags else Flag.NOT_EVALUATED


def _as_float(x):
    return np.asarray(x, dtype=float)


def _consecutive(index, n):
    """Mask of the n-2 triples (i-1, i, i+1) whose frames are neighbours (no frame lost
    between them on the way), or all True without an index."""
    if index is None:
        return np.ones(max(n - 2, 0), bool)
    d = np.diff(np.asarray(index))
    step = np.min(d[d > 0]) if np.any(d > 0) else 1
    return (d[:-1] == step) & (d[1:] == step)


def robust_noise(x, index=None):
    """Noise rms estimated from second differences, robust to smooth motion (a control
    being moved, a slow drift): the rms of the second differences within 4 robust
    sigmas (1.4826 MAD, at least 2 counts) of their median, over sqrt(6). (MAD alone
    would be quantised to whole counts on 12-bit data.)"""
    x = _as_float(x)
    if len(x) < 5:
        return float("nan")
    d2 = np.diff(x, 2)[_consecutive(index, len(x))]
    if len(d2) < 3:
        return float("nan")
    centre = np.median(d2)
    spread = max(1.4826 * np.median(np.abs(d2 - centre)), 2.0)
    kept = d2[np.abs(d2 - centre) <= 4 * spread]
    return float(np.sqrt(np.mean((kept - centre) ** 2)) / np.sqrt(6.0))


def longest_flat_run(x, tolerance=0.0):
    """Length in frames of the longest stretch over which x stays within `tolerance`
    of the stretch's first value."""
    x = _as_float(x)
    if not len(x):
        return 0
    if tolerance == 0:
        change = np.flatnonzero(np.diff(x) != 0)
        edges = np.concatenate(([-1], change, [len(x) - 1]))
        return int(np.max(np.diff(edges)))
    best, start = 1, 0
    for i in range(1, len(x)):
        if abs(x[i] - x[start]) > tolerance:
            start = i
        best = max(best, i - start + 1)
    return best


def flat_line(x, fs=20.0, suspect_s=2.5, fail_s=4.0, tolerance=0.0):
    """QARTOD flat line: a stuck sensor repeats one value."""
    run = longest_flat_run(x, tolerance) / fs
    flag = Flag.FAIL if run >= fail_s else Flag.SUSPECT if run >= suspect_s else Flag.GOOD
    return Result("flat_line", flag, run, f"longest unchanged stretch {run:.1f} s")


def saturated(x, fs=20.0, margin=2, fail_s=0.25):
    """At a rail of the ADC (0 or 4095, within `margin` counts) for `fail_s` or more."""
    x = _as_float(x)
    at_rail = (x <= margin) | (x >= ADC_MAX - margin)
    if not at_rail.any():
        return Result("saturated", Flag.GOOD, 0.0, "never at a rail")
    runs = np.diff(np.flatnonzero(np.diff(np.concatenate(([0], at_rail.astype(int), [0])))))
    longest = float(runs[::2].max()) / fs
    share = float(at_rail.mean())
    flag = Flag.FAIL if longest >= fail_s else Flag.SUSPECT
    rail = "4095" if np.median(x[at_rail]) > ADC_MAX / 2 else "0"
    return Result("saturated", flag, share, f"at the {rail} rail {100 * share:.0f} % of the "
                  f"time (longest {longest:.2f} s)")


def noise(x, spec=3.0, suspect_factor=0.7, index=None):
    """Noise above what the sensor shows at rest (`spec`, counts rms)."""
    sigma = robust_noise(x, index)
    if not np.isfinite(sigma):
        return Result("noise", Flag.NOT_EVALUATED, sigma, "too few frames")
    flag = Flag.FAIL if sigma > spec else \
        Flag.SUSPECT if sigma > suspect_factor * spec else Flag.GOOD
    return Result("noise", flag, sigma, f"noise {sigma:.2f} counts rms (spec {spec:g})")


def spikes(x, threshold=None, noise_rms=None, factor=12.0, floor=40.0, index=None):
    """QARTOD spike test: |x[i] - (x[i-1] + x[i+1]) / 2| above a threshold (default
    `factor` times the robust noise, at least `floor` counts). SUSPECT for one, FAIL for
    more than one in the window."""
    x = _as_float(x)
    if len(x) < 3:
        return Result("spike", Flag.NOT_EVALUATED, 0.0, "too few frames")
    if threshold is None:
        sigma = robust_noise(x, index) if noise_rms is None else noise_rms
        threshold = max(floor, factor * (sigma if np.isfinite(sigma) else 0.0))
    dev = np.abs(x[1:-1] - (x[:-2] + x[2:]) / 2)
    over = np.flatnonzero((dev > threshold) & _consecutive(index, len(x)))
    # one spike lifts its neighbours' deviation too: count events, not frames
    n = int(len(over) and 1 + np.sum(np.diff(over) > 2))
    flag = Flag.GOOD if n == 0 else Flag.SUSPECT if n == 1 else Flag.FAIL
    return Result("spike", flag, float(n), f"{n} spike(s) above {threshold:.0f} counts")


def drift(x, fs=20.0, suspect=0.5, fail=1.0, index=None):
    """A level that walks away at rest: the slope between the medians of the first and
    last quarter of the window, counts per second (times from `index` if given)."""
    x = _as_float(x)
    n = len(x)
    if n < 4 * fs:
        return Result("drift", Flag.NOT_EVALUATED, 0.0, "window shorter than 4 s")
    q = n // 4
    t = np.arange(n) / fs if index is None else (np.asarray(index) - index[0]) / \
        (np.min(np.diff(index)[np.diff(index) > 0]) * fs) if n > 1 else np.zeros(n)
    slope = (np.median(x[-q:]) - np.median(x[:q])) / (np.median(t[-q:]) - np.median(t[:q]))
    a = abs(slope)
    flag = Flag.FAIL if a > fail else Flag.SUSPECT if a > suspect else Flag.GOOD
    return Result("drift", flag, float(slope), f"drifts {slope:+.2f} counts/s")


def frame_drops(gaps, index, decim=1, suspect_lost=0.05, fail_dropped=0.02):
    """Sampling regularity: frames the logger's sampler dropped (`gaps`, its unwrapped
    counter, per received frame) are SUSPECT, FAIL above `fail_dropped` of the frames;
    frames lost on the way (jumps in `index` beyond the stream's `decim`) only make the
    line SUSPECT when more than `suspect_lost`."""
    gaps = np.asarray(gaps)
    index = np.asarray(index)
    if len(index) < 2:
        return Result("frame_drops", Flag.NOT_EVALUATED, 0.0, "too few frames")
    dropped = int(gaps[-1] - gaps[0])
    expected = int((index[-1] - index[0]) // decim) + 1
    lost = max(0, expected - len(index))
    if dropped:
        frames = int(index[-1] - index[0]) + 1
        flag = Flag.FAIL if dropped > fail_dropped * frames else Flag.SUSPECT
        return Result("frame_drops", flag, float(dropped),
                      f"the logger dropped {dropped} of {frames} frames while sampling")
    share = lost / expected
    flag = Flag.SUSPECT if share > suspect_lost else Flag.GOOD
    return Result("frame_drops", flag, float(dropped),
                  f"no frame dropped by the logger; {lost} of {expected} not received")


def within_tolerance(x, nominal, tolerance, suspect_fraction=0.5, units="counts"):
    """The mean within nominal ± tolerance (e.g. the 2.5 V reference channel); SUSPECT
    beyond `suspect_fraction` of the tolerance."""
    x = _as_float(x)
    if not len(x):
        return Result("tolerance", Flag.NOT_EVALUATED, float("nan"), "no frames")
    mean = float(np.mean(x))
    off = abs(mean - nominal)
    flag = Flag.FAIL if off > tolerance else \
        Flag.SUSPECT if off > suspect_fraction * tolerance else Flag.GOOD
    return Result("tolerance", flag, mean, f"{mean:.4g} {units}, nominal {nominal:.4g} "
                  f"± {tolerance:.3g}")


# --- guided control checks ------------------------------------------------------------
@dataclass
class Movement:
    start: int  # frame (array index) where the channel left its rest level
    end: int  # frame where it was back and still
    rest: float  # the level before
    rest_after: float  # the level after
    low: float
    high: float
    first_sign: int  # +1: the first excursion went up (counts), -1 down

    @property
    def span(self):
        return self.high - self.low


def rolling_range(x, width):
    """max - min over each window of `width` frames (length len(x) - width + 1)."""
    x = _as_float(x)
    if len(x) < width:
        return np.zeros(0)
    win = np.lib.stride_tricks.sliding_window_view(x, width)
    return win.max(axis=1) - win.min(axis=1)


def find_movement(x, min_span, fs=20.0, still_s=0.5, still_tol=None):
    """The first complete movement of a control in `x`: still at a rest level, out to
    both sides by at least 30 % of `min_span` each (holds at the ends allowed), and
    still again near the rest level. None if there is none (yet).

    A still stretch that is not a rest (the window opened with the control held at an
    end, the prompt having come late) is passed over: the search goes on from where the
    control left it, so a whole movement later in `x` is still found."""
    x = _as_float(x)
    width = max(3, int(round(still_s * fs)))
    if len(x) < 3 * width:
        return None
    tol = still_tol if still_tol is not None else max(15.0, 6 * robust_noise(x))
    still = rolling_range(x, width) <= tol  # window i covers x[i : i + width]
    n = len(still)
    level = np.median(np.lib.stride_tricks.sliding_window_view(x, width), axis=1)
    half = min_span / 2
    back_tol = max(0.25 * half, 4 * tol)
    i = 0
    while i < n:
        if not still[i]:
            i += 1
            continue
        rest = level[i]
        out = np.flatnonzero(np.abs(x[i + width:] - rest) > half / 2)
        if not len(out):
            return None  # never left its rest level (yet)
        j = i + width + int(out[0])  # first frame well away from rest
        before = np.flatnonzero(still[:max(0, j - width + 1)])
        i = int(before[-1]) if len(before) else i  # the last still moment before it left
        rest = level[i]
        back = np.flatnonzero(still[j:] & (np.abs(level[j:] - rest) <= back_tol))
        if len(back):
            k = j + int(back[0])
            seg = x[i:k + width]
            hi, lo = float(seg.max()), float(seg.min())
            if hi - rest >= 0.6 * half and rest - lo >= 0.6 * half:
                first = int(np.sign(x[j] - rest))
                return Movement(i + width, k, float(rest), float(level[k]), lo, hi, first)
        # not back (yet), or a one-sided move: the next still stretch after it left
        i = j + 1
    return None  # none complete (yet): wait for more frames


def still_drift(x, fs=20.0, still_s=0.5, still_tol=None, suspect=0.5, fail=1.0,
                index=None):
    """Drift of a channel that is moved now and then (a control): the slope of a line
    through the frames where it is still near its usual level, counts per second."""
    x = _as_float(x)
    width = max(3, int(round(still_s * fs)))
    if len(x) < 4 * fs:
        return Result("drift", Flag.NOT_EVALUATED, 0.0, "window shorter than 4 s")
    sigma = robust_noise(x)
    tol = still_tol if still_tol is not None else max(15.0, 6 * sigma)
    still = rolling_range(x, width) <= tol
    covered = np.zeros(len(x), bool)
    for i in np.flatnonzero(still):
        covered[i:i + width] = True
    centre = np.median(x[covered]) if covered.any() else np.median(x)
    mask = covered & (np.abs(x - centre) <= max(60.0, 10 * sigma))
    t = np.arange(len(x)) / fs if index is None else \
        (np.asarray(index) - index[0]) / (np.min(np.diff(index)[np.diff(index) > 0]) * fs)
    if mask.sum() < 2 * fs or np.ptp(t[mask]) < 3.0:
        return Result("drift", Flag.NOT_EVALUATED, 0.0, "not still long enough")
    slope = float(np.polyfit(t[mask], x[mask], 1)[0])
    a = abs(slope)
    flag = Flag.FAIL if a > fail else Flag.SUSPECT if a > suspect else Flag.GOOD
    return Result("drift", flag, slope, f"drifts {slope:+.2f} counts/s when still")


def control_check(x, others, movement, min_span, expected_sign, other_noise=None,
                  crosstalk_factor=10.0, crosstalk_floor=25.0, centre_tol=None):
    """Verdicts on one guided movement of a control channel.

    x: the control's frames; others: {name: frames} of every other channel over the same
    frames; movement: from find_movement (None: it never moved); expected_sign: the sign
    of the count change for the first command (e.g. "rudder full left": +1).
    """
    out = []
    if movement is None:
        return [Result("moves", Flag.FAIL, 0.0, "did not move through its span")]
    span = movement.span
    out.append(Result("span", Flag.GOOD if span >= min_span else Flag.FAIL, span,
                      f"moved {span:.0f} counts (at least {min_span:.0f} expected)"))
    sign_ok = movement.first_sign == expected_sign
    out.append(Result("sign", Flag.GOOD if sign_ok else Flag.FAIL,
                      float(movement.first_sign),
                      "moved the right way first" if sign_ok else
                      "moved the wrong way first: reversed sensor or linkage?"))
    tol = centre_tol if centre_tol is not None else max(20.0, 0.015 * span)
    off = movement.rest_after - movement.rest
    out.append(Result("centre", Flag.GOOD if abs(off) <= tol else Flag.FAIL, off,
                      f"back to centre within {off:+.0f} counts (tolerance {tol:.0f})"))
    start, end = movement.start, movement.end
    width = max(3, min(10, start))
    moved = []
    for name, y in others.items():
        y = _as_float(y)
        sigma = (other_noise or {}).get(name)
        if sigma is None or not np.isfinite(sigma):
            sigma = robust_noise(y)
        limit = max(crosstalk_floor, crosstalk_factor * (sigma if np.isfinite(sigma) else 0))
        window = y[start:end]
        if len(window) < 2:
            continue
        # against the line from its level just before to just after (a slow drift is
        # not cross-talk: the drift test names it)
        pre = np.median(y[max(0, start - width):start]) if start else window[0]
        post = np.median(y[end:end + width]) if end < len(y) else window[-1]
        base = np.linspace(pre, post, len(window))
        excursion = float(np.max(np.abs(window - base)))
        if excursion > limit:
            moved.append((name, excursion))
    if moved:
        text = ", ".join(f"{n} ({e:.0f} counts)" for n, e in moved)
        out.append(Result("crosstalk", Flag.FAIL, float(len(moved)),
                          f"moved with it: {text}"))
    else:
        out.append(Result("crosstalk", Flag.GOOD, 0.0, "nothing else moved with it"))
    return out
