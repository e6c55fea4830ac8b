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
import errno
import json
import os
import stat
from pathlib import Path

import numpy as np

from ..errors import BusyError, FormatError
from ..formats import FILL_VALUE
from ..vocab import BODY_AXES, MAX_UNIX

TABLE_PREFIXES = ("gap", "mark", "manoeuvre")
DEFAULT_RATE_HZ = 20.0  # the logger's frame rate, when neither attributes nor time say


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
    groups: list = dataclasses.field(default_factory=list)  # what other commands added,
    # e.g. "estimate/lag"

    @property
    def rate_hz(self):
        """The `rate_hz` attribute when it is a positive number, else from the time axis
        (which load_flight has checked: finite and increasing)."""
        try:
            rate = float(self.attrs.get("rate_hz"))
        except (TypeError, ValueError):
            rate = float("nan")
        if np.isfinite(rate) and rate > 0:
            return rate
        dt = np.diff(self.time)
        return float(1.0 / np.median(dt)) if dt.size else DEFAULT_RATE_HZ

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
    if not hasattr(d, "shape") or d.shape != (n,) or d.dtype.kind not in "iuf":
        return None
    return d


def _is_channel(name, d, n):
    if name == "time" or name.endswith("_counts") or d.shape != (n,):
        return False
    if any(name == p or name.startswith(p + "_") for p in TABLE_PREFIXES):
        return False
    return d.dtype.kind in "if"


def _values(path, d):
    raw = _read(path, d)
    fill = d.attrs.get("_FillValue")
    x = raw.astype(np.float64)
    try:
        fill = None if fill is None else float(np.asarray(fill).ravel()[0])
    except (TypeError, ValueError, IndexError):
        fill = None  # a fill value that is no number marks nothing
    if raw.dtype.kind == "i":
        x[raw == (FILL_VALUE if fill is None else fill)] = np.nan
    elif fill is not None and np.isfinite(fill):
        x[raw == fill] = np.nan
    return raw, x


def _table(path, h5, names):
    """The columns of an index table that are 1-D, numbers or strings, all of one
    length (the first column's); others are left out."""
    out, n = {}, None
    for name in names:
        d = h5.get(name)
        if d is None or not hasattr(d, "shape") or d.ndim != 1:
            continue
        values = _read(path, d)
        if values.dtype.kind in "OSU":
            values = [str(_text(v)) for v in values]
        elif values.dtype.kind in "iuf":
            values = values.astype(np.float64)
        else:
            continue
        if n is None:
            n = len(values)
        if len(values) == n:
            out[name] = values
    return out


def _gaps(path, h5, rate, duration):
    table = _table(path, h5, ("gap_frames", "gap_start_time", "gap_cause", "gap_start_frame"))
    frames = table.get("gap_frames")
    if frames is None or isinstance(frames, list):
        return np.zeros((0, 2)), []
    if isinstance(table.get("gap_start_time"), np.ndarray):
        start = table["gap_start_time"]
    elif isinstance(table.get("gap_start_frame"), np.ndarray):
        start = table["gap_start_frame"] / rate
    else:
        return np.zeros((0, 2)), []
    ok = np.isfinite(start) & np.isfinite(frames) & (frames >= 0) & (start <= duration)
    meanings = {1: "lost", 2: "not sampled"}
    cause = table.get("gap_cause")
    cause = cause if isinstance(cause, np.ndarray) else np.zeros(len(frames))
    causes = [meanings.get(int(c), "unknown") if np.isfinite(c) else "unknown"
              for c in cause[ok]]
    return np.column_stack([start[ok], start[ok] + frames[ok] / rate]), causes


def _marks(path, h5, time):
    marks = _table(path, h5, ("mark_time",)).get("mark_time")
    if not isinstance(marks, np.ndarray):
        return np.zeros(0)
    return marks[np.isfinite(marks) & (marks >= time[0]) & (marks <= time[-1])]


def _manoeuvres(path, h5, time):
    """The stored manoeuvre table, rows with a start and end on the flight only."""
    table = _table(path, h5, ("manoeuvre_start_time", "manoeuvre_end_time",
                              "manoeuvre_type", "manoeuvre_verdict"))
    t0, t1 = table.get("manoeuvre_start_time"), table.get("manoeuvre_end_time")
    if not isinstance(t0, np.ndarray) or not isinstance(t1, np.ndarray):
        return {}
    ok = np.isfinite(t0) & np.isfinite(t1) & (t0 <= t1) & (t1 >= time[0]) & (t0 <= time[-1])
    return {k: (v[ok] if isinstance(v, np.ndarray) else [x for x, keep in zip(v, ok) if keep])
            for k, v in table.items()}


def _open(path):
    """The open h5py File; FormatError (one line) for what is not a flight file's
    container: missing, a folder, a FIFO or device (reading would hang), not HDF5;
    BusyError when another program holds it open for writing (HDF5's file lock)."""
    import h5py

    try:
        mode = os.stat(path).st_mode
    except OSError as exc:
        raise FormatError(f"{path}: {exc.strerror or 'cannot be read'}") from None
    if not stat.S_ISREG(mode):
        what = "a folder" if stat.S_ISDIR(mode) else "not a regular file (a FIFO or device)"
        raise FormatError(f"{path} is {what}, not a flight file")
    try:
        return h5py.File(path, "r")
    except OSError as exc:
        if exc.errno == errno.EAGAIN or "unable to lock" in str(exc):
            raise BusyError(f"{path} is open for writing in another program; close it "
                            "there and run again") from None
        raise FormatError(f"{path}: not an HDF5 file ({exc})") from None


