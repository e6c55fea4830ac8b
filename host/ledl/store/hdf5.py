"""One HDF5 file per flight, readable by xarray with a real time axis (REFERENCE.md §7).

Layout (all 1-D, fletcher32-checksummed so a corrupted chunk fails loudly):
  time             float64 seconds since the flight's frame 0, a dimension scale (CF attrs)
  <channel> ...    on `time`, in channel-table order (track_order=True): float64 in
                   engineering units when the channel has a calibration (attrs units,
                   calibration, calibration_coefficients, ...), its raw int16 ADC counts
                   then kept as <channel>_counts; else the int16 counts, units "count"
  gap              index dimension scale; gap_start_frame, gap_frames, gap_start_time,
                   gap_cause (CF flags) on it
  mark             index dimension scale; mark_frame, mark_time, mark_source, mark_number
"""
import io
import json
import re

import h5py
import numpy as np

from .. import formats as f
from . import guard
from .atomic import atomic_path
from .decode import LOST, NOT_SAMPLED, iso_time

RESERVED_NAMES = {"time", "gap", "mark", "manoeuvre"}
COUNTS_SUFFIX = "_counts"  # the raw counts of a calibrated channel
GAP_CAUSES = {LOST: 1, NOT_SAMPLED: 2}
_NAME_OK = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")


def channel_names(channels):
    """Dataset names: the channel's name when usable and unique, else chNN."""
    names, seen = [], set()
    for i, ch in enumerate(channels):
        name = str(ch.get("name") or "")
        bad = not _NAME_OK.match(name) or name in seen or name.split("_")[0] in RESERVED_NAMES \
            or name.endswith(COUNTS_SUFFIX)
        name = f"ch{i:02d}" if bad else name
        seen.add(name)
        names.append(name)
    return names


def _dataset(parent, name, data, **kw):
    data = np.asarray(data)
    maxshape = (None,) if data.size == 0 else None  # chunking (for fletcher32) needs size
    return parent.create_dataset(name, data=data, fletcher32=True, maxshape=maxshape, **kw)


def _attrs(obj, **attrs):
    for key, value in attrs.items():
        if value is None:
            continue
        obj.attrs[key] = value


def _write_time(h5, flight):
    start = flight.start_time
    t = _dataset(h5, "time", flight.times())
    units = f"seconds since {iso_time(start)}" if start is not None else "s"
    _attrs(t, units=units, standard_name="time", long_name="time since flight start",
           axis="T", calendar="standard")
    t.make_scale("time")
    return t


def _channel_attrs(flight, ch, column):
    header = flight.header or {}
    filt = header.get("filter") or {}
    valid = column[column != f.FILL_VALUE]
    delay = filt.get("delay_s")
    oversample = header.get("oversample")
    return dict(
        units="count",
        long_name=ch.get("desc") or ch.get("name") or "",
        sensor_axis=ch.get("axis") or "none",
        adc_input=ch.get("input"),
        sample_rate_hz=float(flight.rate_hz),
        filter_cutoff_hz=filt.get("cutoff_hz"),
        filter_delay_s=delay,
        TimeLag=None if delay is None else delay * 1000.0,  # NCAR: milliseconds
        TimeLagUnits=None if delay is None else "milliseconds",
        SampledRate=None if oversample is None else float(flight.rate_hz * oversample),
        actual_range=np.array([valid.min(), valid.max()], np.int16) if valid.size else None,
        _FillValue=np.int16(f.FILL_VALUE),
    )


