"""`ledl report`: the debrief pack of a flight file, a dump or a logger folder
(registered by importing this module in cli/__init__.py)."""
import click

from .common import cli


@cli.command("report")
@click.argument("path", type=click.Path(exists=True))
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
    from ..analysis.debrief.report import build_report

    click.echo(f"debrief report: {build_report(path, out).index}")
