"""Commands on downloaded flights: calibrate (fit engineering units from a calibration
recording), export (CSV)."""
from pathlib import Path

import click

from .common import _Failure, cli

REFUSED_EXIT = 6


def _numbers(ctx, param, value):
    if value is None:
        return None
    try:
        return [float(v) for v in value.split(",") if v.strip()]
    except ValueError:
        raise click.BadParameter(f"{value!r}: numbers separated by commas, e.g. -10,0,10")


def _ints(ctx, param, value):
    if value is None:
        return None
    try:
        return [int(v) for v in value.split(",") if v.strip()]
    except ValueError:
        raise click.BadParameter(f"{value!r}: mark numbers separated by commas, e.g. 1,2,3")


@cli.command()
@click.argument("flight", type=click.Path(exists=True, dir_okay=False))
@click.option("--sheet", type=click.Path(exists=True, dir_okay=False),
              help="The crew's calibration sheet (TOML): the value held after each mark, "
                   "per channel. Every channel on it is fitted.")
@click.option("--channel", help="Fit this one channel instead (with --points).")
@click.option("--points", callback=_numbers, metavar="V1,V2,...",
              help="The known values held after the marks, in order, e.g. -10,0,10.")
@click.option("--marks", callback=_ints, metavar="M1,M2,...",
              help="Which marks the points are at (default: all of the flight's).")
@click.option("--units", help="Units of --points as the card says them (deg, g, deg/s, "
                              "N m, m/s, V, kt; default: the channel's earlier calibration "
                              "or the usual for its name).")
@click.option("--fit", "fit_kind", type=click.Choice(["linear", "polynomial", "scale"]),
              default="linear", show_default=True)
@click.option("--order", type=click.IntRange(2, 3), help="Order of a polynomial fit.")
@click.option("--tolerance", type=float,
              help="Largest residual or drift during a hold accepted, in the --units "
                   "(default 1 % of the points' span).")
@click.option("--ratiometric", is_flag=True, help="Correct against the vref channel.")
@click.option("--out", "-o", type=click.Path(dir_okay=False),
              help="Calibration file to add the entries to (default: calibration.toml in "
                   "the flight's logger folder).")
@click.option("--quiet", "-q", is_flag=True, help="One line per channel, not every point.")
def calibrate(flight, sheet, channel, points, marks, units, fit_kind, order, tolerance,
              ratiometric, out, quiet):
    """Fit calibrations from a calibration recording and add them to the calibration file.

    After each event mark the steady stretch is averaged; a least-squares fit through
    the points is printed with its residuals and refused (exit 6, the reason on stderr)
    when non-monotone, reversed, a point off the line, not steady, or too few points.
    Then `ledl convert --force` (or the next download) applies it.

    Example: ledl calibrate flights/1279590401/flight-001.h5 --sheet card.toml
    """
    from ..analysis import calfile, calrun, calsheet

    if sheet and channel:
        raise _Failure("give --sheet or --channel/--points, not both", 2)
    if sheet:
        card = calsheet.read(sheet)
    elif channel and points:
        if units is None:
            existing = calrun.target(flight, out)
            prev = calfile.read(existing).entries.get(channel) if existing.exists() else None
            units = prev[-1].units if prev else calrun.DEFAULT_UNITS.get(channel)
        if units is None:
            raise _Failure(f"say the units of the points with --units (no earlier "
                           f"calibration of {channel})", 2)
        raw = {"units": units, "values": points, "fit": fit_kind, "ratiometric": ratiometric}
        for key, v in (("marks", marks), ("order", order), ("tolerance", tolerance)):
            if v is not None:
                raw[key] = v
        card = calsheet.Sheet({channel: calsheet.channel(channel, raw, "--points")})
    else:
        raise _Failure("say what was held: --sheet FILE, or --channel NAME --points a,b,c", 2)
    outcome = calrun.calibrate(flight, card, out)
    for fit in outcome.fits:
        for line in fit.lines()[:1 if quiet else None]:
            click.echo(line)
    for note in outcome.notes:
        click.echo(f"note: {note}", err=True)
    for reason in outcome.refused:
        click.echo(f"refused: {reason}", err=True)
    if outcome.path:
        click.echo(f"{len(outcome.fits)} calibration(s) dated {outcome.date.isoformat()} "
                   f"written to {outcome.path}; `ledl convert --force` applies them")
    if outcome.refused:
        raise _Failure(f"{len(outcome.refused)} channel(s) refused; nothing written for "
                       "them", REFUSED_EXIT)


@cli.command()
@click.argument("flight", type=click.Path(exists=True, dir_okay=False))
@click.option("--csv", "as_csv", is_flag=True, required=True,
              help="Comma-separated values, `name [unit]` headers, ISO 8601 UTC times.")
@click.option("--out", "-o", type=click.Path(dir_okay=False),
              help="Output file (default: FLIGHT with .csv).")
@click.option("--per-manoeuvre", is_flag=True,
              help="Also one file per manoeuvre of the flight's manoeuvre table.")
@click.option("--force", is_flag=True, help="Overwrite existing files.")
def export(flight, as_csv, out, per_manoeuvre, force):
    """Export a flight file to CSV for a spreadsheet (one file per flight).

    Example: ledl export flights/1279590401/flight-002.h5 --csv
    """
    from ..analysis import export as ex
    from ..store.atomic import atomic_path

    names, time, cols, start, man = ex.read_table(flight)
    target = Path(out) if out else Path(flight).with_suffix(".csv")
    jobs = [(target, None)]
    if per_manoeuvre:
        if not man:
            raise _Failure(f"{flight} has no manoeuvre table", 2)
        for i, kind, rows in ex.rows_per_manoeuvre(time, man):
            jobs.append((target.with_name(f"{target.stem}-m{i + 1:02d}-{kind}.csv"), rows))
    for path, rows in jobs:
        with atomic_path(path, force) as tmp:
            tmp.write_text(ex.csv_text(names, time, cols, start, rows))
        click.echo(f"{path}: {int(len(time) if rows is None else rows.sum())} rows, "
                   f"{len(names)} channels")
