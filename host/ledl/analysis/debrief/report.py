"""The evening debrief pack: a page per flight and a day page, plain HTML with the
figures as PNG files beside it (opens offline in any browser, no scripts).

    OUT/index.html                  the day page: every flight, every manoeuvre, verdicts
    OUT/flight-001.html             one flight: summary, verdict table, strip chart,
                                    one figure per manoeuvre, spectra and Table 4 modes
    OUT/flight-001/*.png            its figures

`build_report(path, out)` takes a flight file, a dump or a logger folder.
"""
import dataclasses
import datetime as dt
import html
import tempfile
from pathlib import Path

from ...errors import Exit, LedlError
from ...store.atomic import copy_file, write_text
from ..flightdata import load_flight
from ..figures import save, style
from .plots import VERDICT_COLOURS, manoeuvre_figure, spectra_figure, strip_chart
from ..frequency.spectra import TABLE4_MODES, flight_spectra, mode_table, unmatched_peaks
from ..manoeuvres.table import analyse

CSS = """
body{font-family:system-ui,-apple-system,"Segoe UI",Helvetica,Arial,sans-serif;margin:1.5em;
color:#222;max-width:1250px}
h1{font-size:1.5em;margin-bottom:.2em} h2{font-size:1.2em;margin-top:1.6em;
border-bottom:1px solid #ccc} table{border-collapse:collapse;margin:.5em 0 1em}
td,th{border:1px solid #ccc;padding:.25em .6em;text-align:left;vertical-align:top;
font-size:.92em} th{background:#f2f2f2} img{max-width:100%;height:auto;border:1px solid #eee}
.v{font-weight:bold;color:#fff;padding:.1em .5em;border-radius:.3em;white-space:nowrap}
.small{color:#666;font-size:.85em} .num{text-align:right}
@media print{img{page-break-inside:avoid} h2{page-break-after:avoid}}
"""


@dataclasses.dataclass
class FlightPage:
    name: str             # page stem, e.g. flight-001
    html: Path
    title: str
    fl: object
    manoeuvres: list
    images: list


def default_out(path):
    path = Path(path)
    return (path if path.is_dir() else path.parent) / "report"


def _flight_files(path, tmp):
    """Flight HDF5 files of `path`: itself, a folder's (recursively, not the report's
    own folder), or a dump converted into tmp."""
    path = Path(path)
    if path.is_dir():
        files = sorted(p for p in path.rglob("flight-*.h5") if "report" not in p.parts[-2:])
        if not files:
            raise LedlError(f"{path}: no flight-*.h5 files in this folder")
        return files
    if not path.exists():
        raise LedlError(f"{path}: no such file or folder")
    if path.suffix == ".dump":
        from ...store.convert import convert
        from ..calibration.file import FILE_NAME
        from ..calibration.convert import finder

        cal = path.parent / FILE_NAME  # the logger folder's calibration, as download uses
        rep = convert(path, out_dir=Path(tmp), force=True,
                      calibration=finder(cal) if cal.exists() else None)
        return [f.path for f in rep.flights]
    return [path]


def _when(fl):
    t = fl.attrs.get("start_time_unix")
    if t is None:
        return "start time unknown"
    return dt.datetime.fromtimestamp(float(t), dt.timezone.utc).strftime("%Y-%m-%d %H:%M:%S UTC")


def _verdict(v):
    colour = VERDICT_COLOURS.get(v, "#7f7f7f")
    return f'<span class="v" style="background:{colour}">{html.escape(v or "-")}</span>'


def _e(x):
    return html.escape(str(x))


def _page(title, body):
    return (f"<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<meta name=\"viewport\" content=\"width=device-width\"><title>{_e(title)}</title>"
            f"<style>{CSS}</style></head><body>\n{body}\n</body></html>\n")


def _summary(fl):
    lost = int(fl.attrs.get("lost_frames", 0) or 0)
    gaps = ", ".join(f"{a:.1f}–{b:.1f} s ({c})" for (a, b), c in
                     zip(fl.gaps, fl.gap_causes)) or "none"
    rows = [("Logger", fl.attrs.get("logger_id", "?")), ("Flight", fl.attrs.get("flight", "?")),
            ("Start", _when(fl)), ("Duration", f"{fl.duration_s:.1f} s"),
            ("Frames", f"{len(fl.time)} at {fl.rate_hz:g} Hz"),
            ("Gaps", f"{len(fl.gaps)} ({lost} frames): {gaps}"),
            ("Marks", ", ".join(f"M{k + 1} {t:.1f} s" for k, t in enumerate(fl.marks)) or "none"),
            ("Calibration", fl.calibration_summary()),
            ("Firmware", fl.attrs.get("firmware", "?")), ("Notes", fl.attrs.get("notes") or "–"),
            ("File", fl.path.name)]
    return "<table>" + "".join(f"<tr><th>{_e(k)}</th><td>{_e(v)}</td></tr>" for k, v in rows) \
        + "</table>"


