"""`OUT/campaign/index.html`: the campaign on one page, plain HTML and PNG (offline, no
scripts), linked to and from the debrief's day pages (`OUT/<logger-id>/report/`).

    the coverage grid     Table 5's layout, each test point coloured by its status
                          with its counts (estimation / qualitative / refly)
    to fly again          the points to re-fly and those awaiting repeats, with the
                          manoeuvres behind them and why
    Table 6 across flights  per derivative: n, inverse-variance mean ± bound, scatter,
                          scatter/bound (flagged above 2), QUADPAN, the seed's pEst
    derivatives vs speed  a figure (figures.save)
    flights               every flight, linked to its debrief page
"""
from pathlib import Path

from ..analysis.debrief.markup import e, page
from . import rollup, testplan

STATUS_COLOURS = {testplan.COMPLETE: "#2ca02c", testplan.AWAITING: "#98df8a",
                  testplan.QUALITATIVE_ONLY: "#ffbb78", testplan.REFLY: "#d62728",
                  testplan.NOT_FLOWN: "#e0e0e0"}
VERDICT_COLOURS = {"estimation": "#2ca02c", "qualitative": "#ff7f0e", "refly": "#d62728"}
CSS = """
body{font-family:system-ui,-apple-system,"Segoe UI",Helvetica,Arial,sans-serif;margin:1.5em;
color:#222;max-width:1250px} h1{font-size:1.5em;margin-bottom:.2em}
h2{font-size:1.2em;margin-top:1.6em;border-bottom:1px solid #ccc}
table{border-collapse:collapse;margin:.5em 0 1em} td,th{border:1px solid #ccc;
padding:.25em .6em;text-align:left;vertical-align:top;font-size:.92em} th{background:#f2f2f2}
img{max-width:100%;height:auto;border:1px solid #eee} .num{text-align:right}
.small{color:#666;font-size:.85em} .grid td{text-align:center;min-width:7em}
.v{font-weight:bold;color:#fff;padding:.1em .5em;border-radius:.3em;white-space:nowrap}
.flag{color:#d62728;font-weight:bold}
"""
FIGURE = "derivatives.png"


def flight_page(root, key):
    """Link (relative to OUT/campaign/) to a flight's debrief page, or None if there is
    no debrief of its folder yet."""
    p = Path(key)
    page = Path(root) / p.parent / "report" / f"{p.stem}.html"
    return f"../{(p.parent / 'report' / (p.stem + '.html')).as_posix()}" if page.exists() \
        else None


def day_pages(root, keys):
    """[(folder, link)] of the debrief day pages of the flights' folders."""
    folders = sorted({Path(k).parent.as_posix() for k in keys})
    out = []
    for folder in folders:
        index = Path(root) / folder / "report" / "index.html"
        if index.exists():
            out.append((folder, f"../{folder}/report/index.html".replace("/./", "/")))
    return out


def _link(root, key, text, anchor=""):
    href = flight_page(root, key)
    return f'<a href="{e(href + anchor)}">{e(text)}</a>' if href else e(text)


def _grid(s):
    plan = s.plan
    cov = {(c.point.input, c.point.condition): c for c in s.coverage}
    head = "<tr><th>Control inputs</th>" + "".join(
        f"<th>{e(c.label)}<br><span class=small>priority {c.priority}</span></th>"
        for c in plan.conditions) + "<th>Comments</th></tr>"
    rows = []
    for inp in plan.inputs:
        cells = []
        for cond in plan.conditions:
            c = cov.get((inp.type, cond.name))
            if c is None:
                cells.append("<td class=small>–</td>")
                continue
            colour = STATUS_COLOURS[c.status]
            fg = "#fff" if c.status in (testplan.COMPLETE, testplan.REFLY) else "#222"
            counts = (f"{c.count('estimation')}/{c.point.repeats} usable"
                      + (f", {c.count('qualitative')} qual." if c.count("qualitative") else "")
                      + (f", {c.count('refly')} refly" if c.count("refly") else ""))
            cells.append(f'<td style="background:{colour};color:{fg}"><b>{e(c.point.cell)}'
                         f'</b><br>{e(c.status)}<br><span style="font-size:.85em">'
                         f'{e(counts)}</span></td>')
        rows.append(f"<tr><th>{e(inp.label)}</th>{''.join(cells)}"
                    f"<td class=small>{e(inp.comment)}</td></tr>")
    legend = " ".join(f'<span class=v style="background:{STATUS_COLOURS[st]};color:'
                      f'{"#fff" if st in (testplan.COMPLETE, testplan.REFLY) else "#222"}">'
                      f'{e(st)} {n}</span>' for st, n in s.counts().items())
    return (f'<table class=grid>{head}{"".join(rows)}</table><p>{legend}</p>'
            f'<p class=small>Status derived from the manoeuvres flown in each condition and '
            f'their verdicts (usable = judged for estimation); cell: Table 5\'s entry.</p>')


