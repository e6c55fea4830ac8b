"""Flight tables for `ledl info`, from a dump or from a logger; what SOURCE names."""
import os
import re
import stat

from . import guard
from .decode import iso_time
from ..errors import LedlError

DUMP, FLIGHT, PORT = "dump", "flight", "port"
# what a serial port looks like when it is not (yet) there: a device path, COM3, a URL
_PORT_NAME = re.compile(r"^(/dev/|COM\d+$|[a-z][a-z0-9+]*://)", re.IGNORECASE)


def source_kind(source):
    """DUMP, FLIGHT (an HDF5 file) or PORT for `ledl info SOURCE`; LedlError for a
    folder, a FIFO, or a missing file that names no port."""
    try:
        mode = os.stat(source).st_mode
    except OSError:
        if _PORT_NAME.match(source):
            return PORT
        raise LedlError(f"{source}: no such file (and not a serial port's name)") from None
    if stat.S_ISCHR(mode):
        return PORT
    if not stat.S_ISREG(mode):
        raise LedlError(f"{source} is {guard.what_is(mode)}: give a dump, a flight file "
                        "or a serial port")
    return FLIGHT if guard.kind(source) == guard.FLIGHT else DUMP


def _table(header, rows):
    widths = [max(len(str(x)) for x in col) for col in zip(header, *rows)]
    lines = ["  ".join(str(x).rjust(w) for x, w in zip(r, widths)) for r in [header, *rows]]
    return "\n".join(lines)


def _when(unix_s):
    return iso_time(unix_s)[:19] + "Z" if unix_s is not None else "-"


COLUMNS = ("flight", "start (UTC)", "duration s", "frames", "gaps", "marks", "pages", "damaged")


def dump_table(path):
    """(text, verify.DumpCheck) for a dump file."""
    from .convert import flight_report
    from .verify import assess, load

    dump, flights, damaged = load(path)
    check = assess(dump, flights)
    rows = []
    for fl in flights:
        r = flight_report(fl, None, None)
        flags = ("" if r.ended else " cut") + (" no-header" if r.header_lost else "")
        rows.append((f"{r.number}{flags}", _when(r.start_time), f"{r.duration_s:.1f}",
                     r.frames, r.gaps, r.marks, r.pages, r.damaged_pages))
    lines = [f"dump {path}: logger {dump.logger_id}, {len(dump.records)} records",
             _table(COLUMNS, rows)]
    orphans = [d for d in damaged if d.flight not in {fl.number for fl in flights}]
    if orphans:
        lines.append(f"{len(orphans)} damaged page(s) of no known flight")
    if check.damaged:
        lines += check.lines() + [check.summary()]
    return "\n".join(lines), check


def flight_text(fl):
    """`ledl info FLIGHT.h5`: the flight, its channels, what other commands added. fl:
    what ledl.analysis.flightdata.load_flight gives (time, channels, units, axes, gaps,
    marks, attrs, manoeuvres, groups, calibration_summary())."""
    import numpy as np

    a = fl.attrs
    rows = []
    for name, x in fl.channels.items():
        ok = x[np.isfinite(x)]
        rows.append((name, fl.units[name], fl.axes[name],
                     f"{ok.min():.4g}" if ok.size else "-", f"{ok.max():.4g}" if ok.size else "-",
                     int(len(x) - ok.size)))
    verdicts = list(fl.manoeuvres.get("manoeuvre_verdict", []))
    tally = ", ".join(f"{verdicts.count(k)} {k}" for k in sorted(set(verdicts)))
    return "\n".join([
        f"flight file {fl.path}: logger {a.get('logger_id', '?')}, flight "
        f"{a.get('flight', '?')}, start {a.get('start_time', 'unknown')}",
        f"{fl.duration_s:.1f} s, {len(fl.time)} frames at {fl.rate_hz:g} Hz, {len(fl.gaps)} "
        f"gap(s) ({a.get('lost_frames', 0)} frames lost), {len(fl.marks)} mark(s)",
        f"calibration: {fl.calibration_summary()}",
        _table(("channel", "units", "axis", "min", "max", "missing"), rows),
        f"manoeuvres: {len(verdicts)} in the file's table ({tally})" if verdicts
        else "manoeuvres: no table in the file",
        f"added by other commands: {', '.join(fl.groups) or 'nothing'}"])


def device_table(client):
    ident = client.hello()
    flights = client.list_flights()
    rows = []
    for fl in flights:
        flags = "".join(s for s, on in ((" rec", fl.flags.recording), (" cut", not fl.flags.ended
                        and not fl.flags.recording), (" no-header", not fl.flags.header)) if on)
        rows.append((f"{fl.flight}{flags}", "-", f"{fl.frames / 20:.1f}", fl.frames, "-", "-",
                     fl.n_pages, "-"))
    head = (f"logger {ident.logger_id}, firmware {ident.fw_version}, "
            f"{len(flights)} flight(s) in memory")
    return head + "\n" + _table(COLUMNS, rows)
