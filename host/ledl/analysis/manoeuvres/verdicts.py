"""Is a manoeuvre good enough for estimation? Pure tests over arrays, then a verdict.

The tests follow ioos_qc's QARTOD style: each takes an array and thresholds and returns
per-sample flags or one number; `judge` combines them for one manoeuvre into

    estimation    usable for parameter estimation
    qualitative   usable for a qualitative look only (why is said)
    refly         fly it again tomorrow (why is said)

Thresholds are in the channel's units when it is calibrated (degrees, degree/s, m/s)
and relative to the channel's own noise or range otherwise (docs/REPORT.md).
"""
import dataclasses

import numpy as np

from ...formats import ADC_MAX, ADC_MIN, FILL_VALUE
from ...vocab import ACCEL_AXIS_NAMES, RATE_AXIS_NAMES
from .departures import noise_level, threshold_for, trim_values, typical_activity

ESTIMATION, QUALITATIVE, REFLY = "estimation", "qualitative", "refly"
RANK = {ESTIMATION: 0, QUALITATIVE: 1, REFLY: 2}
LEAD_S, TAIL_S = 5.0, 5.0
# Smallest input peak (degrees) that estimation needs [seed Table 5 inputs: 2-5 deg]
MIN_INPUT_DEG = {"elevator": 1.0, "rudder": 2.0, "aileron": 2.0}
MIN_INPUT_THRESHOLDS = 3.0      # uncalibrated: peak >= this many detection thresholds
# The response must stand above what the channel does without an input -- sensor noise,
# turbulence and pedalling together, the flight's trimmed activity or the lead-in's if
# livelier: the input-driven part (rms, that activity taken out) at least this many times
# it. Measured on `day` flights at 6.7, 7.8 and 8.9 m/s, gliding and pedalling, seeds 0-2
# (bench/verdict_matrix.py): rudder doublets 5.0-18.8, rudder sweeps 1.9-7.1, the dutch
# roll's rudder 3.6-13.7; aileron -> roll rate 0.7-1.6 (the seed's "poor roll axis gyro
# data"), elevator -> normal acceleration 0-1.5 (docs/REPORT.md "Verdicts").
MIN_RESPONSE_SNR = 1.5
# The pilot's corrections in the lead-in are in the measured input the fit is driven by
# (output error and filter error take the input as recorded); they spoil the manoeuvre
# only when they are a fair part of it: lead-in rms departure over the input's rms.
# Measured on the same flights 0.002-0.21 (a pilot correcting up to the input); 0.37 on
# one sweep flown out of a turn's recovery (qualitative).
TRIM_CORRECTION_RATIO = 0.3
AIRSPEED_STEADY = 0.5           # m/s standard deviation in the lead-in
# the response each input is judged by, in order of preference
RESPONSES = {"elevator": ("pitch", "normal"), "rudder": ("yaw", "lateral"),
             "aileron": ("roll", "yaw")}
ESSENTIAL = ("gyro", "accel", "elevator", "rudder", "aileron", "alpha", "beta", "airspeed")


# --- tests on arrays ------------------------------------------------------------------
def saturation_test(counts, low=ADC_MIN, high=ADC_MAX):
    """True where the ADC sat on a rail (the logger's filter settles exactly on it)."""
    c = np.asarray(counts)
    return (c >= high) | ((c <= low) & (c != FILL_VALUE))


def flat_line_test(x, tolerance, n):
    """True for samples in a run of >= n whose values stay within tolerance (a stuck or
    disconnected sensor; Campbell: a floating input stays near its last value)."""
    x = np.asarray(x, float)
    flags = np.zeros(len(x), bool)
    if len(x) < n or n < 2:
        return flags
    w = np.lib.stride_tricks.sliding_window_view(np.nan_to_num(x, nan=np.inf), n)
    flat = (w.max(axis=1) - w.min(axis=1)) <= tolerance
    for k in np.flatnonzero(flat):
        flags[k:k + n] = True
    return flags


def band_fraction(d, rate_hz, band=(0.1, 3.0)):
    """Share of the input's power (about its mean) between band[0] and band[1] Hz."""
    d = np.nan_to_num(np.asarray(d, float) - np.nanmean(d))
    if d.size < 4:
        return 0.0
    p = np.abs(np.fft.rfft(d * np.hanning(d.size))) ** 2
    f = np.fft.rfftfreq(d.size, 1 / rate_hz)
    total = p[1:].sum()
    return float(p[(f >= band[0]) & (f <= band[1])].sum() / total) if total > 0 else 0.0


