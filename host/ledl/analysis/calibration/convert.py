"""Engineering units: counts -> values with a channel's calibration entry (calfile.py).

Pure functions over numpy arrays: `convert(entry, counts, vref)` applies one entry (the
ratiometric correction first, then the polynomial or the table); `in_force(entries,
when)` picks the entry a flight uses; `for_flight(calfile, start_time)` makes what
store/hdf5.py writes a flight with (`FlightCalibration`), and `finder(explicit)` the
callable store/convert.py asks for each logger folder's calibration, so that the store
never imports this package.
"""
import dataclasses
import datetime as dt
import hashlib
from pathlib import Path

import numpy as np

from . import file as calfile

SMOOTH_S = 1.0      # the reference channel is averaged over this (its drift is slow)


def smooth_reference(vref, rate_hz, seconds=SMOOTH_S):
    """Centred moving mean of the reference channel's counts, NaN (gaps) ignored."""
    x = np.asarray(vref, float)
    n = max(1, int(round(seconds * rate_hz)))
    ok = np.isfinite(x)
    kernel = np.ones(n)
    num = np.convolve(np.where(ok, x, 0.0), kernel, mode="same")
    den = np.convolve(ok.astype(float), kernel, mode="same")
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(den > 0, num / np.maximum(den, 1), np.nan)


def ratiometric(entry, counts, vref):
    """Counts as they would read with the reference channel at its calibration value."""
    if not entry.ratiometric:
        return np.asarray(counts, float)
    if vref is None:
        raise ValueError("no reference channel")
    return np.asarray(counts, float) * (entry.vref_counts / np.asarray(vref, float))


def _table(entry, x):
    c, v = np.asarray(entry.table_counts), np.asarray(entry.table_values)
    if c[0] > c[-1]:
        c, v = c[::-1], v[::-1]
    out = np.interp(x, c, v)
    lo, hi = x < c[0], x > c[-1]     # beyond the table: its end segments extended
    out[lo] = v[0] + (x[lo] - c[0]) * (v[1] - v[0]) / (c[1] - c[0])
    out[hi] = v[-1] + (x[hi] - c[-1]) * (v[-1] - v[-2]) / (c[-1] - c[-2])
    return out


def counts_to_value(entry, x):
    """The entry's conversion of (corrected) counts x, float array."""
    x = np.asarray(x, float)
    if entry.conversion == "table":
        return _table(entry, x)
    return np.polynomial.polynomial.polyval(x, entry.coefficients)


def convert(entry, counts, vref=None):
    """Engineering values of raw counts (float, NaN where counts are NaN); vref: the
    reference channel's smoothed counts, for a ratiometric entry."""
    return counts_to_value(entry, ratiometric(entry, counts, vref))


def in_force(entries, when):
    """(entry, note) a flight starting at `when` (aware datetime, None: unknown) uses:
    the latest entry dated on or before it; with none, the earliest one (a calibration
    made after the flight, said so in the note); (None, note) when there are none."""
    if not entries:
        return None, "no calibration"
    entries = sorted(entries, key=lambda e: e.date)
    if when is None:
        return entries[-1], "flight start time unknown: latest entry used"
    before = [e for e in entries if e.date <= when]
    if before:
        return before[-1], ""
    return entries[0], (f"no entry in force on {when.date().isoformat()}: the first, "
                        f"dated {entries[0].date_text} (after the flight), used")


@dataclasses.dataclass
class Applied:
    entry: calfile.Entry
    note: str

    def text(self):
        """The HDF5 `calibration` attribute: which entry, from where, and any note."""
        e = self.entry
        out = f"{e.date_text} {e.conversion}"
        if e.method:
            out += f": {e.method}"
        return out + (f" ({self.note})" if self.note else "")


@dataclasses.dataclass
class FlightCalibration:
    """What one flight is written with: channel -> Applied, the reference channel."""
    source: str
    channels: dict
    reference_channel: str = "vref"
    notes: list = dataclasses.field(default_factory=list)

    def digest(self):
        h = hashlib.sha256(self.reference_channel.encode())
        for name in sorted(self.channels):
            a = self.channels[name]
            h.update(repr((name, dataclasses.astuple(a.entry), a.note)).encode())
        return h.hexdigest()

    def convert(self, name, counts, vref):
        return convert(self.channels[name].entry, counts, vref)

    def needs_reference(self, name):
        return self.channels[name].entry.ratiometric

    def reference(self, counts, rate_hz):
        return smooth_reference(counts, rate_hz)


def for_flight(cal, start_time, source="", channel_names=None):
    """FlightCalibration of a flight starting at `start_time` (Unix s, None: unknown)."""
    when = None if start_time is None else dt.datetime.fromtimestamp(
        float(start_time), dt.timezone.utc)
    out = FlightCalibration(str(source), {}, cal.reference_channel)
    for name, entries in cal.entries.items():
        if channel_names is not None and name not in channel_names:
            continue
        entry, note = in_force(entries, when)
        if entry is not None:
            out.channels[name] = Applied(entry, note)
            if note and note not in out.notes:
                out.notes.append(note)
    if channel_names is not None:
        missing = [n for n in out.channels if out.channels[n].entry.ratiometric
                   and cal.reference_channel not in channel_names]
        for n in missing:
            del out.channels[n]
            out.notes.append(f"{n}: ratiometric but the flight has no "
                             f"{cal.reference_channel} channel; left in counts")
    return out


def finder(explicit=None):
    """store.convert's calibration look-up: (logger folder, logger id, flight) ->
    FlightCalibration or None. explicit: a calibration file to use instead of the
    folder's calibration.toml (read once; a wrong logger id in it is an error)."""
    fixed = calfile.read(explicit) if explicit else None

    def find(folder, logger_id, flight, channel_names):
        path = Path(explicit) if explicit else Path(folder) / calfile.FILE_NAME
        if fixed is None and not path.exists():
            return None
        cal = fixed or calfile.read(path)
        if cal.logger_id is not None and logger_id is not None and \
                cal.logger_id != logger_id:
            raise calfile.CalibrationError(f"{path} is logger {cal.logger_id}'s calibration,"
                                           f" not logger {logger_id}'s")
        if not flight.header_lost:  # without its header a flight's channels are chNN
            calfile.check_channels(cal, channel_names, path, flight.number)
        return for_flight(cal, flight.start_time, path, channel_names)

    return find
