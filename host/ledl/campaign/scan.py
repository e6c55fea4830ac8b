"""One flight file -> the catalogue's rows for it (nothing that is not in the file, or
measured from it).

    record = read_flight(path, key="7/flight-003.h5")
    record.flight        the flights row (dict)
    record.manoeuvres    rows of its manoeuvre table, numbered from 1, with their trim speed
    record.estimates     rows of its estimate/<model> groups (analysis.estimate.results)
    record.tags          {key: value} from the file (ledl tag)

FormatError when the file cannot be read as a flight (the caller skips and reports it).
"""
import dataclasses
import json
import re
from pathlib import Path

import numpy as np

from ..analysis.flightdata import FlightData, _axis, _is_channel, _text
from ..errors import FormatError
from ..formats import FILL_VALUE
from . import conditions, tags as flight_tags

MANOEUVRE_COLUMNS = ("manoeuvre_start_time", "manoeuvre_end_time", "manoeuvre_type",
                     "manoeuvre_verdict", "manoeuvre_inputs", "manoeuvre_reasons")
VERSION = re.compile(r"ledl (\S+)")
MOUNTS = {(("gyro1", "z"), ("gyro2", "x")): "lateral",
          (("gyro1", "y"), ("gyro2", "x")): "longitudinal"}


@dataclasses.dataclass
class FlightRecord:
    flight: dict
    manoeuvres: list
    estimates: list
    tags: dict
    made_by: str


def manoeuvre_table(source):
    """The manoeuvre table's columns of a flight file (a path or an open h5py.File; {}
    when it has none)."""
    import h5py

    if not isinstance(source, h5py.File):
        with h5py.File(source, "r") as h5:
            return manoeuvre_table(h5)
    h5 = source
    if "manoeuvre_type" not in h5:
        return {}
    n = h5["manoeuvre_type"].shape[0]
    out = {}
    for name in MANOEUVRE_COLUMNS:
        d = h5.get(name)
        if d is not None and d.shape == (n,):
            values = d[...]
            out[name] = [_text(v) for v in values] if values.dtype.kind in "OSU" \
                else [float(v) for v in values]
        else:
            out[name] = [""] * n
    return out


def mount(axes):
    """lateral | longitudinal | the inertial sensors' axes as text."""
    gyros = tuple(sorted((n, a) for n, a in axes.items() if n.startswith("gyro")))
    if gyros in MOUNTS:
        return MOUNTS[gyros]
    return ",".join(f"{n}={a}" for n, a in sorted(axes.items())
                    if n.startswith(("gyro", "accel"))) or None


def _num(x):
    return None if x is None or not np.isfinite(x) else float(x)


def _estimates(path):
    from ..analysis.estimate.results import read_hdf5   # scipy: only when reading

    rows = []
    for model, data in sorted(read_hdf5(path).items()):
        ms = data.get("manoeuvres") or []
        speeds = [m["speed"] for m in ms if m.get("speed") is not None]
        fitted = json.dumps([[round(float(m.get("start", 0)), 2),
                              round(float(m.get("end", 0)), 2)] for m in ms])
        speed = round(float(np.mean(speeds)), 4) if speeds else None
        method = str(data.get("method") or "output_error")
        for name, p in sorted((data.get("parameters") or {}).items()):
            rows.append((model, method, fitted, speed, name, _num(p.get("estimate")),
                         _num(p.get("cr_bound")), int(bool(p.get("identified", True))),
                         int(bool(p.get("fixed", False))), p.get("units")))
    return rows


