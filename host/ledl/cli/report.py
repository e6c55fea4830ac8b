"""`ledl report`: the debrief pack of a flight file, a dump or a logger folder
(registered by importing this module in cli/__init__.py)."""
import click

from ..errors import Exit
from .campaign import catalogue_after
from .common import InputPath, _Failure, cli


@cli.command("report")
@click.argument("path", type=InputPath(exists=True))
@click.option("--out", "-o", type=click.Path(file_okay=False),
              help="Folder for index.html and its figures (default: PATH's folder/report).")
def report(path, out):
    """Write the debrief pack: HTML pages and their figures.

    Debrief pack: a page per flight (summary, manoeuvres with verdicts, strip chart,
    a figure per manoeuvre, spectra against the seed's Table 4 modes) and a day page,
    as HTML with its figures beside it; opens offline in any browser.

    PATH is a flight .h5 file, a .dump or a logger folder (OUT/<logger-id>/).

    Example: ledl report flights/305419896
    """
    done = write_report(path, out)
    catalogue_after(path)
    exit_if_skipped(done)


def write_report(path, out=None):
    """build_report, printing the index page and, on stderr, each flight it left out
    (a damaged file of a folder). Returns the Report."""
    from ..analysis.debrief.report import build_report

    done = build_report(path, out)
    for why in done.skipped:
        click.echo(f"warning: flight skipped: {why}", err=True)
    click.echo(f"debrief report: {done.index}")
    return done


def exit_if_skipped(done):
    """Exit DATA_LOST (8) when the pack is written without some flights."""
    if done.skipped:
        raise _Failure(f"{done.index} written without {len(done.skipped)} damaged "
                       "flight(s)", Exit.DATA_LOST)
