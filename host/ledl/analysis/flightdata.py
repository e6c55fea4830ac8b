"""The shared flight reader: one ledl flight HDF5 file -> arrays with their units.

    fl = load_flight("OUT/7/flight-001.h5")
    fl.time                 float64 s since frame 0 (the file's `time` axis)
    fl.channels["rudder"]   float64, NaN where frames are missing
    fl.units["rudder"]      "degree" when calibrated (engineering units), else "count"
    fl.counts["rudder"]     the raw ADC counts (int, fill where missing) when the file has
                            them: the `<name>_counts` twin of a calibrated channel, or the
                            channel itself when it is uncalibrated
    fl.axes["gyro1"]        the sensor's body axis "x", "y", "z" or "none"
    fl.marks                pilot-mark times, s
    fl.gaps                 (n, 2) start and end times of missing frames, s
    fl.attrs                root attributes (logger_id, flight, start_time, filter, ...)

Both kinds of file are read the same way: a flight written before calibration existed
(int16 counts, units "count") and one in engineering units (float64, `units` from
UDUNITS, `calibration` naming the entry used). Nothing here assumes a unit: consumers
read `units`.
"""
import dataclasses
import json
from pathlib import Path

import numpy as np

from ..errors import FormatError
from ..formats import FILL_VALUE
from ..vocab import BODY_AXES

TABLE_PREFIXES = ("gap", "mark", "manoeuvre")


@dataclasses.dataclass
class FlightData:
    path: Path
    time: np.ndarray
    channels: dict
    units: dict
    axes: dict
    marks: np.ndarray
    gaps: np.ndarray
    attrs: dict
    counts: dict = dataclasses.field(default_factory=dict)
    long_names: dict = dataclasses.field(default_factory=dict)
    calibrations: dict = dataclasses.field(default_factory=dict)
    calibration_dates: dict = dataclasses.field(default_factory=dict)
    gap_causes: list = dataclasses.field(default_factory=list)
    manoeuvres: dict = dataclasses.field(default_factory=dict)  # the stored table, if any

    @property
    def rate_hz(self):
        rate = self.attrs.get("rate_hz")
        if rate:
            return float(rate)
        dt = np.diff(self.time)
        return float(1.0 / np.median(dt)) if dt.size else 20.0

    @property
    def duration_s(self):
        return float(len(self.time) / self.rate_hz)

    @property
    def missing(self):
        """Per-frame bool: the frame is not there (a gap), whichever channel you ask."""
        if not self.channels:
            return np.zeros(len(self.time), bool)
        return np.all([np.isnan(v) for v in self.channels.values()], axis=0)

    @property
    def header(self):
        text = self.attrs.get("header_json")
        try:
            return json.loads(text) if text else {}
        except (TypeError, ValueError):
            return {}

    def calibration_summary(self):
        """One line: which file, how many channels in engineering units, of which dates,
        and which stay in counts."""
        raw = [n for n in self.channels if self.units.get(n) in ("count", "counts")]
        cal = [n for n in self.channels if n not in raw]
        if not cal:
            return "none: every channel in ADC counts"
        source = str(self.attrs.get("calibration_file") or "")
        source = Path(source).name if source and not source.startswith("none") else ""
        dates = sorted({self.calibration_dates.get(n) for n in cal} - {None, ""})
        text = f"{len(cal)} of {len(self.channels)} channels in engineering units"
        text = f"{source}: {text}" if source else text
        if dates:
            text += f" (calibrated {', '.join(d[:10] for d in dates)})"
        return text + (f"; in counts: {', '.join(raw)}" if raw else "")


def _text(value):
    if isinstance(value, bytes):
        return value.decode("utf-8", "replace")
    if isinstance(value, np.ndarray) and value.shape == ():
        return _text(value.item())
    return value


