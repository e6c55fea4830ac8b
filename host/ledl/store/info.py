"""Flight tables for `ledl info`, from a dump or from a logger."""
from .decode import iso_time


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
