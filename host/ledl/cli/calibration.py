"""`ledl calibrate`: fit engineering units from a calibration recording (the
calibration room, analysis/calibration/)."""

import click

from ..errors import Exit
from .common import InputPath, _Failure, cli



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
@click.argument("flight", type=InputPath(exists=True, dir_okay=False))
@click.option("--sheet", type=InputPath(exists=True, dir_okay=False),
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
    """Fit calibrations from a calibration recording.

    The fits are added to the calibration file. After each event mark the steady
    stretch is averaged; a least-squares fit through the points is printed with its
    residuals and refused (exit 6, the reason on stderr) when non-monotone, reversed, a
    point off the line, not steady, or too few points. Then `ledl convert --force` (or
    the next download) applies it.

    Example: ledl calibrate flights/1279590401/flight-001.h5 --sheet card.toml
    """
    from ..analysis.calibration import file as calfile, run as calrun, sheet as calsheet

    if sheet and channel:
        raise _Failure("give --sheet or --channel/--points, not both", Exit.USAGE)
    if sheet:
        card = calsheet.read(sheet)
    elif channel and points:
        if units is None:
            existing = calrun.target(flight, out)
            prev = calfile.read(existing).entries.get(channel) if existing.exists() else None
            units = prev[-1].units if prev else calrun.DEFAULT_UNITS.get(channel)
        if units is None:
            raise _Failure(f"say the units of the points with --units (no earlier "
                           f"calibration of {channel})", Exit.USAGE)
        raw = {"units": units, "values": points, "fit": fit_kind, "ratiometric": ratiometric}
        for key, v in (("marks", marks), ("order", order), ("tolerance", tolerance)):
            if v is not None:
                raw[key] = v
        card = calsheet.Sheet({channel: calsheet.channel(channel, raw, "--points")})
    else:
        raise _Failure("say what was held: --sheet FILE, or --channel NAME --points a,b,c",
                       Exit.USAGE)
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
                       "them", Exit.CALIBRATE_REFUSED)
