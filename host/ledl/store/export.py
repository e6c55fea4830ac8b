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

from ..errors import FormatError


def _text(v):
    return v.decode() if isinstance(v, bytes) else str(v)


def read_table(path):
    """(header, columns as arrays, start time Unix or None, manoeuvres) of a flight."""
    import h5py

    try:
        h5 = h5py.File(path, "r")
    except OSError as exc:
        raise FormatError(f"{path}: not an HDF5 flight file ({exc})") from None
    with h5:
        if "time" not in h5:
            raise FormatError(f"{path}: not a ledl flight file (no time variable)")
        time = h5["time"][:]
        names, cols = [], []
        for name, d in h5.items():
            if name == "time" or name.endswith("_counts") \
                    or getattr(d, "shape", None) != time.shape:
                continue
            x = d[:]
            fill = d.attrs.get("_FillValue")
            x = x.astype(float)
            if fill is not None and np.isfinite(fill):
                x[d[:] == fill] = np.nan
            names.append(f"{name} [{_text(d.attrs.get('units', '1'))}]")
            cols.append(x)
        start = h5.attrs.get("start_time_unix")
        man = []
        if "manoeuvre_start_time" in h5:
            for t0, t1, kind in zip(h5["manoeuvre_start_time"][:], h5["manoeuvre_end_time"][:],
                                    h5["manoeuvre_type"][:]):
                man.append((float(t0), float(t1), _text(kind)))
    return names, time, cols, (None if start is None else float(start)), man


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
    return dt.datetime.fromtimestamp(t, dt.timezone.utc).isoformat(
        timespec="milliseconds").replace("+00:00", "Z")


def rows_per_manoeuvre(time, manoeuvres):
    """[(index, type, selection)] of the frames of each manoeuvre."""
    return [(i, kind, (time >= t0) & (time <= t1))
            for i, (t0, t1, kind) in enumerate(manoeuvres)]
