"""`ledl calibrate`'s job: a calibration recording and the crew's sheet -> fitted entries
added to the logger's calibration file (older entries kept; a refit of the same flight
replaces its own entries)."""
import dataclasses
import datetime as dt
from pathlib import Path

import numpy as np

from ...errors import CalibrationError, FitRefused
from . import file as calfile
from . import fit as calfit

# units for --channel/--points without --units, when no earlier calibration says
DEFAULT_UNITS = {"rwing": "N m", "lwing": "N m", "tail_up": "N m", "tail_side": "N m",
                 "gyro1": "deg/s", "gyro2": "deg/s", "accel1": "g", "accel2": "g",
                 "elevator": "deg", "rudder": "deg", "aileron": "deg", "alpha": "deg",
                 "beta": "deg", "airspeed": "m/s", "vref": "V", "spare": "V"}


@dataclasses.dataclass
class Outcome:
    path: Path                 # the calibration file written (None: nothing written)
    fits: list                 # calfit.Fit of the accepted channels
    refused: list              # reasons, one line each
    date: dt.datetime
    notes: list


def target(flight_path, out=None):
    """Where the entries go: --out, else calibration.toml in the flight's logger folder."""
    return Path(out) if out else Path(flight_path).parent / calfile.FILE_NAME


def _rising(entry):
    """The sense of an entry: True when its value rises with the counts."""
    if entry.conversion == "table":
        c, v = entry.table_counts, entry.table_values
        return (v[-1] - v[0]) * (c[-1] - c[0]) > 0
    mid = np.polynomial.polynomial.polyder(entry.coefficients)
    return float(np.polynomial.polynomial.polyval(2048.0, mid)) > 0


def _marks_for(ch, rec):
    calfit.check_points(ch)
    if ch.marks is not None:
        return list(ch.marks)
    have = sorted(rec.marks)
    if len(have) != len(ch.values):
        raise FitRefused(f"{ch.name}: {len(ch.values)} points but the recording has "
                         f"{len(have)} marks: say which with --marks (or marks = [...] on "
                         "the sheet)")
    return have


def calibrate(flight_path, sheet, out=None, now=None):
    """Fit every channel of `sheet` (calsheet.Sheet) on the recording; write the
    accepted ones. Returns an Outcome; refusals are in it, not raised."""
    rec = calfit.read_recording(flight_path)
    rec.reference_channel = sheet.reference_channel
    if sheet.logger_id is not None and rec.logger_id is not None \
            and sheet.logger_id != rec.logger_id:
        raise CalibrationError(f"the sheet is for logger {sheet.logger_id}, "
                               f"{flight_path} is logger {rec.logger_id}'s")
    path = target(flight_path, out)
    cal = calfile.read(path) if path.exists() else calfile.CalFile(
        {}, rec.logger_id, sheet.reference_channel)
    if cal.logger_id is not None and rec.logger_id is not None \
            and cal.logger_id != rec.logger_id:
        raise CalibrationError(f"{path} is logger {cal.logger_id}'s calibration, "
                               f"{flight_path} is logger {rec.logger_id}'s")
    notes = []
    if rec.start_time is not None:
        when = dt.datetime.fromtimestamp(rec.start_time, dt.timezone.utc).replace(microsecond=0)
    else:
        when = (now or dt.datetime.now(dt.timezone.utc)).replace(microsecond=0)
        notes.append("flight start time unknown: entries dated now")
    fits, refused, entries = [], [], []
    for name, ch in sheet.channels.items():
        try:
            if name not in rec.counts:
                raise FitRefused(f"{name}: no such channel in counts in {flight_path} "
                                 f"(channels: {', '.join(rec.counts) or 'none'})")
            prev = cal.entries.get(name, [])
            fit = calfit.fit_channel(rec, ch, _marks_for(ch, rec),
                                     _rising(prev[-1]) if prev else None)
        except FitRefused as exc:
            refused.append(str(exc))
            continue
        fits.append(fit)
        entries.append(calfit.entry(fit, ch, rec, when, "; ".join(notes)))
    if not entries:
        return Outcome(None, fits, refused, when, notes)
    calfile.add_entries(path, entries, rec.logger_id, sheet.reference_channel)
    return Outcome(path, fits, refused, when, notes)