def response_snr(x):
    """Standard deviation about the mean over white-noise level: how far the response
    stands above its sensor noise."""
    x = np.asarray(x, float)
    noise = noise_level(x)
    spread = np.nanstd(x)
    return float(spread / noise) if noise > 0 else float("inf") if spread > 0 else 0.0


def _rms(d):
    d = np.asarray(d, float)
    return float(np.sqrt(np.nanmean(d ** 2))) if np.isfinite(d).sum() > 2 else 0.0


def activity(x):
    x = np.asarray(x, float)
    return float(np.nanstd(x)) if np.isfinite(x).sum() > 2 else 0.0


# --- one manoeuvre ------------------------------------------------------------------
@dataclasses.dataclass
class Verdict:
    verdict: str
    reasons: list


class _Judgement:
    def __init__(self):
        self.verdict, self.reasons = ESTIMATION, []

    def add(self, verdict, reason):
        self.reasons.append(reason)
        if RANK[verdict] > RANK[self.verdict]:
            self.verdict = verdict


def _window(time, t0, t1):
    i0, i1 = np.searchsorted(time, [t0, t1])
    return slice(int(i0), int(max(i1, i0 + 1)))


def _primary_response(fl, control):
    """(channel, axis name) that measures the axis a control input should move most,
    the first of RESPONSES[control] the flight has a sensor for."""
    for want in RESPONSES.get(control, ()):
        for name in sorted(fl.axes, key=lambda n: (not n.startswith("gyro"), n)):
            kind = RATE_AXIS_NAMES if name.startswith("gyro") else ACCEL_AXIS_NAMES \
                if name.startswith("accel") else {}
            if kind.get(fl.axes[name]) == want and name in fl.channels:
                return name, want
    return None, None


def _label(fl, name):
    axis = fl.axes.get(name, "none")
    if name.startswith("gyro") and axis in RATE_AXIS_NAMES:
        return f"{RATE_AXIS_NAMES[axis]} rate ({name})"
    if name.startswith("accel") and axis in ACCEL_AXIS_NAMES:
        return f"{ACCEL_AXIS_NAMES[axis]} acceleration ({name})"
    return name


def _check_gaps(j, fl, m):
    for (g0, g1), cause in zip(fl.gaps, fl.gap_causes or ["lost"] * len(fl.gaps)):
        if g0 < m.end + TAIL_S and g1 > m.start:
            j.add(REFLY, f"{(g1 - g0):.1f} s of frames {cause} at {g0:.1f} s, inside the "
                  "manoeuvre")
        elif g0 < m.start and g1 > m.start - LEAD_S:
            j.add(QUALITATIVE, f"frames {cause} at {g0:.1f} s, in the trimmed lead-in")


def _check_channels(j, fl, m, win):
    for name, x in fl.channels.items():
        essential = name.startswith(ESSENTIAL)
        counts = fl.counts.get(name)
        if counts is not None:
            sat = saturation_test(counts[win])
            if sat.any():
                verdict = REFLY if essential else QUALITATIVE
                j.add(verdict, f"{name} saturated for {sat.sum() / fl.rate_hz:.1f} s")
                continue
        seg = x[win]
        if not essential or np.isfinite(seg).sum() < 4:
            continue
        tol = 1.0 if counts is not None and fl.units.get(name) in ("count", "counts") else 0.0
        if np.nanmax(seg) - np.nanmin(seg) <= tol:
            verdict = REFLY if name in m.inputs or name.startswith("gyro") else QUALITATIVE
            j.add(verdict, f"{name} flat (dead or disconnected?) through the manoeuvre")


def _departure(fl, c, cache):
    """(departure from trim, detection threshold) of control c, computed once a flight."""
    if c not in cache:
        d = fl.channels[c] - trim_values(fl.channels[c], fl.rate_hz)
        cache[c] = d, threshold_for(d, fl.units.get(c, "count"), fl.rate_hz)
    return cache[c]


def _check_excitation(j, fl, m, win, cache):
    if not m.inputs:
        j.add(REFLY, "no control input found after the mark")
        return
    for c in m.inputs:
        full, thr = _departure(fl, c, cache)
        d = full[win]
        peak = float(np.nanmax(np.abs(d))) if np.isfinite(d).any() else 0.0
        units = fl.units.get(c, "count")
        if units == "degree":
            need = MIN_INPUT_DEG.get(c, 1.0)
            short = peak < need
            what = f"{c} input {peak:.1f} deg, estimation needs {need:g} deg"
        else:
            need = MIN_INPUT_THRESHOLDS * thr
            short = peak < need
            what = f"{c} input {peak:.0f} {units}, estimation needs {need:.0f}"
        if short:
            j.add(QUALITATIVE, f"too little excitation: {what}")
        if m.type != "steady_turn" and band_fraction(d, fl.rate_hz) < 0.5:
            j.add(QUALITATIVE, f"too little excitation: {c} input mostly outside 0.1-3 Hz")