def _read(path, d):
    """A dataset's values; FormatError naming it when HDF5 cannot (a damaged chunk)."""
    try:
        return d[...]
    except (OSError, ValueError, TypeError) as exc:
        raise FormatError(f"{path}: {d.name.lstrip('/')} cannot be read (damaged file: "
                          f"{exc})") from None


def _time(path, h5):
    """The time axis, checked: 1-D numbers, at least one frame, finite, increasing."""
    d = h5.get("time")
    if d is None or not hasattr(d, "shape"):
        raise FormatError(f"{path}: no `time` variable: not a ledl flight file")
    if d.ndim != 1 or d.dtype.kind not in "iuf":
        raise FormatError(f"{path}: `time` is not a 1-D numeric axis: not a ledl flight file")
    time = np.asarray(_read(path, d), np.float64)
    if not len(time):
        raise FormatError(f"{path}: no samples (0 frames): nothing to analyse")
    bad = np.flatnonzero(~np.isfinite(time))
    if bad.size:
        raise FormatError(f"{path}: time is {time[bad[0]]} at frame {bad[0]}: damaged "
                          "flight file")
    back = np.flatnonzero(np.diff(time) <= 0)
    if back.size:
        raise FormatError(f"{path}: time does not increase at frame {back[0] + 1} "
                          f"({time[back[0]]} then {time[back[0] + 1]} s): damaged flight file")
    return time


def _rate(path, h5):
    """Refuse a frame rate (root attribute, or the header's) that is no positive number:
    every reader divides by it."""
    rate = h5.attrs.get("rate_hz")
    if rate is None:
        try:
            header = json.loads(_text(h5.attrs.get("header_json")) or "{}")
        except (TypeError, ValueError):
            header = {}
        rate = header.get("rate_hz") if isinstance(header, dict) else None
    if rate is None:
        return
    try:
        ok = float(np.asarray(rate).ravel()[0]) > 0 and np.isfinite(float(rate))
    except (TypeError, ValueError, IndexError):
        ok = False
    if not ok:
        raise FormatError(f"{path}: rate_hz is {_text(rate)!r}, not a frame rate: damaged "
                          "flight file")


# root attributes the readers take as whole numbers, and the start time as a date
_WHOLE = ("logger_id", "flight", "frames", "first_frame", "lost_frames")


def _clean(attrs):
    """The root attributes without values a reader would trip over (a damaged start
    time, a frame count that is no number): those are left out, as if unknown."""
    for key in _WHOLE:
        try:
            if key in attrs and float(attrs[key]) != int(attrs[key]):
                del attrs[key]
        except (TypeError, ValueError, OverflowError):
            del attrs[key]
    start = attrs.get("start_time_unix")
    try:
        if start is not None and not 0 <= float(start) <= MAX_UNIX:
            del attrs["start_time_unix"]
    except (TypeError, ValueError):
        del attrs["start_time_unix"]
    return attrs


def check_flight(path):
    """Refuse (FormatError, BusyError: one line) a flight file whose time axis
    load_flight would refuse (NaN, backwards, no frames), reading only that: for
    commands that read the file their own way (which then say what a file that is no
    HDF5 at all is)."""
    try:
        h5 = _open(path)
    except FormatError:
        return
    with h5:
        _time(path, h5)
        _rate(path, h5)


def load_flight(path):
    """Read a ledl flight HDF5 file; FormatError when it is not one (a damaged one:
    time not finite or not increasing, no frames, a dataset HDF5 cannot read)."""
    path = Path(path)
    with _open(path) as h5:
        try:
            return _load(path, h5)
        except (KeyError, OSError, RuntimeError) as exc:  # broken links, damaged headers
            raise FormatError(f"{path}: damaged flight file ({exc})") from None


def _load(path, h5):
    """The FlightData of an open, time-checked file."""
    time = _time(path, h5)
    _rate(path, h5)
    n = len(time)
    attrs = _clean(_attrs(h5))
    fl = FlightData(path, time, {}, {}, {}, np.zeros(0), np.zeros((0, 2)), attrs)
    for name, d in h5.items():
        if not hasattr(d, "shape"):
            fl.groups += [f"{name}/{k}" for k in d] if hasattr(d, "keys") else []
            continue
        if not _is_channel(name, d, n):
            continue
        a = _attrs(d)
        raw, fl.channels[name] = _values(path, d)
        # no units: counts when integer (files from before calibration), else unknown
        fl.units[name] = str(a.get("units") or ("count" if raw.dtype.kind == "i"
                                                else "unknown"))
        fl.axes[name] = _axis(a)
        fl.long_names[name] = str(a.get("long_name") or name)
        fl.calibrations[name] = str(a.get("calibration") or "")
        fl.calibration_dates[name] = str(a.get("calibration_date") or "")
        twin = _column(h5, name + "_counts", n)
        if twin is not None:
            fl.counts[name] = _read(path, twin)
        elif fl.units[name] in ("count", "counts", "1") and raw.dtype.kind == "i":
            fl.counts[name] = raw
    fl.marks = _marks(path, h5, time)
    fl.gaps, fl.gap_causes = _gaps(path, h5, fl.rate_hz, time[-1] - time[0])
    fl.manoeuvres = _manoeuvres(path, h5, time)
    return fl

