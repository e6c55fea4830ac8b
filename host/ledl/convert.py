"""Dump -> outputs under OUT/<logger-id>/ (one HDF5 per flight, Intel HEX of the memory).

    logger-<id>.dump    the raw dump (copied there if it lives elsewhere)
    flight-<NNN>.h5     one per flight
    logger-<id>.hex     the downloaded memory image
"""
import dataclasses
import shutil
from pathlib import Path

from .atomic import check_writable
from .decode import decode_pages
from .dump import dump_path, logger_dir, read_dump
from .errors import DumpError

ERROR, KEEP = "error", "keep"  # what to do with outputs already there (without force)


@dataclasses.dataclass
class FlightReport:
    number: int
    path: Path
    written: bool  # False: an existing file was kept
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
    torn: str  # the dump's torn tail, if any
    damaged: list  # DamagedPage entries, all flights
    problems: list


def load(path):
    """(Dump, flights, damaged pages) of a dump file: everything `info` and convert need."""
    dump = read_dump(path)
    pages = [info for info, _rec in dump.best_pages()]
    flights, damaged = decode_pages(pages)
    return dump, flights, damaged


def flight_report(flight, path, written):
    return FlightReport(
        number=flight.number, path=path, written=written, start_time=flight.start_time,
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


def convert(path, out_dir=None, force=False, existing=ERROR):
    """Convert the dump at `path`.

    out_dir: outputs go to OUT_DIR/<logger-id>/; default: the dump's own directory.
    force: overwrite existing outputs. existing: without force, ERROR (raise
    OutputExistsError before writing anything) or KEEP (leave those files, report them).
    """
    from .hdf5 import write_flight  # h5py and bincopy only when converting
    from .ihex import write_hex

    path = Path(path)
    dump, flights, damaged = load(path)
    if not dump.records:
        raise DumpError(f"{path}: dump holds no records")
    target_dir = logger_dir(out_dir, dump.logger_id) if out_dir else path.parent
    targets = {fl.number: target_dir / f"flight-{fl.number:03d}.h5" for fl in flights}
    hex_path = target_dir / f"logger-{dump.logger_id}.hex"
    if not force and existing == ERROR:
        for target in [*targets.values(), hex_path]:
            check_writable(target, force)
    if out_dir:
        _place_dump(path, dump_path(out_dir, dump.logger_id), force)
    reports = []
    for fl in flights:
        write = force or not targets[fl.number].exists()
        if write:
            write_flight(targets[fl.number], fl, dump.logger_id, force=force)
        reports.append(flight_report(fl, targets[fl.number], write))
    hex_written = force or not hex_path.exists()
    if hex_written:
        write_hex(hex_path, dump.memory_image(), force=force)
    problems = [f"flight {fl.number}: {p}" for fl in flights for p in fl.problems]
    return ConvertReport(dump.logger_id, target_dir, path, reports, hex_path, hex_written,
                         dump.torn, damaged, problems)
