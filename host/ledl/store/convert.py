"""Dump -> outputs under OUT/<logger-id>/ (one HDF5 per flight, Intel HEX of the memory).

    logger-<id>.dump    the raw dump (copied there if it lives elsewhere)
    flight-<NNN>.h5     one per flight
    logger-<id>.hex     the downloaded memory image
"""
import dataclasses
import hashlib
import json
import shutil
from pathlib import Path

from .atomic import check_writable
from .dump import dump_path, logger_dir
from .verify import assess, load
from ..errors import DumpError

# What to do with outputs already there (without force): ERROR refuses before writing
# anything, KEEP leaves them, UPDATE rewrites those that ledl made from this logger's
# dump when the dump now holds more (the dump is append-only, so nothing is lost).
ERROR, KEEP, UPDATE = "error", "keep", "update"
WRITTEN, UPDATED, UP_TO_DATE, KEPT = "written", "updated", "up to date", "kept"


@dataclasses.dataclass
class FlightReport:
    number: int
    path: Path
    written: bool  # False: an existing file was kept
    action: str  # WRITTEN, UPDATED, UP_TO_DATE or KEPT
    start_time: float  # Unix seconds, None when unknown
    duration_s: float
    frames: int
    gaps: int
    lost_frames: int
    marks: int
    pages: int
    damaged_pages: int
    header_lost: bool
    ended: bool


@dataclasses.dataclass
class ConvertReport:
    logger_id: int
    out_dir: Path
    dump_path: Path
    flights: list
    hex_path: Path
    hex_written: bool
    hex_action: str
    torn: str  # one line on the dump's damage, "" if intact
    damaged: list  # DamagedPage entries, all flights
    problems: list
    check: object = None  # verify.DumpCheck: what damage in the dump cost


def flight_report(flight, path, action):
    return FlightReport(
        number=flight.number, path=path, written=action in (WRITTEN, UPDATED), action=action,
        start_time=flight.start_time,
        duration_s=flight.duration_s, frames=flight.n_frames, gaps=len(flight.gaps),
        lost_frames=flight.lost_frames(), marks=len(flight.marks), pages=len(flight.seqs),
        damaged_pages=len(flight.damaged), header_lost=flight.header_lost, ended=flight.ended,
    )


def _place_dump(source, target, force):
    if target.exists() and target.samefile(source):
        return
    if target.exists() and not force and target.read_bytes() != source.read_bytes():
        check_writable(target, force)
    target.parent.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(source, target)


def convert(path, out_dir=None, force=False, existing=ERROR, calibration=None, annotate=None):
    """Convert the dump at `path`.

    out_dir: outputs go to OUT_DIR/<logger-id>/; default: the dump's own directory.
    force: overwrite existing outputs. existing: without force, ERROR (raise
    OutputExistsError before writing anything), KEEP (leave those files, report them) or
    UPDATE (rewrite what ledl made from less of this dump; see above).
    calibration: None (counts only), or a look-up (folder, logger id, flight, dataset
    names) -> FlightCalibration or None (ledl.analysis.calibration.convert.finder): calibrated
    channels are written in engineering units. What a flight was calibrated with is part
    of its digest, so a download after a new calibration rewrites the flight.
    annotate: None, or a function called with each flight file written
    (ledl.analysis.manoeuvres.table.annotate adds the manoeuvre table).
    """
    from .hdf5 import channel_names, write_flight  # h5py and bincopy only when converting
    from .ihex import write_hex

    path = Path(path)
    dump, flights, damaged = load(path)
    if not dump.records:
        why = f" ({dump.torn})" if dump.torn else ""
        raise DumpError(f"{path}: dump holds no intact record{why}")
    target_dir = logger_dir(out_dir, dump.logger_id) if out_dir else path.parent
    targets = {fl.number: target_dir / f"flight-{fl.number:03d}.h5" for fl in flights}
    hex_path = target_dir / f"logger-{dump.logger_id}.hex"
    if not force and existing == ERROR:
        for target in [*targets.values(), hex_path]:
            check_writable(target, force)
    if out_dir:
        _place_dump(path, dump_path(out_dir, dump.logger_id), force)
    reports, notes = [], []
    for fl in flights:
        target = targets[fl.number]
        cal = calibration(target_dir, dump.logger_id, fl, channel_names(fl.channels)) \
            if calibration else None
        cal = cal if cal is not None and cal.channels else None
        digest = flight_digest(fl)
        if cal is not None:
            digest = hashlib.sha256((digest + cal.digest()).encode()).hexdigest()
            notes += [f"flight {fl.number}: calibration: {n}" for n in cal.notes]
        action = _decide(target, force, existing, lambda: _h5_made_from(target, dump.logger_id,
                                                                      fl.number, digest))
        if action in (WRITTEN, UPDATED):
            write_flight(target, fl, dump.logger_id, force=True, source_digest=digest,
                         calibration=cal)
            if annotate:
                annotate(target)
        reports.append(flight_report(fl, target, action))
    image = dump.memory_image()
    hex_action = _decide(hex_path, force, existing, lambda: _hex_grown_from(hex_path, image))
    if hex_action in (WRITTEN, UPDATED):
        write_hex(hex_path, image, force=True)
    problems = [f"flight {fl.number}: {p}" for fl in flights for p in fl.problems] + notes
    problems += [f"{r.path} exists and was not made by ledl from this dump; kept "
                 "(--force overwrites)" for r in reports if r.action == KEPT
                 and existing == UPDATE]
    return ConvertReport(dump.logger_id, target_dir, path, reports, hex_path,
                         hex_action in (WRITTEN, UPDATED), hex_action, dump.torn, damaged,
                         problems, assess(dump, flights))


def flight_digest(flight):
    """A digest of everything a flight's HDF5 is made of, stored in the file, so that an
    incremental download can tell an outdated output from an up-to-date one."""
    h = hashlib.sha256(flight.samples.tobytes())
    h.update(json.dumps([flight.header, flight.start_frame, repr(flight.gaps),
                         repr(flight.marks), flight.ended, flight.seqs], default=str).encode())
    return h.hexdigest()


def _decide(target, force, existing, ours):
    """What to do with `target`. ours() -> UP_TO_DATE, UPDATED (ledl made it from less of
    this dump) or KEPT (not ledl's, or from other data)."""
    if force or not target.exists():
        return WRITTEN
    if existing != UPDATE:
        return KEPT
    return ours()


def _h5_made_from(path, logger_id, number, digest):
    import h5py

    try:
        with h5py.File(path, "r") as h5:
            attrs = dict(h5.attrs)
    except OSError:
        return KEPT  # not an HDF5 file: somebody else's
    if attrs.get("ledl_source_digest") == digest:
        return UP_TO_DATE
    made_here = "ledl_source_digest" in attrs and attrs.get("logger_id") == logger_id \
        and attrs.get("flight") == number
    return UPDATED if made_here else KEPT


def _hex_grown_from(path, image):
    """UPDATED when every byte of the existing HEX file is in the new image unchanged."""
    import bincopy

    from .ihex import memory_binfile

    old = bincopy.BinFile()
    try:
        old.add_ihex_file(str(path))
    except (bincopy.Error, UnicodeDecodeError, ValueError):
        return KEPT
    new = memory_binfile(image)
    if old.as_ihex() == new.as_ihex():
        return UP_TO_DATE
    for segment in old.segments:
        if new[segment.minimum_address:segment.maximum_address] != segment.data:
            return KEPT
    return UPDATED
