"""Dump -> outputs under OUT/<logger-id>/ (one HDF5 per flight, Intel HEX of the memory).

    logger-<id>.dump    the raw dump (copied there if it lives elsewhere)
    flight-<NNN>.h5     one per flight
    logger-<id>.hex     the downloaded memory image
"""
import contextlib
import dataclasses
import hashlib
import json
from pathlib import Path

from . import carry, guard
from .atomic import copy_file
from .dump import dump_path, logger_dir, read_dump
from .guard import check_writable
from .lock import FolderLock
from .verify import assess, load
from ..errors import DumpError, LedlError, OverwriteRefused

# What to do with outputs already there (without force): ERROR refuses before writing
# anything, KEEP leaves them, UPDATE rewrites those that ledl made from this logger's
# dump when the dump now holds more (the dump is append-only, so nothing is lost).
ERROR, KEEP, UPDATE = "error", "keep", "update"
WRITTEN, UPDATED, UP_TO_DATE, KEPT = "written", "updated", "up to date", "kept"
KEPT_MORE = "kept (it holds more data than this dump gives)"  # even with force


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
    carried: list = dataclasses.field(default_factory=list)  # kept from the old file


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
    kept_more: list = dataclasses.field(default_factory=list)  # lines: outputs kept
    # because the dump now gives less than they hold (exit DATA_LOST)


def flight_report(flight, path, action, carried=()):
    return FlightReport(
        number=flight.number, path=path, written=action in (WRITTEN, UPDATED), action=action,
        start_time=flight.start_time,
        duration_s=flight.duration_s, frames=flight.n_frames, gaps=len(flight.gaps),
        lost_frames=flight.lost_frames(), marks=len(flight.marks), pages=len(flight.seqs),
        damaged_pages=len(flight.damaged), header_lost=flight.header_lost, ended=flight.ended,
        carried=list(carried))


def _place_dump(source, dump, target, force):
    """Copy the dump into OUT/<id>/; a dump there is replaced only by one that holds
    every intact record it holds (a longer download), never by less, whatever force."""
    if target.exists() and target.samefile(source):
        return
    if target.exists():
        if target.read_bytes() == source.read_bytes():
            return
        ours = {(r.address, r.status, r.data) for r in dump.records}
        theirs = read_dump(target).records
        missing = sum((r.address, r.status, r.data) not in ours for r in theirs)
        if missing:
            raise OverwriteRefused(f"{target} holds {missing} record(s) that {source} "
                                   "lacks; a dump is never replaced by less (convert into "
                                   "another --out, or move it away)")
        check_writable(target, force)
    copy_file(source, target, force=True, replaces=(guard.DUMP,))


def convert(path, out_dir=None, force=False, existing=ERROR, calibration=None, annotate=None):
    """Convert the dump at `path`.

    out_dir: outputs go to OUT_DIR/<logger-id>/; default: the dump's own directory.
    force: overwrite existing outputs. existing: without force, ERROR (raise
    OutputExistsError before writing anything), KEEP (leave those files, report them) or
    UPDATE (rewrite what ledl made from less of this dump; see above).
    Whatever force says, a flight file or memory image holding more data than this dump
    gives is kept (`kept_more`), and a rewritten flight file keeps what other commands
    added to it when its data are unchanged (carry.py). One writer per logger folder
    (FolderLock): a download or another convert there is BusyError.
    calibration: None (counts only), or a look-up (folder, logger id, flight, dataset
    names) -> FlightCalibration or None (ledl.analysis.calibration.convert.finder): calibrated
    channels are written in engineering units. What a flight was calibrated with is part
    of its digest, so a download after a new calibration rewrites the flight.
    annotate: None, or a function called with each flight file written, before it
    replaces the old one (ledl.analysis.manoeuvres.table.annotate adds the manoeuvre
    table); a LedlError from it is a problem line, the flight is still written.
    """
    path = guard.regular_input(path, "dump", DumpError)
    dump, flights, damaged = load(path)
    if not dump.records:
        why = f" ({dump.torn})" if dump.torn else ""
        raise DumpError(f"{path}: dump holds no intact record{why}")
    target_dir = logger_dir(out_dir, dump.logger_id) if out_dir else path.parent
    with FolderLock(target_dir):
        return _convert(path, dump, flights, damaged, target_dir, out_dir, force, existing,
                        calibration, annotate)


