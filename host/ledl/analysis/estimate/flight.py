"""What the estimator reads from a calibrated flight file, and where its manoeuvres are.

The file is read by the shared reader (analysis/flightdata.load_flight). Channels are
found by what they measure, not by position: the controls, vanes, airspeed and tail
side-force by name; the rates by a rate gyro's `sensor_axis` (x roll, y pitch, z yaw);
the accelerations by an accelerometer's axis (y lateral, z normal). Values are converted
from their `units` into the model's units; a channel still in ADC counts is refused
(calibrate first).

Manoeuvres are numbered from 1, as the debrief report numbers them; each has the axis
its controls move (lateral: rudder, aileron; longitudinal: elevator).
"""
from dataclasses import dataclass, field
import math

import numpy as np

from ...vocab import G0
from ..flightdata import load_flight
from . import EstimateError
from .model import R

ANGLE = {"degree": 1.0, "degrees": 1.0, "deg": 1.0, "rad": R, "radian": R, "radians": R}
RATE = {f"{a}{s}": k for a, k in ANGLE.items() for s in ("/s", " s-1", ".s-1")}
ACCEL = {"m s-2": 1.0, "m/s2": 1.0, "m/s^2": 1.0, "m.s-2": 1.0, "g": G0}
MOMENT = {"N m": 1.0, "N.m": 1.0, "N*m": 1.0, "m N": 1.0}
SPEED = {"m/s": 1.0, "m s-1": 1.0, "m.s-1": 1.0}
NAMED = {"rudder": ANGLE, "aileron": ANGLE, "elevator": ANGLE, "beta": ANGLE,
         "alpha": ANGLE, "airspeed": SPEED, "tail_side": MOMENT}
BY_AXIS = {"p": (RATE, "x"), "q": (RATE, "y"), "r": (RATE, "z"), "ay": (ACCEL, "y"),
           "nz": (ACCEL, "z")}
CONTROLS = {"lateral": ("rudder", "aileron"), "longitudinal": ("elevator",)}
# manoeuvre types (analysis/manoeuvres) -> the axis they excite; the ones estimated by
# default (verdict "estimation"): doublets, the seed's "good data"
TYPE_AXIS = {"rudder_doublet": "lateral", "aileron_doublet": "lateral",
             "dutch_roll": "lateral", "rudder_sweep": "lateral", "aileron_sweep": "lateral",
             "steady_turn": "lateral", "elevator_doublet": "longitudinal",
             "elevator_sweep": "longitudinal"}
ESTIMATED = ("rudder_doublet", "aileron_doublet", "dutch_roll", "elevator_doublet")
MOVED_DEG = 1.5         # a control moved in a window: this far (deg) off its median
# a burst of input longer than this is a sweep or a turn, not a doublet (the card's
# longest doublet, the aileron's, is 8 s of input): left to the manoeuvre table
MAX_BURST_S = 12.0


@dataclass
class Flight:
    path: str
    time: np.ndarray
    rate_hz: float
    signals: dict                   # model name -> float array (model units, NaN missing)
    sources: dict                   # model name -> channel it came from
    filters: dict                   # model name -> recording filter delay, s (0: none)
    manoeuvres: list = field(default_factory=list)   # dicts: number, start, end, type, verdict
    attrs: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Window:
    label: str
    start: float
    end: float
    axis: str


def _filter_delay(header):
    try:
        d = float((header.get("filter") or {}).get("delay_s"))
    except (TypeError, ValueError):
        return 0.0
    return d if math.isfinite(d) and d > 0 else 0.0


