"""What the estimator reads from a calibrated flight file, and where its manoeuvres are.

Channels are found by what they measure, not by position: the rudder, aileron, sideslip,
airspeed, angle-of-attack and tail side-force channels by name; the roll and yaw rate
by a rate gyro's `sensor_axis` (x, z); the lateral acceleration by an accelerometer's
axis y. Values are converted from their `units` attribute into the model's units; a
channel still in ADC counts is refused (calibrate first).
"""
from dataclasses import dataclass, field
import json
import math

import h5py
import numpy as np

from ...vocab import BODY_AXES
from . import EstimateError
from .model import G0, R

ANGLE = {"degree": 1.0, "degrees": 1.0, "deg": 1.0, "rad": R, "radian": R, "radians": R}
RATE = {f"{a}{s}": k for a, k in ANGLE.items() for s in ("/s", " s-1", ".s-1")}
ACCEL = {"m s-2": 1.0, "m/s2": 1.0, "m/s^2": 1.0, "m.s-2": 1.0, "g": G0}
MOMENT = {"N m": 1.0, "N.m": 1.0, "N*m": 1.0, "m N": 1.0}
SPEED = {"m/s": 1.0, "m s-1": 1.0, "m.s-1": 1.0}
NAMED = {"rudder": ANGLE, "aileron": ANGLE, "beta": ANGLE, "alpha": ANGLE,
         "airspeed": SPEED, "tail_side": MOMENT}
BY_AXIS = {"p": (RATE, "x"), "r": (RATE, "z"), "ay": (ACCEL, "y")}


@dataclass
class Flight:
    path: str
    time: np.ndarray
    rate_hz: float
    signals: dict                   # model name -> float array (model units, NaN missing)
    sources: dict                   # model name -> channel it came from
    filters: dict                   # model name -> recording filter delay, s (0: none)
    manoeuvres: list = field(default_factory=list)   # dicts: start, end, type, verdict
    attrs: dict = field(default_factory=dict)


def _text(v):
    if isinstance(v, bytes):
        return v.decode("utf-8", "replace")
    if isinstance(v, np.ndarray) and v.shape == ():
        return _text(v.item())
    return v


def _axis(attrs):
    for key in ("sensor_axis", "axis"):
        v = str(_text(attrs.get(key)) or "").lower()
        if v in BODY_AXES:
            return v
    return "none"


def _filter_delay(attrs, header):
    d = attrs.get("filter_delay_s")
    if d is None:
        d = (header.get("filter") or {}).get("delay_s")
    try:
        d = float(d)
    except (TypeError, ValueError):
        return 0.0
    return d if math.isfinite(d) and d > 0 else 0.0


def _values(d, factor):
    raw = d[...]
    x = raw.astype(np.float64)
    fill = d.attrs.get("_FillValue")
    if fill is not None:
        x[raw == fill] = np.nan
    return x * factor


def load(path):
    try:
        h5 = h5py.File(path, "r")
    except (OSError, ValueError) as e:
        raise EstimateError(f"{path}: not a readable HDF5 flight file ({e})") from None
    with h5:
        if "time" not in h5:
            raise EstimateError(f"{path}: no time axis (not a ledl flight file)")
        t = h5["time"][...].astype(float)
        attrs = {k: _text(v) for k, v in h5.attrs.items()}
        try:
            header = json.loads(attrs.get("header_json") or "{}") or {}
        except (TypeError, ValueError):
            header = {}
        rate = float(attrs.get("rate_hz") or header.get("rate_hz") or 0) or \
            (1.0 / float(np.median(np.diff(t))) if len(t) > 1 else 20.0)
        signals, sources, filters, refused = {}, {}, {}, []
        for name in h5:
            d = h5[name]
            if not isinstance(d, h5py.Dataset) or d.shape != t.shape or name == "time" \
                    or name.endswith("_counts") or d.dtype.kind not in "if":
                continue
            units = str(_text(d.attrs.get("units")) or "").strip()
            want = None
            if name in NAMED:
                want, table = name, NAMED[name]
            else:
                ax = _axis(d.attrs)
                for key, (table_, axis) in BY_AXIS.items():
                    if ax == axis and units in table_ and key not in signals:
                        want, table = key, table_
            if want is None or want in signals:
                continue
            if units not in table:
                if units == "count":
                    refused.append(name)
                continue
            signals[want] = _values(d, table[units])
            sources[want] = name
            filters[want] = _filter_delay(d.attrs, header)
        manoeuvres = _manoeuvres(h5)
    if "rudder" not in signals:
        why = " (still in ADC counts: calibrate first)" if "rudder" in refused else ""
        raise EstimateError(f"{path}: no rudder channel in engineering units{why}")
    return Flight(str(path), t, rate, signals, sources, filters, manoeuvres, attrs)


