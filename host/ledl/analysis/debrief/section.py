"""What a section of a flight page is (docs/REPORT.md "Adding a section").

A section is a module-level function `section(ctx) -> Section | None` (None: nothing to
show for this flight). It gets a FlightContext (the flight read once, its manoeuvres
found once) and returns its HTML parts and the figures it wants, as FigureJobs; it does
not draw them or write the page. The renderer (render.py) runs the sections and then
their figures in worker processes, all of them at once, so a section may compute and
import what it needs without slowing the others down.
"""
import dataclasses
from pathlib import Path
from typing import Callable, NamedTuple

from .markup import img


class FigureJob(NamedTuple):
    """One figure to draw: `draw(*args)` returns a matplotlib Figure, saved at `path`
    (format from the extension, figures.save). draw must be a module-level function and
    args picklable; ctx.fl and ctx.manoeuvres travel to the workers by reference."""
    draw: Callable
    args: tuple
    path: Path
    src: str              # the path as the page refers to it (relative to the page)
    batch: str = None     # jobs of one batch are drawn by one worker where they can be
                          # (figures of one layout drawn again on the worker's kept one)

    def img(self, alt):
        return img(self.src, alt)


@dataclasses.dataclass
class Section:
    parts: list                                        # HTML strings, in page order
    figures: list = dataclasses.field(default_factory=list)   # FigureJobs
    files: list = dataclasses.field(default_factory=list)     # files it wrote itself
    pages: dict = dataclasses.field(default_factory=dict)     # pages of its own:
    # {ctx.page_name(...): (title, body HTML)}, written whole with the flight's page


@dataclasses.dataclass(eq=False)
class FlightContext:
    """What every section of a flight page gets."""
    h5_path: Path         # the flight file (a dump's flights: converted in a temp dir)
    fl: object            # flightdata.FlightData
    manoeuvres: list      # judged, numbered from 1 on the page
    out_dir: Path         # the pack's folder (index.html, NAME.html, NAME/)
    name: str             # page stem, e.g. flight-001
    title: str            # "Logger 7 · flight 1"

    @property
    def img_dir(self):
        """Where this page's figures and files go."""
        return self.out_dir / self.name

    def figure(self, filename, draw, *args, batch=None):
        """A FigureJob for NAME/filename: `ctx.figure("spectra.png", spectra_figure, ...)`."""
        return FigureJob(draw, args, self.img_dir / filename, f"{self.name}/{filename}",
                         batch)

    def page_name(self, what):
        """A page of the section's own beside the flight's: flight-001-<what>.html (its
        figures' src work the same from there)."""
        return f"{self.name}-{what}.html"

    def src(self, path):
        """How the page refers to a file of img_dir."""
        return f"{self.name}/{Path(path).name}"