def load(path):
    fd = load_flight(path)
    t = np.asarray(fd.time, float)
    if t.ndim != 1 or len(t) < 2 or not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
        raise EstimateError(f"{path}: its time axis is not finite and increasing "
                            "(a damaged flight file)")
    delay = _filter_delay(fd.header)
    signals, sources, filters, refused = {}, {}, {}, []
    for name, values in fd.channels.items():
        units = str(fd.units.get(name) or "").strip()
        want, table = None, None
        if name in NAMED:
            want, table = name, NAMED[name]
        else:
            ax = fd.axes.get(name, "none")
            for key, (table_, axis) in BY_AXIS.items():
                if ax == axis and units in table_ and key not in signals:
                    want, table = key, table_
                    break
        if want is None or want in signals:
            continue
        if units not in table:
            if units in ("count", "counts"):
                refused.append(name)
            continue
        signals[want] = np.asarray(values, float) * table[units]
        sources[want] = name
        filters[want] = delay
    counts = [c for c in ("rudder", "aileron", "elevator") if c in refused]
    if counts:
        raise EstimateError(f"{path}: {', '.join(counts)} still in ADC counts: calibrate "
                            "first")
    if not any(c in signals for c in ("rudder", "aileron", "elevator")):
        raise EstimateError(f"{path}: no control channel (rudder, aileron, elevator) in "
                            "engineering units")
    return Flight(str(path), t, fd.rate_hz, signals, sources, filters,
                  _manoeuvres(fd.manoeuvres), dict(fd.attrs))


def _manoeuvres(table):
    start, end = table.get("manoeuvre_start_time"), table.get("manoeuvre_end_time")
    if start is None or end is None:
        return []
    n = len(start)
    kinds = table.get("manoeuvre_type", [""] * n)
    verdicts = table.get("manoeuvre_verdict", [""] * n)
    return [dict(number=i + 1, start=float(s), end=float(e), type=str(k), verdict=str(v))
            for i, (s, e, k, v) in enumerate(zip(start, end, kinds, verdicts))]


def moved(flight, a, b, threshold=MOVED_DEG):
    """The controls that move more than threshold (deg) off their median in [a, b]."""
    t = flight.time
    sel = (t >= a) & (t <= b)
    out = []
    for c in ("rudder", "aileron", "elevator"):
        x = flight.signals.get(c)
        if x is None or not sel.any():
            continue
        x = x[sel]
        x = x[np.isfinite(x)]
        if x.size and np.max(np.abs(x - np.median(x))) > threshold:
            out.append(c)
    return out


def axis_of_controls(controls):
    axes = [a for a, cs in CONTROLS.items() if any(c in controls for c in cs)]
    return axes


def find_bursts(flight, threshold_deg=MOVED_DEG, quiet_s=3.0):
    """Control activity bursts [(start, end, controls)]: any control further than
    threshold from its median, bursts closer than quiet_s merged. A stand-in for the
    debrief's manoeuvre table."""
    t, rate = flight.time, flight.rate_hz
    active = np.zeros(len(t), bool)
    for c in ("rudder", "aileron", "elevator"):
        x = flight.signals.get(c)
        if x is None or not np.isfinite(x).any():
            continue
        active |= np.isfinite(x) & (np.abs(x - np.nanmedian(x)) > threshold_deg)
    idx = np.flatnonzero(active)
    if idx.size == 0:
        return []
    gap = int(quiet_s * rate)
    breaks = np.flatnonzero(np.diff(idx) > gap)
    firsts, lasts = np.r_[idx[0], idx[breaks + 1]], np.r_[idx[breaks], idx[-1]]
    return [(float(t[a]), float(t[b]), moved(flight, t[a], t[b], threshold_deg))
            for a, b in zip(firsts, lasts) if t[b] - t[a] <= MAX_BURST_S]


def _kind_of(controls):
    if "rudder" in controls and "aileron" in controls:
        return "dutch roll"
    if controls:
        return f"{controls[0]} doublet"
    return "input"


