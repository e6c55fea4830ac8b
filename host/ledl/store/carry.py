"""A flight file convert is about to rewrite: what it holds, and what other commands
added to it (the `estimate/` groups of `ledl estimate`, the manoeuvre table, root
attributes a person set: tags), carried into the new file when the data it was made
from are unchanged. Convert never replaces a flight by one with fewer frames of data.
"""
import dataclasses

import numpy as np

from .. import formats as f

# root attributes hdf5.write_flight owns: the new file's say, never carried over
OWN_ATTRS = {"Conventions", "title", "source", "history", "logger_id", "firmware",
             "format_version", "flight", "notes", "start_time", "start_time_unix",
             "rate_hz", "first_frame", "frames", "lost_frames", "ended_cleanly",
             "header_lost", "header_json", "ledl_source_digest", "calibration_file",
             "calibration_notes"}
TABLES = ("gap", "mark")  # index tables the conversion writes (with their columns)
_DIM_ATTRS = ("DIMENSION_LIST", "REFERENCE_LIST", "CLASS", "NAME")


@dataclasses.dataclass
class OldFlight:
    """What an existing flight file holds, read before it is replaced."""
    made_by_ledl: bool      # it carries ledl's digest: ledl made it from a dump
    logger_id: int
    flight: int
    frames: int
    data_frames: int        # frames that hold data (not in a gap)


def data_frames(flight):
    """Frames of a decoded flight that hold data (a gap's frames do not)."""
    return int(flight.n_frames - sum(g.frames for g in flight.gaps))


def _int(value):
    try:
        return int(value)
    except (TypeError, ValueError):
        return None


def read_old(path):
    """OldFlight of the file at `path`, or None when it is no HDF5 file ledl can read."""
    import h5py

    try:
        with h5py.File(path, "r") as h5:
            a = h5.attrs
            frames = int(a.get("frames", len(h5["time"]) if "time" in h5 else 0))
            gaps = h5["gap_frames"][...] if "gap_frames" in h5 else np.zeros(0)
            return OldFlight("ledl_source_digest" in a, _int(a.get("logger_id")),
                             _int(a.get("flight")), frames, int(frames - np.sum(gaps)))
    except (OSError, KeyError, TypeError, ValueError):
        return None


def _old_counts(old, name):
    for key in (name + "_counts", name):
        if key in old and getattr(old[key], "dtype", None) is not None \
                and old[key].dtype.kind == "i" and old[key].ndim == 1:
            return old[key][...]
    return None


def same_data(old, flight, names):
    """True when every frame the old file (an open h5py File) holds data for is in
    `flight` unchanged (the new conversion only adds: more frames, a filled gap), its
    marks too."""
    first = int(old.attrs.get("first_frame", 0))
    offset = first - int(flight.start_frame)
    for i, name in enumerate(names):
        counts = _old_counts(old, name)
        if counts is None:
            return False
        if offset < 0 or offset + len(counts) > flight.n_frames:
            return False
        new = flight.samples[offset:offset + len(counts), i]
        held = counts != f.FILL_VALUE
        if not np.array_equal(new[held], counts[held]):
            return False
    if "mark_frame" in old:
        new_marks = {int(m.frame) for m in flight.marks}
        if not {int(x) for x in old["mark_frame"][...]} <= new_marks:
            return False
    return True


def _copy_dataset(old, new, name):
    """A dataset copied without its dimension-scale references (they name objects of
    the old file); returns the scale it was attached to, if any."""
    d = old[name]
    out = new.create_dataset(name, data=d[...], dtype=d.dtype,
                             maxshape=d.maxshape if d.chunks else None)
    for key, value in d.attrs.items():
        if key not in _DIM_ATTRS:
            out.attrs[key] = value
    if d.attrs.get("CLASS") == b"DIMENSION_SCALE":
        out.make_scale(name)
        return None
    return d.dims[0].keys()[0] if d.ndim == 1 and len(d.dims[0]) else None


def extras(old, names):
    """Top-level names of `old` (an open h5py File) that the conversion of a flight
    with these channel names does not write: what other commands added."""
    owned = {"time", *names, *(n + "_counts" for n in names)}
    return [n for n in old if n not in owned and n.split("_")[0] not in TABLES]


def carry(old, new, names):
    """Copy into `new` (an open h5py File, the rewritten flight) what `old` holds
    beyond the conversion's own content: groups whole, datasets with their scales
    re-attached, root attributes outside OWN_ATTRS. Returns the names carried."""
    import h5py

    carried, attach = [], []
    for name in extras(old, names):
        if name in new:
            continue
        if isinstance(old[name], h5py.Group):
            old.copy(old[name], new, name)
        else:
            scale = _copy_dataset(old, new, name)
            if scale:
                attach.append((name, scale))
        carried.append(name)
    for name, scale in attach:
        if scale in new:
            new[name].dims[0].attach_scale(new[scale])
    for key, value in old.attrs.items():
        if key not in OWN_ATTRS and key not in new.attrs:
            new.attrs[key] = value
            carried.append(f"@{key}")
    return carried
