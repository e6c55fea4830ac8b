"""A flight's condition, measured where a sensor shows it, and tags where none does.

    trim speed      median airspeed outside the manoeuvres (m/s; calibrated flights only),
                    with its 10th-90th percentile band; per manoeuvre the median of the
                    5 s before its input
    powered         the pedalling line (seed: "~2 Hz puts a large periodic signal on every
                    channel"): a sharp peak at one frequency in 1.5-2.6 Hz on several of
                    the strain gauges, gyros and accelerometers at once -- a structural
                    mode rings on some channels, the pedalling on all
    launch          towed | free, from the flight's notes (the logger's `notes`, copied
                    into every flight's header: `ledl config --notes "towed glide"`)

What no sensor shows is a tag (tags.py).
"""
import dataclasses
import re

import numpy as np

from ..analysis.frequency.spectra import SEGMENT_S, welch

LEAD_S = 5.0                      # s before an input: the trim it starts from
PEDAL_BAND = (1.5, 2.6)           # Hz: the seed's ~2 Hz cadence, with room either way
PEDAL_PROMINENCE = 10.0           # peak over its neighbourhood (0.1-0.5 Hz away), power
PEDAL_AGREE_HZ = 0.1              # channels seeing "the same" line
PEDAL_CHANNELS = 4                # of the 8 below at least this many (measured on the
#                                   flight model, 5 scenarios at 6.7 and 8.9 m/s, 2 seeds:
#                                   5-8 of 8 pedalling, at most 1 gliding)
MIN_SEGMENT = 128                 # samples (6.4 s): 0.16 Hz resolution, enough for a line
SPECTRUM_CHANNELS = ("rwing", "lwing", "tail_up", "tail_side", "gyro1", "gyro2", "accel1",
                     "accel2")
TOWED = re.compile(r"\btow", re.I)
FREE = re.compile(r"\b(free|self[- ]launch|take-?off|rolling start)", re.I)


@dataclasses.dataclass(frozen=True)
class Condition:
    trim_speed: float = None
    speed_low: float = None
    speed_high: float = None
    powered: bool = None
    pedal_hz: float = None
    launch: str = None


def _outside(time, windows):
    keep = np.ones(len(time), bool)
    for a, b in windows:
        keep &= ~((time >= a) & (time <= b))
    return keep


def trim_speed(time, airspeed, windows=()):
    """(median, 10th, 90th percentile) of the airspeed outside the manoeuvre windows."""
    v = np.asarray(airspeed, float)
    sel = np.isfinite(v) & _outside(time, windows)
    if sel.sum() < 20:
        sel = np.isfinite(v)
    if sel.sum() < 20:
        return None, None, None
    lo, mid, hi = np.percentile(v[sel], [10, 50, 90])
    return float(mid), float(lo), float(hi)


def lead_speed(time, airspeed, start):
    """Median airspeed in the LEAD_S before a manoeuvre's start (its trim)."""
    sel = (time >= start - LEAD_S) & (time < start) & np.isfinite(airspeed)
    return float(np.median(airspeed[sel])) if sel.sum() >= 5 else None


def _line(freq, psd):
    """(frequency, prominence) of the strongest local maximum in the pedalling band."""
    band = (freq >= PEDAL_BAND[0]) & (freq <= PEDAL_BAND[1])
    peak = np.r_[False, (psd[1:-1] > psd[:-2]) & (psd[1:-1] >= psd[2:]), False] & band
    if not peak.any():
        return None, 0.0
    i = np.flatnonzero(peak)[np.argmax(psd[peak])]
    d = np.abs(freq - freq[i])
    around = psd[(d > 0.1) & (d < 0.5)]
    floor = np.median(around) if around.size else 0.0
    return float(freq[i]), float(psd[i] / floor) if floor > 0 else float("inf")


def _spectra(channels, rate_hz):
    """(freq, psd rows) of the SPECTRUM_CHANNELS the flight has, by Welch (the debrief's
    segment length and estimator) over its longest stretch where all of them have data."""
    names = [n for n in SPECTRUM_CHANNELS if channels.get(n) is not None]
    if len(names) < PEDAL_CHANNELS:
        return None, None
    x = np.vstack([channels[n] for n in names])
    ok = np.isfinite(x).all(axis=0)
    edges = np.flatnonzero(np.diff(np.r_[0, ok.astype(np.int8), 0]))
    if not edges.size:
        return None, None
    a, b = max(zip(edges[::2], edges[1::2]), key=lambda ab: ab[1] - ab[0])
    nper = min(int(SEGMENT_S * rate_hz), b - a)
    if nper < MIN_SEGMENT:
        return None, None
    rows = [welch(row, rate_hz, nper) for row in x[:, a:b]]
    return rows[0][0], np.vstack([p for _, p in rows])


def pedalling(channels, rate_hz):
    """(powered, line Hz): True with the line's frequency when enough channels show one
    sharp line together, False when they do not, None when too few channels to tell."""
    freq, psd = _spectra(channels, rate_hz)
    if freq is None:
        return None, None
    seen = []
    for row in psd:
        f, prominence = _line(freq, row)
        if f is not None and prominence >= PEDAL_PROMINENCE:
            seen.append(f)
    if len(seen) >= PEDAL_CHANNELS:
        mid = float(np.median(seen))
        agree = [f for f in seen if abs(f - mid) <= PEDAL_AGREE_HZ]
        if len(agree) >= PEDAL_CHANNELS:
            return True, round(float(np.mean(agree)), 3)
    return False, None


def launch(notes):
    """towed | free | None from a flight's notes."""
    text = str(notes or "")
    if TOWED.search(text):
        return "towed"
    if FREE.search(text):
        return "free"
    return None


def measure(time, channels, units, rate_hz, notes, windows=()):
    """The Condition of one flight (channels: name -> values; units: name -> units)."""
    speed = (None, None, None)
    if "airspeed" in channels and units.get("airspeed") == "m/s":
        speed = trim_speed(time, channels["airspeed"], windows)
    powered, pedal = pedalling(channels, rate_hz)
    return Condition(*speed, powered, pedal, launch(notes))