def _write_channels(h5, flight, time_scale, calibration):
    """calibration: None, or an object with `channels` (name -> Applied: .entry,
    .text()), `reference_channel`, `convert(name, counts, vref)` and
    `needs_reference(name)`, `reference(counts, rate_hz)` (the reference channel as
    the ratiometric correction uses it) (ledl.analysis.calibration.convert.FlightCalibration)."""
    names = channel_names(flight.channels)
    cal = calibration.channels if calibration is not None else {}
    vref = None
    ref = getattr(calibration, "reference_channel", None)
    for i, (name, ch) in enumerate(zip(names, flight.channels)):
        column = np.ascontiguousarray(flight.samples[:, i])
        attrs = _channel_attrs(flight, ch, column)
        if name not in cal:
            attrs["calibration"] = "none: raw ADC counts"
            d = _dataset(h5, name, column, fillvalue=np.int16(f.FILL_VALUE))
            _attrs(d, **attrs)
            d.dims[0].attach_scale(time_scale)
            continue
        twin = name + COUNTS_SUFFIX
        if vref is None and calibration.needs_reference(name):
            vref = calibration.reference(_as_float(flight.samples[:, names.index(ref)]),
                                         flight.rate_hz)
        values = calibration.convert(name, _as_float(column), vref)
        d = _dataset(h5, name, values, fillvalue=np.nan)
        _attrs(d, **_engineering_attrs(attrs, cal[name], values, twin, ref))
        d.dims[0].attach_scale(time_scale)
        d = _dataset(h5, twin, column, fillvalue=np.int16(f.FILL_VALUE))
        _attrs(d, **{**attrs, "long_name": f"{attrs['long_name']} (raw ADC counts)"})
        d.dims[0].attach_scale(time_scale)


def _as_float(column):
    x = column.astype(np.float64)
    x[column == f.FILL_VALUE] = np.nan
    return x


def _engineering_attrs(counts_attrs, applied, values, twin, ref):
    e = applied.entry
    ok = values[np.isfinite(values)]
    keep = {k: counts_attrs.get(k) for k in (
        "long_name", "sensor_axis", "adc_input", "sample_rate_hz", "filter_cutoff_hz",
        "filter_delay_s", "TimeLag", "TimeLagUnits", "SampledRate")}
    coeffs = np.array(e.table_counts + e.table_values if e.conversion == "table"
                      else e.coefficients, np.float64)
    attrs = dict(
        keep, units=e.units, calibration=applied.text(), calibration_date=e.date_text,
        calibration_conversion=e.conversion, calibration_coefficients=coeffs,
        CalibrationCoefficients=coeffs if e.conversion != "table" else None,  # NCAR
        calibration_sensor=e.sensor or None, calibration_serial=e.serial or None,
        calibration_ratiometric=f"counts * {e.vref_counts!r} / {ref} (1 s mean)"
        if e.ratiometric else None,
        valid_range=np.array(e.valid_range, np.float64) if e.valid_range else None,
        actual_range=np.array([ok.min(), ok.max()]) if ok.size else None,
        ancillary_variables=twin, _FillValue=np.float64(np.nan))
    if e.valid_range and ok.size:
        attrs["samples_outside_valid_range"] = int(
            ((ok < e.valid_range[0]) | (ok > e.valid_range[1])).sum())
    return attrs


def _index_table(h5, dim, columns, attrs):
    n = len(next(iter(columns.values())))
    scale = _dataset(h5, dim, np.arange(n, dtype=np.int32))
    _attrs(scale, long_name=f"{dim} number")
    scale.make_scale(dim)
    for name, values in columns.items():
        d = _dataset(h5, name, values)
        _attrs(d, **attrs.get(name, {}))
        d.dims[0].attach_scale(scale)


def _write_gaps(h5, flight):
    gaps = flight.gaps
    columns = {
        "gap_start_frame": np.array([g.start_frame for g in gaps], np.int64),
        "gap_frames": np.array([g.frames for g in gaps], np.int64),
        "gap_start_time": np.array([g.start_frame / flight.rate_hz for g in gaps], np.float64),
        "gap_cause": np.array([GAP_CAUSES[g.cause] for g in gaps], np.int8),
    }
    attrs = {
        "gap_start_frame": dict(long_name="first missing frame", units="1"),
        "gap_frames": dict(long_name="frames missing", units="1"),
        "gap_start_time": dict(long_name="time of first missing frame", units="s"),
        "gap_cause": dict(long_name="why the frames are missing",
                          flag_values=np.array([1, 2], np.int8),
                          flag_meanings="lost not_sampled"),
    }
    _index_table(h5, "gap", columns, attrs)


