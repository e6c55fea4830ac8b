"""A flight's page: the sections it shows, in order, and the context they share."""
import dataclasses
from pathlib import Path

from ..flightdata import load_flight
from ..manoeuvres.table import analyse
from . import markup
from .render import render, write_page
from .section import FlightContext
from .sections import estimate, modes, overview, spectra, sweeps

# The flight page, top to bottom: a section per line (docs/REPORT.md "Adding a section").
SECTIONS = (
    overview.heading,
    overview.manoeuvre_table,
    overview.whole_flight,
    overview.manoeuvre_figures,
    estimate.section,
    sweeps.section,
    spectra.section,
    modes.section,
)


@dataclasses.dataclass
class FlightPage:
    name: str             # page stem, e.g. flight-001
    html: Path
    title: str
    fl: object
    manoeuvres: list
    images: list
    pages: list = dataclasses.field(default_factory=list)   # sections' own pages


def context(h5_path, out_dir, name):
    """Read the flight and find and judge its manoeuvres, once for every section."""
    fl = load_flight(h5_path)
    title = f"Logger {fl.attrs.get('logger_id', '?')} · flight {fl.attrs.get('flight', '?')}"
    return FlightContext(Path(h5_path), fl, analyse(fl), Path(out_dir), name, title)


def write(ctx, done):
    """The page of a rendered flight (render.Rendered), written whole."""
    pages = [write_page(ctx.out_dir / name, markup.page(title, body))
             for s in done.sections for name, (title, body) in s.pages.items()]
    body = "\n".join(part for s in done.sections for part in s.parts)
    path = write_page(ctx.out_dir / f"{ctx.name}.html", markup.page(ctx.title, body))
    return FlightPage(ctx.name, path, ctx.title, ctx.fl, ctx.manoeuvres, done.images, pages)


def render_flight(h5_path, out_dir, name, workers=None):
    """Figures and page of one flight; returns its FlightPage."""
    ctx = context(h5_path, out_dir, name)
    done, = render([(ctx, SECTIONS)], workers)
    if done.error:
        raise done.error
    return write(ctx, done)
