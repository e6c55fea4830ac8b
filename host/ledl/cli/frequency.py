"""`ledl frequency` and `ledl modes`: what the sweeps and the structure say
(docs/FREQUENCY.md)."""
import dataclasses
from pathlib import Path

import click

from .common import cli, parse_window


def _output(path, flight):
    """An output path that is not the flight file itself."""
    if path is None:
        return None
    if Path(path).resolve() == Path(flight).resolve():
        raise click.BadParameter(f"{path} is the flight file: outputs never replace inputs")
    return Path(path)


def _numbered(path, number, several):
    return path if not several else path.with_name(f"{path.stem}-sweep{number}{path.suffix}")


@cli.command()
@click.argument("flight", type=click.Path(exists=True, dir_okay=False))
@click.option("--manoeuvre", "number", type=int, metavar="N",
              help="Only manoeuvre N (numbered from 1 as in the report); default every "
                   "rudder and elevator sweep.")
@click.option("--json", "json_path", type=click.Path(dir_okay=False),
              help="Write responses, fits, bandwidth and the rigid-body modes as JSON.")
@click.option("--plot", "plot_path", type=click.Path(dir_okay=False),
              help="Bode page (PNG, SVG or PDF); with several sweeps one file each, "
                   "FILE-sweepN.png.")
def frequency(flight, number, json_path, plot_path):
    """Sweeps: frequency responses, fits, the rudder's bandwidth.

    For each rudder and elevator sweep: the responses of every channel the input should
    move (composites of five window lengths, coherence and random error per frequency),
    low-order transfer-function fits with a delay scored by the CIFER cost J with
    Cramer-Rao bounds, the rudder's authority bandwidth, and the Dutch roll and short
    period against `ledl estimate`'s models saved in the file.

    Example: ledl frequency OUT/7/flight-003.h5 --plot sweeps.png --json sweeps.json
    """
    from ..analysis.debrief.eigen import references
    from ..analysis.figures import save, style
    from ..analysis.flightdata import load_flight
    from ..analysis.frequency import FrequencyError, output, plots, rigid
    from ..analysis.frequency.sweeps import SWEEP_TYPES, flight_sweeps
    from ..analysis.manoeuvres.table import analyse

    json_path, plot_path = _output(json_path, flight), _output(plot_path, flight)
    fl = load_flight(flight)
    manoeuvres = analyse(fl)
    if number is not None:
        if not 1 <= number <= len(manoeuvres):
            raise FrequencyError(f"{flight}: no manoeuvre {number} (it has "
                                 f"{len(manoeuvres)}, numbered from 1)")
        kind = manoeuvres[number - 1].type
        if kind not in SWEEP_TYPES:
            raise FrequencyError(f"{flight}: manoeuvre {number} is a {kind.replace('_', ' ')}"
                                 ", not a rudder or elevator sweep")
    sweeps = flight_sweeps(fl, manoeuvres, numbers={number} if number else None)
    rows = rigid.compare(sweeps, references(flight))
    click.echo(output.frequency_text(flight, sweeps, rows))
    if json_path:
        output.write_json(output.frequency_dict(flight, sweeps, rows), json_path)
        click.echo(f"JSON: {json_path}")
    if plot_path and sweeps:
        with style():
            for sw in sweeps:
                path = _numbered(plot_path, sw.number, len(sweeps) > 1)
                save(plots.bode_figure(sw), path)
                click.echo(f"Bode page: {path}")


@cli.command()
@click.argument("flight", type=click.Path(exists=True, dir_okay=False))
@click.option("--window", metavar="START:END", help="Analyse this time window (s) only.")
@click.option("--json", "json_path", type=click.Path(dir_okay=False),
              help="Write the modes as JSON.")
@click.option("--plot", "plot_path", type=click.Path(dir_okay=False),
              help="The stabilisation diagram (default: FLIGHT-stabilisation.png beside "
                   "the flight file).")
@click.option("--spectral-fit/--no-spectral-fit", default=True, show_default=True,
              help="Also fit the channel groups' spectra with modal terms: modes SSI "
                   "misses, with wider frequency bounds (docs/FREQUENCY.md, 5b; "
                   "--no-spectral-fit: SSI alone, ~25 % faster).")
def modes(flight, window, json_path, plot_path, spectral_fit):
    """Structural modes in flight from the strain gauges and gyros.

    Output-only modal analysis (SSI-COV with a stabilisation diagram, bootstrap bounds):
    each mode's frequency and damping with an uncertainty, the channels that see it and
    the nearest Table 4 mode; pedalling and its harmonics reported as harmonics; Table
    4's close pairs separated or said unresolved.

    Example: ledl modes OUT/7/flight-004.h5 --window 20:320 --json modes.json
    """
    from ..analysis.figures import save, style
    from ..analysis.flightdata import load_flight
    from ..analysis.frequency import output, plots
    from ..analysis.frequency.modes import flight_modes
    from ..analysis.frequency.settings import MODAL

    json_path = _output(json_path, flight)
    plot_path = _output(plot_path, flight) or \
        Path(flight).with_name(f"{Path(flight).stem}-stabilisation.png")
    fl = load_flight(flight)
    settings = dataclasses.replace(MODAL, ml_pass=int(spectral_fit))
    res = flight_modes(fl, parse_window(window), settings)
    click.echo(output.modes_text(flight, res))
    if json_path:
        output.write_json(output.modes_dict(flight, res), json_path)
        click.echo(f"JSON: {json_path}")
    with style():
        save(plots.stabilisation_figure(res), plot_path)
    click.echo(f"stabilisation diagram: {plot_path}")