def _manoeuvres(h5):
    need = ("manoeuvre_start_time", "manoeuvre_end_time")
    if not all(n in h5 for n in need):
        return []
    start, end = h5[need[0]][...], h5[need[1]][...]
    kinds = [_text(v) for v in h5["manoeuvre_type"][...]] if "manoeuvre_type" in h5 \
        else [""] * len(start)
    verdicts = [_text(v) for v in h5["manoeuvre_verdict"][...]] \
        if "manoeuvre_verdict" in h5 else [""] * len(start)
    return [dict(number=i, start=float(s), end=float(e), type=str(k), verdict=str(v))
            for i, (s, e, k, v) in enumerate(zip(start, end, kinds, verdicts))]


def find_doublets(time, rudder, rate_hz, threshold_deg=1.5, quiet_s=3.0):
    """Rudder activity bursts [(start, end)]: |rudder - trim| above threshold, bursts
    closer than quiet_s merged. A stand-in for the debrief's manoeuvre list."""
    ok = np.isfinite(rudder)
    if not ok.any():
        return []
    trim = np.median(rudder[ok])
    active = np.flatnonzero(ok & (np.abs(rudder - trim) > threshold_deg))
    if active.size == 0:
        return []
    gap = int(quiet_s * rate_hz)
    breaks = np.flatnonzero(np.diff(active) > gap)
    firsts = np.r_[active[0], active[breaks + 1]]
    lasts = np.r_[active[breaks], active[-1]]
    return [(float(time[a]), float(time[b])) for a, b in zip(firsts, lasts)]


def windows(flight, numbers=(), window=None, lead_s=2.0, tail_s=8.0):
    """[(label, start, end)] of the manoeuvres to fit.

    window: an explicit (start, end); numbers: rows of the file's manoeuvre table;
    neither: the table's rudder doublets judged usable for estimation, or, without a
    table, rudder doublets found here. A table row (or a doublet found here) spans the
    inputs: the fit takes lead_s before and tail_s after it, never into a neighbouring
    manoeuvre of the table.
    """
    t = flight.time
    if window is not None:
        return [("window", float(window[0]), float(window[1]))]
    table = flight.manoeuvres
    if numbers:
        if not table:
            raise EstimateError(f"{flight.path}: no manoeuvre table; use --window")
        for n in numbers:
            if not 0 <= n < len(table):
                raise EstimateError(f"{flight.path}: no manoeuvre {n} "
                                    f"(the table has 0..{len(table) - 1})")
        rows = [table[n] for n in numbers]
    elif table:
        rows = [mv for mv in table if mv["type"] == "rudder_doublet"
                and mv["verdict"] in ("estimation", "")]
    else:
        found = find_doublets(t, flight.signals["rudder"], flight.rate_hz)
        return [(f"doublet at {a:.1f} s", max(t[0], a - lead_s), min(t[-1], b + tail_s))
                for a, b in found]
    out = []
    for mv in rows:          # the table spans the inputs: add the lead-in and response
        before = [o["end"] for o in table if o["end"] <= mv["start"]]
        after = [o["start"] for o in table if o["start"] >= mv["end"] and o is not mv]
        a = max([t[0], mv["start"] - lead_s, *before])
        b = min([t[-1], mv["end"] + tail_s, *after])
        # labelled as the report numbers them (from 1); the table row is from 0
        out.append((f"M{mv['number'] + 1} {mv['type'].replace('_', ' ')}", float(a), float(b)))
    return out