def _convert(path, dump, flights, damaged, target_dir, out_dir, force, existing,
             calibration, annotate):
    from .hdf5 import channel_names  # h5py and bincopy only when converting

    targets = {fl.number: target_dir / f"flight-{fl.number:03d}.h5" for fl in flights}
    hex_path = target_dir / f"logger-{dump.logger_id}.hex"
    if not force and existing == ERROR:
        for target in [*targets.values(), hex_path]:
            check_writable(target, force)
    if out_dir:
        _place_dump(path, dump, dump_path(out_dir, dump.logger_id), force)
    reports, notes, kept_more = [], [], []
    for fl in flights:
        target = targets[fl.number]
        names = channel_names(fl.channels)
        cal = calibration(target_dir, dump.logger_id, fl, names) if calibration else None
        cal = cal if cal is not None and cal.channels else None
        digest = flight_digest(fl)
        if cal is not None:
            digest = hashlib.sha256((digest + cal.digest()).encode()).hexdigest()
            notes += [f"flight {fl.number}: calibration: {n}" for n in cal.notes]
        action = _decide(target, force, existing, lambda: _h5_made_from(target, dump.logger_id,
                                                                      fl.number, digest))
        carried = []
        if action in (WRITTEN, UPDATED):
            more = _holds_more(target, dump.logger_id, fl)
            if more:
                action = KEPT_MORE
                kept_more.append(more)
            else:
                carried, extra = _write(target, fl, dump.logger_id, digest, cal, names,
                                        annotate)
                notes += [f"flight {fl.number}: {n}" for n in extra]
        reports.append(flight_report(fl, target, action, carried))
    image = dump.memory_image()
    hex_action = _decide(hex_path, force, existing, lambda: _hex_grown_from(hex_path, image))
    if hex_action in (WRITTEN, UPDATED):
        hex_action = _write_hex(hex_path, image, kept_more) or hex_action
    problems = [f"flight {fl.number}: {p}" for fl in flights for p in fl.problems] + notes
    problems += [f"{r.path} exists and was not made by ledl from this dump; kept "
                 "(--force overwrites)" for r in reports if r.action == KEPT
                 and existing == UPDATE]
    return ConvertReport(dump.logger_id, target_dir, path, reports, hex_path,
                         hex_action in (WRITTEN, UPDATED), hex_action, dump.torn, damaged,
                         problems, assess(dump, flights), kept_more)


def _holds_more(target, logger_id, flight):
    """A line when `target` is ledl's file of this flight with more frames of data than
    the new conversion would have (a damaged or shorter dump), else ""."""
    old = carry.read_old(target) if target.exists() else None
    if old is None or not old.made_by_ledl or old.logger_id != logger_id \
            or old.flight != flight.number:
        return ""
    new = carry.data_frames(flight)
    if new >= old.data_frames:
        return ""
    return (f"{target} kept: it holds {old.data_frames} frames of data of flight "
            f"{flight.number}, this dump gives {new}; a flight file is never replaced by "
            "less (move it away to write the shorter one)")


def _write(target, flight, logger_id, digest, cal, names, annotate):
    """Write one flight (over the old file: keeping what other commands added when the
    data are unchanged). Returns (names carried over, notes)."""
    import h5py

    from .hdf5 import write_flight

    carried, notes = [], []

    def finish(tmp):
        try:
            annotate(tmp)
        except LedlError as exc:
            notes.append(f"manoeuvre table not written ({exc})")

    guard.check_not_busy(target)
    try:
        old = h5py.File(target, "r") if target.exists() else None
    except OSError:
        old = None  # not an HDF5 file: nothing in it to keep
    with old if old is not None else contextlib.nullcontext():
        keep = None
        if old is not None and carry.extras(old, names):
            if carry.same_data(old, flight, names):
                def keep(h5):
                    carried.extend(carry.carry(old, h5, names))
            else:
                notes.append(f"{', '.join(carry.extras(old, names))} of the old "
                             f"{target.name} not carried over: its data changed")
        write_flight(target, flight, logger_id, force=True, source_digest=digest,
                     calibration=cal, keep=keep, finish=finish if annotate else None)
    return carried, notes


def _write_hex(path, image, kept_more):
    """Write the memory image; KEPT_MORE (and a line) instead when the old one covers
    memory the new one does not, else None."""
    from .ihex import write_hex

    if path.exists() and not _hex_covered(path, image):
        kept_more.append(f"{path} kept: it holds memory this dump does not; a memory image"
                         " is never replaced by less (move it away to write the new one)")
        return KEPT_MORE
    write_hex(path, image, force=True)
    return None


def _hex_covered(path, image):
    """True when every address of the HEX file at `path` is in `image` (or the file is
    no HEX file ledl can read: nothing in it to keep)."""
    import bincopy

    old = bincopy.BinFile()
    try:
        old.add_ihex_file(str(path))
    except (bincopy.Error, UnicodeDecodeError, ValueError, OSError):
        return True
    spans = sorted((a, a + len(data)) for a, data in image.items())
    for seg in old.segments:
        lo, hi = seg.minimum_address, seg.maximum_address
        for a, b in spans:
            if a <= lo < b:
                lo = b
        if lo < hi:
            return False
    return True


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