def _attrs(obj):
    out = {}
    for key, value in obj.attrs.items():
        if key in ("DIMENSION_LIST", "REFERENCE_LIST", "CLASS", "NAME"):
            continue
        value = _text(value)
        if isinstance(value, np.generic):
            value = value.item()
        out[key] = value
    return out


def _axis(attrs):
    for key in ("sensor_axis", "axis"):
        value = str(attrs.get(key) or "").lower()
        if value in BODY_AXES:
            return value
    return "none"


def _column(h5, name, n):
    if name not in h5:
        return None
    d = h5[name]
    if not hasattr(d, "shape") or d.shape != (n,):
        return None
    return d


def _is_channel(name, d, n):
    if name == "time" or name.endswith("_counts") or d.shape != (n,):
        return False
    if any(name == p or name.startswith(p + "_") for p in TABLE_PREFIXES):
        return False
    return d.dtype.kind in "if"


def _values(d):
    raw = d[...]
    fill = d.attrs.get("_FillValue")
    x = raw.astype(np.float64)
    if raw.dtype.kind == "i":
        x[raw == (FILL_VALUE if fill is None else fill)] = np.nan
    elif fill is not None and np.isfinite(fill):
        x[raw == fill] = np.nan
    return raw, x


def _table(h5, dim, names):
    out = {}
    for name in names:
        if name in h5 and hasattr(h5[name], "shape"):
            values = h5[name][...]
            out[name] = [_text(v) for v in values] if values.dtype.kind in "OSU" else values
    return out


def _gaps(h5, rate):
    table = _table(h5, "gap", ("gap_start_time", "gap_frames", "gap_cause", "gap_start_frame"))
    if "gap_frames" not in table:
        return np.zeros((0, 2)), []
    frames = np.asarray(table["gap_frames"], float)
    if "gap_start_time" in table:
        start = np.asarray(table["gap_start_time"], float)
    else:
        start = np.asarray(table.get("gap_start_frame", np.zeros_like(frames)), float) / rate
    meanings = {1: "lost", 2: "not sampled"}
    causes = [meanings.get(int(c), "unknown") for c in table.get("gap_cause", [0] * len(frames))]
    return np.column_stack([start, start + frames / rate]), causes


def load_flight(path):
    """Read a ledl flight HDF5 file; FormatError when it is not one."""
    import h5py

    path = Path(path)
    try:
        h5 = h5py.File(path, "r")
    except OSError as exc:
        raise FormatError(f"{path}: not an HDF5 file ({exc})") from None
    with h5:
        if "time" not in h5:
            raise FormatError(f"{path}: no `time` variable: not a ledl flight file")
        time = np.asarray(h5["time"][...], np.float64)
        n = len(time)
        attrs = _attrs(h5)
        fl = FlightData(path, time, {}, {}, {}, np.zeros(0), np.zeros((0, 2)), attrs)
        for name, d in h5.items():
            if not hasattr(d, "shape") or not _is_channel(name, d, n):
                continue
            a = _attrs(d)
            raw, fl.channels[name] = _values(d)
            fl.units[name] = str(a.get("units") or "count")
            fl.axes[name] = _axis(a)
            fl.long_names[name] = str(a.get("long_name") or name)
            fl.calibrations[name] = str(a.get("calibration") or "")
            fl.calibration_dates[name] = str(a.get("calibration_date") or "")
            twin = _column(h5, name + "_counts", n)
            if twin is not None:
                fl.counts[name] = twin[...]
            elif fl.units[name] in ("count", "counts", "1") and raw.dtype.kind == "i":
                fl.counts[name] = raw
        rate = fl.rate_hz
        marks = _table(h5, "mark", ("mark_time",)).get("mark_time")
        fl.marks = np.asarray(marks if marks is not None else [], np.float64)
        fl.gaps, fl.gap_causes = _gaps(h5, rate)
        fl.manoeuvres = _table(h5, "manoeuvre", ("manoeuvre_start_time", "manoeuvre_end_time",
                                                 "manoeuvre_type", "manoeuvre_verdict"))
    return fl