def _manoeuvre_rows(manoeuvres, link=None, flight=None):
    head = ("<tr>" + ("<th>flight</th>" if flight else "") + "<th>#</th><th>manoeuvre</th>"
            "<th>start [s]</th><th>end [s]</th><th>inputs</th><th>axes excited</th>"
            "<th>verdict</th><th>why</th></tr>")
    rows = []
    for k, m in enumerate(manoeuvres, 1):
        name = _e(m.type.replace("_", " "))
        if link:
            name = f'<a href="{_e(link)}#m{k}">{name}</a>'
        rows.append("<tr>" + (f"<td>{_e(flight)}</td>" if flight else "")
                    + f"<td class=num>{k}</td><td>{name}</td><td class=num>{m.start:.1f}</td>"
                    f"<td class=num>{m.end:.1f}</td><td>{_e(', '.join(m.inputs) or '–')}</td>"
                    f"<td>{_e(', '.join(m.axes) or '–')}</td><td>{_verdict(m.verdict)}</td>"
                    f"<td>{_e('; '.join(m.reasons) or 'all checks passed')}</td></tr>")
    return head, rows


def _modes_table(spectra):
    rows = "".join(
        f"<tr><td class=num>{n}</td><td>{_e(d)}</td><td class=num>{f0:.3f}</td>"
        f"<td class=num>{'%.2f' % f if f else '–'}</td><td>{_e(', '.join(c))}</td></tr>"
        for n, f0, d, f, c in mode_table(spectra))
    extra = ", ".join(f"{f:.2f} Hz ({', '.join(c)})" for f, c in unmatched_peaks(spectra))
    return ("<table><tr><th>mode</th><th>description (seed Table 4)</th><th>predicted [Hz]"
            "</th><th>peak in flight [Hz]</th><th>seen on</th></tr>" + rows + "</table>"
            f"<p class=small>A peak within 15 % of a predicted mode is listed against it. "
            f"Other peaks: {_e(extra or 'none')}.</p>")


def render_flight(h5_path, out_dir, name):
    """Figures and page of one flight; returns its FlightPage."""
    fl = load_flight(h5_path)
    found = analyse(fl)
    img_dir = out_dir / name
    img_dir.mkdir(parents=True, exist_ok=True)
    title = f"Logger {fl.attrs.get('logger_id', '?')} · flight {fl.attrs.get('flight', '?')}"
    images = [save(strip_chart(fl, found, f"{title} · {_when(fl)}"), img_dir / "strip.png")]
    parts = [f"<p><a href=\"index.html\">← day page</a></p><h1>{_e(title)}</h1>"
             f"<p class=small>{_e(_when(fl))}</p>", "<h2>Summary</h2>", _summary(fl),
             "<h2>Manoeuvres</h2>"]
    head, rows = _manoeuvre_rows(found)
    parts.append(f"<table>{head}{''.join(rows)}</table>" if rows else
                 "<p>No manoeuvres found (no marks and no control inputs beyond trim).</p>")
    parts += ["<h2>Whole flight</h2>", f'<img src="{name}/strip.png" alt="strip chart">',
              "<p class=small>Shaded: manoeuvres in their verdict colour (green estimation, "
              "amber qualitative, red re-fly), grey hatched: missing frames; dashed: pilot "
              "marks.</p>"]
    reuse = {}
    for k, m in enumerate(found, 1):
        png = save(manoeuvre_figure(fl, m, k, reuse=reuse), img_dir / f"manoeuvre-{k:02d}.png")
        images.append(png)
        reasons = "; ".join(m.reasons) or "all checks passed"
        parts.append(f'<h2 id="m{k}">{k}. {_e(m.type.replace("_", " "))} '
                     f'{_verdict(m.verdict)}</h2><p>{_e(reasons)}'
                     f'</p><img src="{name}/{png.name}" alt="manoeuvre {k}">')
    parts += _estimate_section(h5_path, img_dir, name, images)
    spectra = flight_spectra(fl)
    if spectra:
        images.append(save(spectra_figure(fl, spectra, TABLE4_MODES), img_dir / "spectra.png"))
        parts += ["<h2>Spectra and structural modes</h2>",
                  f'<img src="{name}/spectra.png" alt="power spectra">', _modes_table(spectra)]
    page = write_text(out_dir / f"{name}.html", _page(title, "\n".join(parts)), force=True)
    return FlightPage(name, page, title, fl, found, images)