def _quiet_activity(fl, name, cache):
    """The channel's activity with no input (rms over 5-s windows of trimmed flight:
    sensor noise, turbulence, pedalling), computed once a flight."""
    key = ("quiet", name)
    if key not in cache:
        x = fl.channels[name]
        cache[key] = typical_activity(x - np.nanmedian(x), fl.rate_hz) \
            if np.isfinite(x).any() else 0.0
    return cache[key]


def excess_snr(during, reference):
    """rms of the part of a response above a reference activity (powers subtract), over
    that activity: how far the input's effect stands above what happens without it."""
    if reference <= 0:
        return float("inf") if during > 0 else 0.0
    return float(np.sqrt(max(during ** 2 - reference ** 2, 0.0)) / reference)


def _check_responses(j, fl, m, win, lead, cache):
    if m.type == "steady_turn":
        return
    for c in m.inputs[:1] if m.type != "dutch_roll" else m.inputs:
        name, axis = _primary_response(fl, c)
        wanted = RESPONSES.get(c, ("?",))[0]
        if name is None:
            j.add(QUALITATIVE, f"no {wanted}-axis sensor on this flight for the {c} input")
            continue
        if axis != wanted:
            j.add(QUALITATIVE, f"no {wanted}-rate gyro on this flight: judged by "
                  f"{_label(fl, name)}")
        x = fl.channels[name]
        quiet, before, during = _quiet_activity(fl, name, cache), activity(x[lead]), \
            activity(x[win])
        snr = excess_snr(during, max(quiet, before))
        if snr >= MIN_RESPONSE_SNR:
            continue
        unit = fl.units.get(name, "")
        if before > quiet:
            j.add(QUALITATIVE, f"turbulence before the input: {_label(fl, name)} moved "
                  f"{before:.2g} {unit} rms with no input ({during:.2g} during; response "
                  f"SNR {snr:.1f}, needs {MIN_RESPONSE_SNR:g})")
        else:
            j.add(QUALITATIVE, f"poor response SNR: {_label(fl, name)} {snr:.1f} above "
                  f"its {quiet:.2g} {unit} rms without input (needs {MIN_RESPONSE_SNR:g})")


def _check_trim(j, fl, m, lead, win, cache):
    for c in m.inputs:
        full, _ = _departure(fl, c, cache)
        before, during = _rms(full[lead]), _rms(full[win])
        if during > 0 and before > TRIM_CORRECTION_RATIO * during:
            unit = fl.units.get(c, "count")
            j.add(QUALITATIVE, f"trim not steady: {c} corrections {before:.2g} {unit} rms "
                  f"before the input, {before / during:.0%} of the input's {during:.2g}")
    v = fl.channels.get("airspeed")
    if v is not None and fl.units.get("airspeed") == "m/s":
        spread = activity(v[lead])
        if spread > AIRSPEED_STEADY:
            j.add(QUALITATIVE, f"trim not steady: airspeed varied {spread:.1f} m/s rms")


def judge(fl, m, cache=None):
    """Verdict and reasons for one manoeuvre of a FlightData (cache: a dict shared by
    the manoeuvres of one flight)."""
    cache = {} if cache is None else cache
    j = _Judgement()
    t = fl.time
    win = _window(t, m.start, m.end + TAIL_S)
    lead = _window(t, m.start - LEAD_S, m.start)
    _check_gaps(j, fl, m)
    _check_channels(j, fl, m, _window(t, m.start - LEAD_S, m.end + TAIL_S))
    _check_excitation(j, fl, m, _window(t, m.start, m.end), cache)
    if m.inputs:
        _check_responses(j, fl, m, win, lead, cache)
        _check_trim(j, fl, m, lead, _window(t, m.start, m.end), cache)
    return Verdict(j.verdict, j.reasons)


def judge_all(fl, manoeuvres):
    """Fill in verdict and reasons of every manoeuvre (in place); returns them."""
    cache = {}
    for m in manoeuvres:
        v = judge(fl, m, cache)
        m.verdict, m.reasons = v.verdict, tuple(v.reasons)
    return manoeuvres
