"""The evening debrief pack: a page per flight and a day page, plain HTML with the
figures as PNG files beside it (opens offline in any browser, no scripts).

    OUT/index.html                  the day page: every flight, every manoeuvre, verdicts
    OUT/flight-001.html             one flight: its sections (flight.SECTIONS)
    OUT/flight-001/*.png            its figures

`build_report(path, out)` takes a flight file, a dump or a logger folder. Every flight is
read and analysed here, then all pages' sections and figures are rendered at once
(render.py, on every core), then the pages are written, the day page last.
"""
import tempfile
import time
from pathlib import Path
from typing import NamedTuple

from ...errors import LedlError
from .day import day_page
from .flight import SECTIONS, context, write
from .render import render, write_page


class Report(NamedTuple):
    index: Path           # OUT/index.html
    pages: list           # flight.FlightPage of each flight reported
    skipped: list         # "why" of each flight left out (a damaged file of a folder)
    timings: dict         # phase -> (wall s, CPU s with the workers'): bench_report.py

    def __str__(self):    # as the index path: the download hook prints it
        return str(self.index)


def default_out(path):
    path = Path(path)
    return (path if path.is_dir() else path.parent) / "report"


def _flight_files(path, tmp):
    """Flight HDF5 files of `path`: itself, a folder's (recursively, not the report's
    own folder), or a dump converted into tmp."""
    path = Path(path)
    if path.is_dir():
        files = sorted(p for p in path.rglob("flight-*.h5") if "report" not in p.parts[-2:])
        if not files:
            raise LedlError(f"{path}: no flight-*.h5 files in this folder")
        return files
    if not path.exists():
        raise LedlError(f"{path}: no such file or folder")
    if path.suffix == ".dump":
        from ...store.convert import convert
        from ..calibration.file import FILE_NAME
        from ..calibration.convert import finder

        cal = path.parent / FILE_NAME  # the logger folder's calibration, as download uses
        rep = convert(path, out_dir=Path(tmp), force=True,
                      calibration=finder(cal) if cal.exists() else None)
        return [f.path for f in rep.flights]
    return [path]


def _page_names(files):
    stems = [p.stem for p in files]
    if len(set(stems)) == len(stems):
        return stems
    return [f"{p.parent.name}-{p.stem}" for p in files]


def build_report(path, out=None, workers=None):
    """Write the debrief pack for a flight file, a dump or a logger folder; returns a
    Report (prints as the path of OUT/index.html). A flight that cannot be read is
    skipped (and listed) when there are others; alone, its error is raised.
    workers: processes for rendering (default: every core)."""
    out = Path(out) if out else default_out(path)
    clock = _Clock()
    with tempfile.TemporaryDirectory(prefix="ledl-report-") as tmp:
        files = _flight_files(path, tmp)
        out.mkdir(parents=True, exist_ok=True)
        contexts, skipped = [], []
        for h5, name in zip(files, _page_names(files)):
            try:
                contexts.append(context(h5, out, name))
            except LedlError as exc:
                if len(files) == 1:
                    raise
                skipped.append(str(exc))
        clock.lap("read and analyse")
        rendered = render([(c, SECTIONS) for c in contexts], workers)
        clock.lap("sections and figures")
        pages = []
        for ctx, done in zip(contexts, rendered):
            if done.error is None:
                pages.append(write(ctx, done))
            elif len(files) == 1:
                raise done.error
            else:
                skipped.append(str(done.error))
    index = write_page(out / "index.html", day_page(pages, skipped))
    clock.lap("pages")
    return Report(index, pages, skipped, clock.laps)


class _Clock:
    """Wall and CPU time (this process's and its finished workers') per phase."""

    def __init__(self):
        self.laps = {}
        self.last = self._now()

    @staticmethod
    def _now():
        try:
            import resource
        except ImportError:       # not POSIX: this process only
            return time.perf_counter(), time.process_time()
        cpu = sum(r.ru_utime + r.ru_stime for r in (resource.getrusage(resource.RUSAGE_SELF),
                                                    resource.getrusage(resource.RUSAGE_CHILDREN)))
        return time.perf_counter(), cpu

    def lap(self, phase):
        now = self._now()
        self.laps[phase] = (now[0] - self.last[0], now[1] - self.last[1])
        self.last = now
