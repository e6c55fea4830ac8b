"""The frequency sweeps of a flight: which channels each input should move, their
composite responses, the transfer-function fits and the rudder's authority bandwidth.

    rudder   -> yaw rate, roll rate, lateral acceleration, sideslip, tail side bending
    elevator -> pitch rate, normal acceleration, angle of attack, tail-up bending

Rates and accelerations come from whichever gyro or accelerometer the flight mounted on
that axis (`sensor_axis`); a flight in the lateral mount has no pitch gyro, so its
elevator sweep shows no pitch rate.
"""
from dataclasses import dataclass, field

import numpy as np

from .composite import composite, frequency_grid
from .response import FrequencyResponse
from .settings import FIT, RESPONSE
from .tffit import fit_best

SWEEP_TYPES = {"rudder_sweep": "rudder", "elevator_sweep": "elevator"}

# (output name, how to find its channel: ("rate"|"accel", axis) or a channel name)
RESPONSES = {
    "rudder": (("yaw rate", ("rate", "z")), ("roll rate", ("rate", "x")),
               ("lateral acceleration", ("accel", "y")), ("sideslip", "beta"),
               ("tail side bending", "tail_side")),
    "elevator": (("pitch rate", ("rate", "y")), ("normal acceleration", ("accel", "z")),
                 ("angle of attack", "alpha"), ("tail-up bending", "tail_up")),
}
# which output carries the rigid-body mode in its first pole pair, per input
RIGID_MODE = {"rudder": ("dutch_roll", "yaw rate"), "elevator": ("short_period", "pitch rate")}

# candidate (numerator, denominator) orders, simplest first: fit_best takes the first
# with J <= 50. The rigid-body mode is one pole pair (or real pole) among them; the rest
# are the control lag, the tail boom and the wing the input also drives.
ORDERS = {
    "yaw rate": ((1, 2), (1, 3), (2, 4), (3, 5)),
    "roll rate": ((1, 2), (2, 3), (2, 4)),
    "lateral acceleration": ((2, 2), (2, 3), (3, 4), (4, 4)),
    "sideslip": ((0, 2), (1, 2), (1, 3), (2, 4)),
    "tail side bending": ((2, 2), (2, 4), (3, 5), (4, 4)),
    "pitch rate": ((1, 2), (1, 3), (2, 4)),
    "normal acceleration": ((2, 2), (2, 3), (3, 4)),
    "angle of attack": ((1, 2), (1, 3), (2, 4)),
    "tail-up bending": ((2, 2), (2, 4), (3, 5)),
}
BANDWIDTH_OUTPUT = ("rudder", "tail side bending")
BANDWIDTH_DROP_DB = 3.0           # the authority bandwidth: -3 dB from the low-frequency level
BANDWIDTH_REFERENCE_HZ = (0.2, 0.4)   # where the low-frequency level is taken


@dataclass
class Sweep:
    number: int                   # the manoeuvre's number in the report (from 1)
    manoeuvre: object             # manoeuvres.find.Manoeuvre
    input: str
    start: float
    end: float
    responses: list = field(default_factory=list)     # FrequencyResponse
    fits: dict = field(default_factory=dict)          # output -> tffit.Fit
    bandwidth: dict = None                            # see authority_bandwidth
    notes: list = field(default_factory=list)

    @property
    def verdict(self):
        return self.manoeuvre.verdict


def response_channel(fl, how):
    """The flight's channel for ("rate"|"accel", axis) or a channel name; None."""
    if isinstance(how, str):
        return how if how in fl.channels else None
    kind, axis = how
    prefix = "gyro" if kind == "rate" else "accel"
    for name in fl.channels:
        if name.startswith(prefix) and fl.axes.get(name) == axis:
            return name
    return None


def _record(fl, start, end, s):
    """Sample slice of the sweep's record: lead before, tail after, inside the flight."""
    t = fl.time
    a = int(np.searchsorted(t, start - s.lead_s))
    b = int(np.searchsorted(t, end + s.tail_s, side="right"))
    return slice(max(a, 0), min(b, len(t)))


def _filled(x):
    """x with NaN gaps interpolated linearly, and how many samples were filled."""
    bad = ~np.isfinite(x)
    if not bad.any():
        return x, 0
    idx = np.arange(len(x))
    out = x.copy()
    out[bad] = np.interp(idx[bad], idx[~bad], x[~bad])
    return out, int(bad.sum())


