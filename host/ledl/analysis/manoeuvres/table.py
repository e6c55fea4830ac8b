"""A flight's manoeuvres, judged, and their table in the flight's HDF5 file.

    manoeuvre               index dimension scale
    manoeuvre_start_time    s, on the flight's time axis
    manoeuvre_end_time      s
    manoeuvre_type          string (rudder_doublet, elevator_sweep, steady_turn, ...)
    manoeuvre_verdict       string: estimation, qualitative, refly
    manoeuvre_inputs        string: the controls used, comma separated
    manoeuvre_reasons       string: why, "; " separated

like the gap and mark tables (docs/HOST.md). Written atomically: a copy of the file
gains the table and replaces it, so a crash leaves the old file whole.
"""
import os
import shutil
from pathlib import Path

import numpy as np

from ..flightdata import FlightData, load_flight
from .find import find_manoeuvres
from .verdicts import judge_all

COLUMNS = ("manoeuvre", "manoeuvre_start_time", "manoeuvre_end_time", "manoeuvre_type",
           "manoeuvre_verdict", "manoeuvre_inputs", "manoeuvre_reasons")


def analyse(fl):
    """Found and judged manoeuvres of a FlightData (or of the flight file at that path)."""
    if not isinstance(fl, FlightData):
        fl = load_flight(fl)
    found = find_manoeuvres(fl.time, fl.channels, fl.units, fl.marks, fl.axes, fl.rate_hz)
    return judge_all(fl, found)


def _strings(h5, name, values, attrs):
    import h5py

    d = h5.create_dataset(name, data=np.array(values, dtype=object),
                          dtype=h5py.string_dtype(), maxshape=(None,))
    for k, v in attrs.items():
        d.attrs[k] = v
    return d


def _write(h5, manoeuvres):
    for name in COLUMNS:
        if name in h5:
            del h5[name]
    n = len(manoeuvres)
    scale = h5.create_dataset("manoeuvre", data=np.arange(n, dtype=np.int32), maxshape=(None,))
    scale.attrs["long_name"] = "manoeuvre number"
    scale.make_scale("manoeuvre")
    cols = [
        (h5.create_dataset("manoeuvre_start_time", data=np.array([m.start for m in manoeuvres],
                                                                  float), maxshape=(None,)),
         dict(long_name="start of the manoeuvre's input (or the pilot's mark)", units="s")),
        (h5.create_dataset("manoeuvre_end_time", data=np.array([m.end for m in manoeuvres],
                                                                float), maxshape=(None,)),
         dict(long_name="end of the manoeuvre's input", units="s")),
        (_strings(h5, "manoeuvre_type", [m.type for m in manoeuvres], {}),
         dict(long_name="kind of manoeuvre")),
        (_strings(h5, "manoeuvre_verdict", [m.verdict for m in manoeuvres], {}),
         dict(long_name="usable for: estimation, qualitative (look only), refly")),
        (_strings(h5, "manoeuvre_inputs", [",".join(m.inputs) for m in manoeuvres], {}),
         dict(long_name="control inputs used")),
        (_strings(h5, "manoeuvre_reasons", ["; ".join(m.reasons) for m in manoeuvres], {}),
         dict(long_name="why the verdict")),
    ]
    for d, attrs in cols:
        for k, v in attrs.items():
            d.attrs[k] = v
        d.dims[0].attach_scale(scale)


def write_manoeuvre_table(path, manoeuvres):
    """Put the manoeuvre table into an existing flight file (replacing one there)."""
    import h5py

    path = Path(path)
    tmp = path.with_name(f".{path.name}.manoeuvres.tmp")
    shutil.copyfile(path, tmp)
    try:
        with h5py.File(tmp, "r+") as h5:
            _write(h5, manoeuvres)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path


def annotate(path):
    """Find and judge the manoeuvres of the flight file at `path` and store the table
    in it (the hook convert calls after writing a flight). Returns the manoeuvres."""
    fl = load_flight(path)
    found = analyse(fl)
    write_manoeuvre_table(path, found)
    return found