def _estimate_section(h5_path, img_dir, name, images):
    """The stability derivatives `ledl estimate` saved with the flight (Table 6 layout,
    and its fit plot like the seed's Figs. 8-9), when there are any."""
    from ..estimate.results import read_hdf5, table

    saved = read_hdf5(h5_path)
    if not saved:
        return []
    order = [k for k in ("rigid", "lag") if k in saved] + [k for k in saved
                                                           if k not in ("rigid", "lag")]
    parts = ["<h2>Stability derivatives (ledl estimate)</h2>",
             f"<pre>{_e(table({k: saved[k] for k in order}))}</pre>"]
    stem = Path(h5_path).with_suffix("")
    for plot in sorted(stem.parent.glob(f"{stem.name}-estimate-*.png")):
        copy = copy_file(plot, img_dir / plot.name, force=True)
        images.append(copy)
        parts.append(f'<img src="{name}/{copy.name}" alt="measured and fitted outputs">')
    return parts


def _page_names(files):
    stems = [p.stem for p in files]
    if len(set(stems)) == len(stems):
        return stems
    return [f"{p.parent.name}-{p.stem}" for p in files]


def _day_page(pages, problems):
    counts = lambda ms, v: sum(m.verdict == v for m in ms)  # noqa: E731
    refly = [(p, k, m) for p in pages for k, m in enumerate(p.manoeuvres, 1)
             if m.verdict == "refly"]
    parts = ["<h1>Debrief: flights and manoeuvres</h1>",
             f"<p class=small>{len(pages)} flight(s); made by ledl report.</p>",
             "<h2>To re-fly</h2>"]
    parts.append("<ul>" + "".join(
        f'<li><a href="{p.name}.html#m{k}">{_e(p.title)}, {k}. '
        f'{_e(m.type.replace("_", " "))}</a>: {_e("; ".join(m.reasons))}</li>'
        for p, k, m in refly) + "</ul>" if refly else "<p>Nothing.</p>")
    parts.append("<h2>Flights</h2><table><tr><th>flight</th><th>start</th><th>duration</th>"
                 "<th>gaps</th><th>marks</th><th>manoeuvres</th><th>estimation</th>"
                 "<th>qualitative</th><th>refly</th></tr>")
    for p in pages:
        ms = p.manoeuvres
        parts.append(f'<tr><td><a href="{p.name}.html">{_e(p.title)}</a></td>'
                     f"<td>{_e(_when(p.fl))}</td><td class=num>{p.fl.duration_s:.0f} s</td>"
                     f"<td class=num>{len(p.fl.gaps)}</td><td class=num>{len(p.fl.marks)}</td>"
                     f"<td class=num>{len(ms)}</td><td class=num>{counts(ms, 'estimation')}</td>"
                     f"<td class=num>{counts(ms, 'qualitative')}</td>"
                     f"<td class=num>{counts(ms, 'refly')}</td></tr>")
    parts.append("</table><h2>Every manoeuvre</h2>")
    rows, head = [], ""
    for p in pages:
        head, r = _manoeuvre_rows(p.manoeuvres, f"{p.name}.html", p.title)
        rows += r
    parts.append(f"<table>{head}{''.join(rows)}</table>" if rows else "<p>No manoeuvres.</p>")
    if problems:
        parts.append("<h2>Not reported</h2><ul>" + "".join(f"<li>{_e(x)}</li>" for x in problems)
                     + "</ul>")
    for p in pages:
        parts.append(f'<h2>{_e(p.title)}</h2><a href="{p.name}.html">'
                     f'<img src="{p.name}/strip.png" alt="{_e(p.title)} strip chart"></a>')
    return _page("ledl debrief", "\n".join(parts))


class ReportIncomplete(LedlError):
    """The pack is written without the flights that could not be read (`skipped`: one
    line each); exit DATA_LOST, as damage that cost data."""
    exit = Exit.DATA_LOST

    def __init__(self, index, skipped):
        self.index, self.skipped = index, skipped
        super().__init__(f"{index} written without {len(skipped)} damaged flight(s)")


def build_report(path, out=None):
    """Write the debrief pack for a flight file, a dump or a logger folder; returns the
    path of OUT/index.html. ReportIncomplete (after writing) when flights of a folder
    or dump were skipped because they could not be read."""
    out = Path(out) if out else default_out(path)
    with tempfile.TemporaryDirectory(prefix="ledl-report-") as tmp:
        files = _flight_files(path, tmp)
        out.mkdir(parents=True, exist_ok=True)
        pages, problems = [], []
        for h5, name in zip(files, _page_names(files)):
            try:
                with style():
                    pages.append(render_flight(h5, out, name))
            except LedlError as exc:
                if len(files) == 1:
                    raise
                problems.append(str(exc))
    index = write_text(out / "index.html", _day_page(pages, problems), force=True)
    if problems:
        raise ReportIncomplete(index, problems)
    return index
