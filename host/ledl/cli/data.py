"""Commands on files the PC holds: convert, info, verify, codec, export (CSV)."""
from pathlib import Path

import click

from ..errors import Exit
from .campaign import catalogue_after
from .common import (InputPath, _Failure, _annotate, _calibration, _client, baud_option,
                     calibration_option, cli)


@cli.command()
@click.argument("dump", type=InputPath(dir_okay=False))
@click.option("--out", "-o", type=click.Path(file_okay=False),
              help="Output directory (files go to OUT/<logger-id>/); default: next to DUMP.")
@click.option("--force", is_flag=True,
              help="Overwrite existing outputs (and so apply the calibration again).")
@calibration_option
def convert(dump, out, force, calibration):
    """Convert a dump into HDF5 flights and an Intel HEX image.

    Convert a dump into one HDF5 file per flight and an Intel HEX memory image.

    Calibrated channels are written in engineering units, their raw counts kept beside.

    Example: ledl convert flights/305419896/logger-305419896.dump
    """
    from ..store.convert import convert as run_convert

    report = run_convert(dump, out, force=force, calibration=_calibration(calibration),
                         annotate=_annotate())
    catalogue_after(report.out_dir)
    exit_if_lost(_print_convert(report))


def exit_if_lost(outcome):
    """Exit DATA_LOST (8) once everything recoverable is written, when damage in the
    dump cost data or outputs were kept because the dump gives less than they hold
    (docs/HOST.md "Exit codes"). outcome: a verify.DumpCheck or a convert.ConvertReport."""
    check = getattr(outcome, "check", outcome)
    if check is not None and check.lost:
        raise _Failure(check.summary(), Exit.DATA_LOST)
    kept = getattr(outcome, "kept_more", ())
    if kept:
        raise _Failure(f"{len(kept)} output(s) kept: this dump gives less data than they "
                       "hold (the dump is damaged or shorter)", Exit.DATA_LOST)


def _print_convert(report):
    """Print what convert did; returns the report (for exit_if_lost)."""
    for fl in report.flights:
        state = fl.action if fl.action != "kept" else "kept (exists; --force overwrites)"
        carried = f" ({', '.join(fl.carried)} kept from the old file)" if fl.carried else ""
        click.echo(f"flight {fl.number}: {fl.frames} frames, {fl.gaps} gaps, {fl.marks} marks"
                   f" -> {fl.path} {state}{carried}")
    hex_state = report.hex_action if report.hex_action != "kept" else "kept (exists)"
    click.echo(f"memory image -> {report.hex_path} {hex_state}")
    check = report.check
    for note in (check.lines() if check else []) + report.problems + report.kept_more:
        click.echo(f"warning: {note}", err=True)
    for page in report.damaged:
        cost = f", cost frames {page.cost.start_frame}+{page.cost.frames}" if page.cost else ""
        click.echo(f"warning: damaged page seq {page.seq} (flight {page.flight}{cost}):"
                   f" {page.problem}", err=True)
    return report


@cli.command()
@click.argument("source")
@baud_option
def info(source, baud):
    """Show the flights in a dump, a flight file or on a logger.

    Show the flights in a dump file, describe a flight file (.h5), or list the
    flights on a logger (SOURCE: a dump, a flight file or a port).

    Example: ledl info flights/305419896/logger-305419896.dump
    """
    from ..store import info as show

    what = show.source_kind(source)
    if what == show.FLIGHT:
        from ..analysis.flightdata import load_flight

        click.echo(show.flight_text(load_flight(source)))
    elif what == show.DUMP:
        text, check = show.dump_table(source)
        click.echo(text)
        exit_if_lost(check)
    else:
        with _client(source, baud) as client:
            click.echo(show.device_table(client))


@cli.command()
@click.argument("dump", type=InputPath(dir_okay=False))
def verify(dump):
    """Say what damage in a dump cost, writing nothing.

    Read a dump end to end and say what is damaged and what that cost (byte
    ranges, pages, flights, frames), writing nothing. Exit 0 when nothing was lost
    (damage that intact copies cover is listed), 8 when data was lost.

    Example: ledl verify flights/305419896/logger-305419896.dump
    """
    from ..store.verify import check as run_check

    check = run_check(dump)
    click.echo(f"dump {dump}: logger {check.logger_id}, {check.records} intact records"
               + (f" ({check.salvaged} salvaged)" if check.salvaged else "")
               + f", {check.size} bytes")
    for line in check.lines():
        click.echo(line)
    click.echo(check.summary())
    exit_if_lost(check)


@cli.command("codec")
@click.argument("npy", type=InputPath(exists=True, dir_okay=False))
@click.option("--block", default=10, show_default=True, type=click.IntRange(1, 60),
              help="Frames per compressed block (the logger's commit_frames).")
@click.option("--encoding", default="arice", show_default=True,
              type=click.Choice(["arice", "rice"]),
              help="The compressed encoding: arice (the logger's default) or rice.")
def codec_cmd(npy, block, encoding):
    """Bits per sample of an array coded as the logger would.

    Compress an int16 array (channels x samples, .npy) as the logger would; prints
    the bits per sample, every overhead included, as the last line.

    Example: ledl codec flight.npy
    """
    from ..store import codec

    for line in codec.report(codec.measure_file(npy, block, encoding)):
        click.echo(line)


@cli.command()
@click.argument("flight", type=InputPath(exists=True, dir_okay=False))
@click.option("--csv", "as_csv", is_flag=True, required=True,
              help="Comma-separated values, `name [unit]` headers, ISO 8601 UTC times.")
@click.option("--out", "-o", type=click.Path(dir_okay=False),
              help="Output file (default: FLIGHT with .csv).")
@click.option("--per-manoeuvre", is_flag=True,
              help="Also one file per manoeuvre of the flight's manoeuvre table.")
@click.option("--force", is_flag=True, help="Overwrite existing files.")
def export(flight, as_csv, out, per_manoeuvre, force):
    """Export a flight file to CSV for a spreadsheet.

    Export a flight file to CSV for a spreadsheet (one file per flight).

    Example: ledl export flights/1279590401/flight-002.h5 --csv
    """
    from ..analysis.flightdata import load_flight
    from ..store import export as ex
    from ..store.atomic import atomic_path

    names, time, cols, start, man = ex.table(load_flight(flight))
    target = Path(out) if out else Path(flight).with_suffix(".csv")
    jobs = [(target, None)]
    if per_manoeuvre:
        if not man:
            raise _Failure(f"{flight} has no manoeuvre table", Exit.USAGE)
        for i, kind, rows in ex.rows_per_manoeuvre(time, man):
            jobs.append((target.with_name(f"{target.stem}-m{i + 1:02d}-{kind}.csv"), rows))
    for path, rows in jobs:
        with atomic_path(path, force, inputs=(flight,)) as tmp:
            tmp.write_text(ex.csv_text(names, time, cols, start, rows))
        click.echo(f"{path}: {int(len(time) if rows is None else rows.sum())} rows, "
                   f"{len(names)} channels")
