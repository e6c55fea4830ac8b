"""CSV export of a flight file for people who open data in a spreadsheet (`ledl export`).

One row per frame: `time [UTC]` (ISO 8601, milliseconds, when the flight's start time is
known), `time [s]` since the start, then every channel as `name [unit]` in the file's
units (engineering units where calibrated, else counts). Missing frames (gaps) are empty
cells. With manoeuvres in the file (manoeuvre_start_time/_end_time/_type, issue 13),
`rows_per_manoeuvre` gives the rows of each.
"""
import csv
import datetime as dt
import io

import numpy as np

from ..vocab import MAX_UNIX


def table(fl):
    """(header names, time, columns, start time Unix or None, manoeuvres) of a flight
    read by ledl.analysis.flightdata.load_flight (an object with time, channels, units,
    attrs and manoeuvres): the one flight reader, so that a damaged file is refused the
    same way by every command."""
    names = [f"{name} [{fl.units[name]}]" for name in fl.channels]
    try:
        start = float(fl.attrs.get("start_time_unix"))
    except (TypeError, ValueError):
        start = None
    if start is not None and not (np.isfinite(start) and 0 <= start <= MAX_UNIX):
        start = None  # not a time a calendar can show: the UTC column is left out
    m = fl.manoeuvres
    man = [(float(t0), float(t1), str(kind)) for t0, t1, kind in
           zip(m.get("manoeuvre_start_time", ()), m.get("manoeuvre_end_time", ()),
               m.get("manoeuvre_type", ()))]
    return names, fl.time, list(fl.channels.values()), start, man


def csv_text(names, time, cols, start, rows=None):
    """The CSV text (rows: a boolean selection of frames, default all)."""
    rows = np.ones(len(time), bool) if rows is None else rows
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    head = (["time [UTC]"] if start is not None else []) + ["time [s]"] + names
    w.writerow(head)
    for i in np.flatnonzero(rows):
        row = []
        if start is not None:
            row.append(_iso(start + time[i]))
        row.append(f"{time[i]:.3f}")
        row += ["" if not np.isfinite(c[i]) else f"{c[i]:.6g}" for c in cols]
        w.writerow(row)
    return out.getvalue()


def _iso(t):
    try:
        when = dt.datetime.fromtimestamp(t, dt.timezone.utc)
    except (ValueError, OverflowError, OSError):
        return ""  # beyond the calendar
    return when.isoformat(timespec="milliseconds").replace("+00:00", "Z")


def rows_per_manoeuvre(time, manoeuvres):
    """[(index, type, selection)] of the frames of each manoeuvre."""
    return [(i, kind, (time >= t0) & (time <= t1))
            for i, (t0, t1, kind) in enumerate(manoeuvres)]