def windows(flight, numbers=(), window=None, axis=None, lead_s=2.0, tail_s=8.0):
    """[Window] of the manoeuvres to fit.

    window: an explicit (start, end); numbers: manoeuvres of the file's table, numbered
    from 1; neither: the table's doublets judged usable for estimation, or, without a
    table, the control-activity bursts found here. A table row (or a burst) spans the
    inputs: the fit takes lead_s before and tail_s after it, never into a neighbouring
    manoeuvre of the table. axis: keep only that axis's manoeuvres (None: all).
    """
    t = flight.time
    if window is not None:
        a, b = float(window[0]), float(window[1])
        if not (math.isfinite(a) and math.isfinite(b)) or b <= a:
            raise EstimateError(f"--window {a:g}:{b:g}: START and END must be finite, END "
                                "after START")
        if a < t[0] - 1e-6 or b > t[-1] + 1e-6:
            raise EstimateError(f"{flight.path}: --window {a:g}:{b:g} s is not inside the "
                                f"flight ({t[0]:.2f}-{t[-1]:.2f} s)")
        return [Window("window", a, b, ax) for ax in _window_axes(flight, a, b, axis)]
    table = flight.manoeuvres
    if numbers:
        if not table:
            raise EstimateError(f"{flight.path}: no manoeuvre table; use --window")
        for n in numbers:
            if not 1 <= n <= len(table):
                raise EstimateError(f"{flight.path}: no manoeuvre {n} (the table has "
                                    f"1..{len(table)}, as the report numbers them)")
        rows = [table[n - 1] for n in numbers]
    elif table:
        rows = [mv for mv in table if mv["type"] in ESTIMATED and _usable(mv)]
    else:
        out = []
        for a, b, controls in find_bursts(flight):
            for ax in axis_of_controls(controls):
                if axis in (None, ax):
                    out.append(Window(f"{_kind_of(controls)} at {a:.1f} s",
                                      max(t[0], a - lead_s), min(t[-1], b + tail_s), ax))
        return out
    out = []
    for mv in rows:          # the table spans the inputs: add the lead-in and response
        before = [o["end"] for o in table if o["end"] <= mv["start"]]
        after = [o["start"] for o in table if o["start"] >= mv["end"] and o is not mv]
        a = max([t[0], mv["start"] - lead_s, *before])
        b = min([t[-1], mv["end"] + tail_s, *after])
        label = f"M{mv['number']} {mv['type'].replace('_', ' ')}"
        controls = moved(flight, mv["start"], mv["end"])
        ax = TYPE_AXIS.get(mv["type"])
        axes = [x for x in ([ax] if ax else axis_of_controls(controls))
                if x in axis_of_controls(controls)]
        if numbers and not axes:
            raise EstimateError(f"{label}: no control moves in it (more than {MOVED_DEG}° "
                                "off its median): nothing to fit")
        if numbers and axis is not None and axis not in axes:
            raise EstimateError(f"{label} moves no {axis} control ({_controls(axis)}): "
                                f"it is a {' and '.join(axes)} manoeuvre")
        out += [Window(label, float(a), float(b), x) for x in axes if axis in (None, x)]
    return out


def judged_out(flight, axis=None):
    """Labels of the table's doublets (of that axis) left out by their verdict, e.g.
    "M2 elevator doublet: qualitative": what the default selection skipped."""
    return [f"M{mv['number']} {mv['type'].replace('_', ' ')}: {mv['verdict']}"
            for mv in flight.manoeuvres or ()
            if mv["type"] in ESTIMATED and not _usable(mv)
            and axis in (None, TYPE_AXIS.get(mv["type"]))]


def _usable(mv):
    """The default selection's rule: judged usable for estimation, or not judged."""
    return mv["verdict"] in ("estimation", "")


def _controls(axis):
    return " or ".join(CONTROLS[axis])


def _window_axes(flight, a, b, axis):
    axes = axis_of_controls(moved(flight, a, b))
    if axis is not None:
        if axis not in axes:
            raise EstimateError(f"--window {a:g}:{b:g}: no {axis} control "
                                f"({_controls(axis)}) moves in it")
        return [axis]
    if not axes:
        raise EstimateError(f"--window {a:g}:{b:g}: no control moves in it (more than "
                            f"{MOVED_DEG}° off its median)")
    return axes