def _read(h5, path):
    """What the catalogue needs of a flight file in one opening: every channel's units,
    axis and calibration date, but the values only of the channels conditions.measure
    reads (the airspeed, the strain gauges and the inertial sensors); load_flight would
    read all 16 and their counts twins, most of the catalogue's time on 150 flights."""
    if "time" not in h5:
        raise FormatError(f"{path}: no `time` variable: not a ledl flight file")
    time = np.asarray(h5["time"][...], np.float64)
    n = len(time)
    attrs = {k: _plain(v) for k, v in h5.attrs.items()}
    data = {k: d for k, d in h5.items() if hasattr(d, "shape") and _is_channel(k, d, n)}
    names = list(data)
    units = {k: _text(d.attrs.get("units", "count")) for k, d in data.items()}
    axes = {k: _axis(data[k].attrs) if k.startswith(("gyro", "accel")) else "none"
            for k in names}
    dates = {k: _text(data[k].attrs.get("calibration_date", "")) for k in names
             if units[k] not in ("count", "counts")}
    wanted = set(conditions.SPECTRUM_CHANNELS) | {"airspeed"}
    channels = {k: _values(data[k]) for k in names if k in wanted}
    fl = FlightData(Path(path), time, dict.fromkeys(names), units, axes,
                    np.zeros(_rows(h5, "mark_time")), np.zeros((_rows(h5, "gap_frames"), 2)),
                    attrs, calibration_dates=dates)
    summary = fl.calibration_summary()       # it needs the names only
    fl.channels = channels
    return fl, summary


def _rows(h5, name):
    return h5[name].shape[0] if name in h5 and hasattr(h5[name], "shape") else 0


def _plain(v):
    v = _text(v) if isinstance(v, bytes) else v
    return v.item() if isinstance(v, np.generic) else v


def _values(d):
    raw = d[...]
    x = raw.astype(np.float64)
    if raw.dtype.kind == "i":
        x[raw == FILL_VALUE] = np.nan
    return x


def read_flight(path, key):
    """The FlightRecord of the flight file at `path`, keyed `key` in the catalogue."""
    import h5py

    try:
        with h5py.File(path, "r") as h5:
            fl, calibration = _read(h5, path)
            table = manoeuvre_table(h5)
        estimates = _estimates(path)
    except (OSError, KeyError, ValueError, TypeError, RuntimeError) as exc:
        raise FormatError(f"{path}: cannot read it as a flight ({exc})") from None
    a = fl.attrs
    starts = table.get("manoeuvre_start_time", [])
    ends = table.get("manoeuvre_end_time", [])
    cond = conditions.measure(fl.time, fl.channels, fl.units, fl.rate_hz, a.get("notes"),
                              list(zip(starts, ends)))
    speed = fl.channels.get("airspeed") if fl.units.get("airspeed") == "m/s" else None
    manoeuvres = []
    for i, start in enumerate(starts):
        lead = conditions.lead_speed(fl.time, speed, start) if speed is not None else None
        manoeuvres.append((key, i + 1, table["manoeuvre_type"][i], float(start),
                           float(ends[i]), table["manoeuvre_inputs"][i],
                           table["manoeuvre_verdict"][i], table["manoeuvre_reasons"][i],
                           None if lead is None else round(lead, 4)))
    tags = flight_tags.read_tags(a)
    version = VERSION.search(str(a.get("history") or ""))
    flight = dict(
        flight=key, logger_id=_int(a.get("logger_id")), number=_int(a.get("flight")),
        start_time=str(a.get("start_time") or "unknown"),
        start_unix=_num(a.get("start_time_unix")), duration_s=round(fl.duration_s, 3),
        frames=len(fl.time), lost_frames=_int(a.get("lost_frames")) or 0,
        gaps=len(fl.gaps), marks=len(fl.marks), calibration=calibration,
        firmware=str(a.get("firmware") or "unknown"), notes=str(a.get("notes") or ""),
        mount=mount(fl.axes), trim_speed=_round(cond.trim_speed),
        speed_low=_round(cond.speed_low), speed_high=_round(cond.speed_high),
        powered=None if cond.powered is None else int(cond.powered), pedal_hz=cond.pedal_hz,
        launch=cond.launch, judged=int(bool(table)),
        tags=json.dumps(dict(sorted(tags.items()))))
    return FlightRecord(flight, manoeuvres, [(key, *r) for r in estimates], tags,
                        version.group(1) if version else None)


def _int(v):
    try:
        return int(v)
    except (TypeError, ValueError):
        return None


def _round(v):
    return None if v is None else round(float(v), 4)