def sweep_responses(fl, number, manoeuvre, s=RESPONSE, fs=FIT):
    """The Sweep of one rudder or elevator sweep manoeuvre."""
    control = SWEEP_TYPES[manoeuvre.type]
    sw = Sweep(number, manoeuvre, control, float(manoeuvre.start), float(manoeuvre.end))
    rec = _record(fl, sw.start, sw.end, s)
    u, lost = _filled(fl.channels[control][rec])
    if lost:
        sw.notes.append(f"{lost} missing {control} samples interpolated")
    freq = frequency_grid(s)
    for output, how in RESPONSES[control]:
        ch = response_channel(fl, how)
        if ch is None:
            sw.notes.append(f"no {output} sensor on this flight")
            continue
        y, _ = _filled(fl.channels[ch][rec])
        if not np.isfinite(y).all() or np.ptp(y) == 0:
            sw.notes.append(f"{output} ({ch}): no data in the sweep")
            continue
        H, g2, err = composite(u, y, fl.rate_hz, freq, s)
        sw.responses.append(FrequencyResponse(
            control, output, ch, fl.units.get(control, "count"), fl.units.get(ch, "count"),
            freq, H, g2, err, s.reliable_coherence, s.usable_coherence))
    for resp in sw.responses:
        f = fit_best(resp, ORDERS[resp.output], fs)
        if f is not None:
            sw.fits[resp.output] = f
    sw.bandwidth = authority_bandwidth(sw)
    return sw


def authority_bandwidth(sw):
    """Where tail side bending per degree of rudder has fallen 3 dB below its level at
    0.2-0.4 Hz: the highest frequency the rudder still loads the tail at (the seed's
    "incapable of applying torques ... above a few Hz", measured). Reliable frequencies
    only; None for an elevator sweep or without the tail gauge."""
    if sw.input != BANDWIDTH_OUTPUT[0]:
        return None
    resp = next((r for r in sw.responses if r.output == BANDWIDTH_OUTPUT[1]), None)
    if resp is None:
        return None
    f, mag, ok = resp.freq_hz, resp.magnitude_db, resp.reliable
    ref = ok & (f >= BANDWIDTH_REFERENCE_HZ[0]) & (f <= BANDWIDTH_REFERENCE_HZ[1])
    out = {"input": resp.input, "output": resp.output, "channel": resp.channel,
           "drop_db": BANDWIDTH_DROP_DB, "reference_band_hz": list(BANDWIDTH_REFERENCE_HZ),
           "frequency_hz": None, "reference_db": None, "limited_by_data": False}
    if not ref.any():
        out["note"] = "no reliable response at 0.2-0.4 Hz"
        return out
    level = float(np.median(mag[ref]))
    out["reference_db"] = level
    above = np.flatnonzero(ok & (f > BANDWIDTH_REFERENCE_HZ[1]))
    for i in above:
        if mag[i] <= level - BANDWIDTH_DROP_DB:
            j = i - 1                               # interpolate in log f between i-1, i
            if j >= 0 and np.isfinite(mag[j]) and mag[j] > level - BANDWIDTH_DROP_DB:
                x = (level - BANDWIDTH_DROP_DB - mag[j]) / (mag[i] - mag[j])
                out["frequency_hz"] = float(np.exp(np.log(f[j]) + x * np.log(f[i] / f[j])))
            else:
                out["frequency_hz"] = float(f[i])
            return out
    last = f[above[-1]] if above.size else f[ref][-1]
    out["frequency_hz"] = float(last)
    out["limited_by_data"] = True
    out["note"] = (f"still within 3 dB at {last:.2f} Hz, the last reliable frequency: "
                   "the bandwidth is at least this")
    return out


def flight_sweeps(fl, manoeuvres, numbers=None, s=RESPONSE, fs=FIT):
    """Sweeps of the flight: every rudder and elevator sweep among the judged manoeuvres
    (numbers: only those, numbered from 1 as in the report)."""
    out = []
    for k, m in enumerate(manoeuvres, 1):
        if numbers and k not in numbers:
            continue
        if m.type in SWEEP_TYPES:
            out.append(sweep_responses(fl, k, m, s, fs))
    return out