def _write_marks(h5, flight):
    marks = flight.marks
    columns = {
        "mark_frame": np.array([m.frame for m in marks], np.int64),
        "mark_time": np.array([m.frame / flight.rate_hz for m in marks], np.float64),
        "mark_source": np.array([m.source for m in marks], np.int8),
        "mark_number": np.array([m.number for m in marks], np.int32),
    }
    attrs = {
        "mark_frame": dict(long_name="frame of the pilot mark", units="1"),
        "mark_time": dict(long_name="time of the pilot mark", units="s"),
        "mark_source": dict(long_name="who made the mark", flag_values=np.array([1, 2], np.int8),
                            flag_meanings="board_button host_command"),
        "mark_number": dict(long_name="mark number within the flight", units="1"),
    }
    _index_table(h5, "mark", columns, attrs)


def _version():
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("ledl")
    except PackageNotFoundError:
        return "unknown"


def _root_attrs(h5, flight, logger_id, source_digest):
    header = flight.header or {}
    start = flight.start_time
    _attrs(
        h5,
        Conventions="CF-1.8",
        title=f"ledl logger {logger_id} flight {flight.number}",
        source="ledl flight-test data logger",
        history=f"converted by ledl {_version()}",
        logger_id=int(logger_id),
        firmware=header.get("fw", "unknown"),
        format_version=int(header.get("format", f.FORMAT_VERSION)),
        flight=int(flight.number),
        notes=header.get("notes", ""),
        start_time=iso_time(start) if start is not None else "unknown",
        start_time_unix=float(start) if start is not None else None,
        rate_hz=float(flight.rate_hz),
        first_frame=int(flight.start_frame),
        frames=int(flight.n_frames),
        lost_frames=int(flight.lost_frames()),
        ended_cleanly=int(flight.ended),
        header_lost=int(flight.header_lost),
        header_json=json.dumps(flight.header) if flight.header is not None else None,
        ledl_source_digest=source_digest,
    )


def _calibration_attrs(h5, calibration):
    if calibration is None:
        _attrs(h5, calibration_file="none: every channel in raw ADC counts")
        return
    _attrs(h5, calibration_file=str(calibration.source) or "given",
           calibration_notes="; ".join(calibration.notes) or None)


def flight_image(flight, logger_id, calibration=None, source_digest=None, keep=None):
    """The bytes of the flight's HDF5 file, made in memory: HDF5 that meets a full disk
    half-way leaves errors at every object it frees (and has crashed the interpreter),
    a plain write of finished bytes fails cleanly. keep: None, or a function called
    with the new file (open) before it is closed, to add what an older file held."""
    buf = io.BytesIO()
    with h5py.File(buf, "w", track_order=True) as h5:
        _root_attrs(h5, flight, logger_id, source_digest)
        _calibration_attrs(h5, calibration)
        scale = _write_time(h5, flight)
        _write_channels(h5, flight, scale, calibration)
        _write_gaps(h5, flight)
        _write_marks(h5, flight)
        if keep is not None:
            keep(h5)
    return buf.getvalue()


# room for the image, the copy a later step (the manoeuvre table) makes of it, and more
SPACE_FACTOR = 3


def write_flight(path, flight, logger_id, force=False, calibration=None, source_digest=None,
                 keep=None, finish=None):
    """Write one flight to `path` atomically; refuses to overwrite unless force=True.

    calibration: None (every channel stays in counts) or a FlightCalibration
    (ledl.analysis.calibration.convert.for_flight): its channels are written in engineering
    units, their raw counts kept as <channel>_counts.
    source_digest: what the file was made from (convert.flight_digest), kept as an
    attribute so that an incremental download knows whether the file is up to date.
    keep: see flight_image. finish: None, or a function called with the temporary
    file's path once it is written, before it replaces `path` (the manoeuvre table).
    """
    image = flight_image(flight, logger_id, calibration, source_digest, keep)
    with atomic_path(path, force, replaces=(guard.FLIGHT,),
                     size=SPACE_FACTOR * len(image)) as tmp:
        tmp.write_bytes(image)
        if finish is not None:
            finish(tmp)
    return path