def _refly(root, s):
    pts = s.refly()
    if not pts:
        return "<p>Nothing to re-fly.</p>"
    items = []
    for c in pts:
        cond = s.plan.condition(c.point.condition)
        why = "; ".join(sorted({m["reasons"] for m in c.manoeuvres
                                if m["verdict"] != "estimation" and m["reasons"]}))
        ms = ", ".join(_link(root, m["flight"], f"{m['flight']} #{m['number']}",
                             f"#m{m['number']}") for m in c.manoeuvres)
        items.append(f"<li><b>{e(c.point.input.replace('_', ' '))}</b>, {e(cond.label)} "
                     f"(priority {c.point.priority}): {e(c.status)}, "
                     f"{c.count('estimation')} of {c.point.repeats} usable. {ms}"
                     + (f"<br><span class=small>{e(why)}</span>" if why else "") + "</li>")
    return "<ul>" + "".join(items) + "</ul>"


def _table6(s):
    if not s.derivatives:
        return (f"<p>No estimates of the {e(s.model)} model in the catalogue yet "
                "(ledl estimate FLIGHT.h5 saves them in the flight file).</p>")
    head = ("<tr><th>parameter</th><th>n</th><th>mean ± bound</th><th>scatter</th>"
            "<th>scatter / bound</th><th>QUADPAN</th><th>seed pEst (lag)</th><th></th></tr>")
    rows = "".join(
        "<tr>" + "".join(f"<td class=num>{e(x)}</td>" if i in (1, 2, 3, 4, 5, 6)
                         else f"<td>{e(x)}</td>" for i, x in enumerate(r[:7]))
        + f"<td class=flag>{e(r[7])}</td></tr>" for r in rollup.table_rows(s.derivatives))
    return (f"<table>{head}{rows}</table><p class=small>Model {e(s.model)}; one estimate "
            "per flight. Mean: inverse-variance weighted, its bound (Σ1/σ²)^-½; scatter: "
            "sample standard deviation; scatter/bound against the rms per-flight bound, ~1 "
            f"when the bounds are honest, flagged above {rollup.RATIO_FLAG:g}.</p>")


def _flights_table(root, s):
    head = ("<tr><th>flight</th><th>start</th><th>duration</th><th>trim speed</th>"
            "<th>powered</th><th>launch</th><th>mount</th><th>tags</th><th>manoeuvres</th>"
            "<th>usable</th><th>calibration</th></tr>")
    per = {}
    for m in s.manoeuvres:
        n, u = per.get(m["flight"], (0, 0))
        per[m["flight"]] = (n + 1, u + (m["verdict"] == "estimation"))
    rows = []
    for key, f in s.flights.items():
        n, u = per.get(key, (0, 0))
        speed = "–" if f["trim_speed"] is None else f"{f['trim_speed']:.2f} m/s"
        powered = "?" if f["powered"] is None else f"yes ({f['pedal_hz']:g} Hz)" \
            if f["powered"] else "no"
        tags = ", ".join(f"{k}={v}" for k, v in f["tag_dict"].items()) or "–"
        rows.append(f"<tr><td>{_link(root, key, key)}</td><td>{e(f['start_time'])}</td>"
                    f"<td class=num>{f['duration_s']:.0f} s</td><td class=num>{e(speed)}</td>"
                    f"<td>{e(powered)}</td><td>{e(f['launch'] or '–')}</td>"
                    f"<td>{e(f['mount'] or '–')}</td><td>{e(tags)}</td>"
                    f"<td class=num>{n}</td><td class=num>{u}</td>"
                    f"<td class=small>{e(f['calibration'])}</td></tr>")
    return f"<table>{head}{''.join(rows)}</table>"


def render(root, s, out_dir):
    """Write OUT/campaign/index.html and its figure; returns the page's path."""
    from ..analysis.figures import save, style

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    parts = [f"<h1>Campaign: {e(s.plan.title)}</h1>",
             f"<p class=small>{len(s.flights)} flights, {len(s.manoeuvres)} manoeuvres; test "
             f"card {e(s.plan.path.name if s.plan.path else 'seed Table 5')}; made by "
             "ledl campaign from the catalogue (campaign.sqlite).</p>"]
    days = day_pages(root, s.flights)
    if days:
        parts.append("<p>Day pages: " + " · ".join(
            f'<a href="{e(h)}">{e(folder)}</a>' for folder, h in days) + "</p>")
    parts += ["<h2>Test card coverage</h2>", _grid(s), "<h2>To fly again</h2>", _refly(root, s),
              "<h2>Table 6 across flights</h2>", _table6(s)]
    with style():
        fig = rollup.figure(s.derivatives, f"{s.model} model: estimates against trim airspeed")
        if fig is not None:
            save(fig, out_dir / FIGURE)
            parts.append(f'<img src="{FIGURE}" alt="derivatives against trim airspeed">'
                         "<p class=small>Bars ±2σ (the corrected bounds); band: the campaign "
                         "mean ±2σ; dashed: QUADPAN.</p>")
    parts += ["<h2>Flights</h2>", _flights_table(root, s)]
    if s.skipped:
        parts.append("<h2>Files skipped</h2><ul>" + "".join(
            f"<li>{e(x['path'])}: {e(x['problem'])}</li>" for x in s.skipped) + "</ul>")
    from ..store.atomic import atomic_path

    index = out_dir / "index.html"
    with atomic_path(index, force=True) as tmp:
        tmp.write_text(page("ledl campaign", "\n".join(parts), css=CSS), encoding="utf-8")
    return index
