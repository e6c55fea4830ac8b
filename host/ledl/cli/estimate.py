"""`ledl estimate`: stability derivatives from calibrated flights (docs/ESTIMATION.md)."""
import contextlib
import math
from pathlib import Path

import click

from ..errors import Exit
from .campaign import catalogue_after
from .common import InputPath, _Failure, cli, parse_window


def _names(text):
    return [n.strip() for n in (text or "").split(",") if n.strip()]


def _prior(items):
    out = {}
    for item in items:
        name, sep, value = item.partition("=")
        try:
            number = float(value)
        except ValueError:
            raise click.BadParameter(f"NAME=NUMBER, not {item!r}", param_hint="--prior")
        if not sep or not name.strip():
            raise click.BadParameter(f"NAME=NUMBER, not {item!r}", param_hint="--prior")
        if not math.isfinite(number):
            raise click.BadParameter(f"{item!r}: the value must be a finite number",
                                     param_hint="--prior")
        out[name.strip()] = number
    return out


def _flights(paths):
    out = []
    for p in map(Path, paths):
        if p.is_dir():
            found = sorted(p.rglob("flight-*.h5"))
            if not found:
                raise click.BadParameter(f"{p}: no flight-*.h5 files in this folder")
            out += found
        elif not p.is_file():
            raise click.BadParameter(f"{p}: not a flight file")
        else:
            out.append(p)
    return out


@cli.command()
@click.argument("flights", nargs=-1, required=True, type=InputPath(exists=True))
@click.option("--axis", type=click.Choice(["lateral", "longitudinal"]),
              help="Fit this axis only (default: every axis the manoeuvres excite: rudder "
                   "and aileron lateral, elevator longitudinal).")
@click.option("--model", "kind", type=click.Choice(["lag", "rigid"]), default="lag",
              show_default=True, help="rigid: the seed's rigid-body equations; lag: with a "
              "first-order lag between each control and its forces.")
@click.option("--method", type=click.Choice(["auto", "output-error", "filter-error"]),
              default="auto", show_default=True,
              help="auto: output error where the residuals say the air was still, filter "
                   "error (process noise, a Kalman filter in the loop) where it was not.")
@click.option("--compare/--no-compare", default=False,
              help="Also fit the other model and show both side by side (Table 6).")
@click.option("--manoeuvre", "numbers", type=click.IntRange(min=1), multiple=True,
              metavar="N", help="Manoeuvre N of the flight's table, numbered from 1 as "
              "the report numbers them (repeatable). Default: every doublet judged "
              "usable for estimation, or, without a table, the control inputs found in "
              "the data.")
@click.option("--window", metavar="START:END", help="Fit this time window (s) instead.")
@click.option("--free", "free", metavar="NAMES", help="Comma-separated parameters to "
              "estimate instead of the model's default set (see docs/ESTIMATION.md).")
@click.option("--also", metavar="NAMES", help="Estimate these as well as the defaults.")
@click.option("--fix", metavar="NAMES", help="Hold these at their priors.")
@click.option("--prior", "prior_items", multiple=True, metavar="NAME=VALUE",
              help="A prior (starting or fixed value), seed units (repeatable).")
@click.option("--priors", "priors_file", type=click.Path(exists=True, dir_okay=False),
              help="TOML file of priors (NAME = VALUE), and optionally free = [...].")
@click.option("--aircraft", "aircraft_file", type=click.Path(exists=True, dir_okay=False),
              help="TOML file overriding the aircraft constants (mass, inertias, rho, "
                   "sensor positions; docs/ESTIMATION.md).")
@click.option("--outputs", metavar="NAMES",
              help="Outputs to fit (default: every one recorded of beta,p,r,ay,tail_side "
                   "(lateral) and alpha,q,nz,airspeed (longitudinal)).")
@click.option("--output-filter", type=click.Choice(["auto", "on", "off"]), default="auto",
              show_default=True, help="Recording filter on the model outputs: auto applies "
              "only what the control channels did not also go through.")
@click.option("--json", "json_path", type=click.Path(dir_okay=False),
              help="Write the result as JSON here (a second axis: beside it, "
                   "NAME-longitudinal.json).")
@click.option("--plot", "plot_path", type=click.Path(dir_okay=False),
              help="Fit plot (PNG) here (default: next to the flight).")
@click.option("--save/--no-save", default=True, show_default=True,
              help="Save JSON and plot next to the flight (several flights: in their "
                   "folder) and, for one flight, the group `estimate/<model>` in its HDF5.")
def estimate(flights, axis, kind, method, compare, numbers, window, free, also, fix,
             prior_items, priors_file, aircraft_file, outputs, output_filter, json_path,
             plot_path, save):
    """Estimate stability derivatives, with corrected bounds.

    Lateral (rudder, aileron) and longitudinal (elevator) derivatives by output error
    in still air and filter error in turbulence. Exit 11 when a fit did not converge.

    Example: ledl estimate OUT/7/flight-003.h5 --model lag --compare
    """
    from ..analysis.estimate import run

    paths = _flights(flights)
    _check_io(paths, (priors_file, aircraft_file), json_path, plot_path)
    request = run.Request(
        kind=kind, compare=compare, numbers=tuple(numbers), window=parse_window(window),
        axis=axis, method=method, free=_names(free) or None, also=_names(also),
        fix=_names(fix), priors=_prior(prior_items), priors_file=priors_file,
        aircraft_file=aircraft_file, outputs=_names(outputs) or None,
        output_filter=output_filter)
    done = run.run(paths, request)
    click.echo(done.text)
    with _holding(paths[0]) if save and len(paths) == 1 else contextlib.nullcontext():
        written = run.save(done, paths, json_path=json_path, plot_path=plot_path,
                           save=save)
    for what, path in written:
        click.echo(f"{what}: {path}")
    catalogue_after(*paths)
    if not done.converged:
        bad = [k for k, d in done.data.items() if not d["converged"]]
        raise _Failure(f"the fit did not converge ({', '.join(bad)}): not stored in the "
                       "flight file; see the notes above", Exit.NOT_CONVERGED)


def _check_io(paths, files, json_path, plot_path):
    """Before the fit: the flights pass the shared reader's checks (time finite and
    increasing, frames there), and --json/--plot name no input, dump, flight file,
    calibration or other precious file (store/guard.py) and a format matplotlib writes."""
    from ..analysis.figures import check_format
    from ..analysis.flightdata import check_flight
    from ..store import guard

    for path in paths:
        check_flight(path)
    for path in files:
        if path:
            guard.text_input(path, "TOML file")
    inputs = [*paths, *(f for f in files if f)]
    if json_path:
        guard.check_target(json_path, True, inputs, replaces=(guard.ESTIMATE,))
    if plot_path:
        guard.check_target(plot_path, True, inputs)
        check_format(plot_path)


# a convert holding the folder takes seconds; the fit before it took longer: wait
LOCK_WAIT_S = 60.0
LOCK_POLL_S = 0.5


@contextlib.contextmanager
def _holding(flight):
    """While the estimate is added to the flight file: its folder's writer lock (a
    convert or download there first finishes, up to LOCK_WAIT_S), and the file not held
    open by another program."""
    import time

    from ..errors import BusyError
    from ..store import guard
    from ..store.lock import FolderLock

    deadline = time.monotonic() + LOCK_WAIT_S
    with contextlib.ExitStack() as held:
        while True:
            try:
                held.enter_context(FolderLock(Path(flight).parent))
                break
            except BusyError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(LOCK_POLL_S)
        guard.check_not_busy(flight)
        yield
