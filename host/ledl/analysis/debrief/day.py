"""The day page: what to re-fly first, then every flight and every manoeuvre."""
from .markup import e, manoeuvre_rows, page, when
from .sections.modes import day_table


def day_page(pages, skipped):
    """HTML of OUT/index.html from the flights' FlightPages and the flights not reported."""
    refly = [(p, k, m) for p in pages for k, m in enumerate(p.manoeuvres, 1)
             if m.verdict == "refly"]
    parts = ["<h1>Debrief: flights and manoeuvres</h1>",
             f"<p class=small>{len(pages)} flight(s); made by ledl report.</p>",
             *_campaign_link(pages),
             "<h2>To re-fly</h2>"]
    parts.append("<ul>" + "".join(
        f'<li><a href="{p.name}.html#m{k}">{e(p.title)}, {k}. '
        f'{e(m.type.replace("_", " "))}</a>: {e("; ".join(m.reasons))}</li>'
        for p, k, m in refly) + "</ul>" if refly else "<p>Nothing.</p>")
    parts.append(_flights_table(pages))
    parts.append(day_table(pages))            # each flight's modal damping
    parts.append("<h2>Every manoeuvre</h2>")
    rows, head = [], ""
    for p in pages:
        head, r = manoeuvre_rows(p.manoeuvres, f"{p.name}.html", p.title)
        rows += r
    parts.append(f"<table>{head}{''.join(rows)}</table>" if rows else "<p>No manoeuvres.</p>")
    if skipped:
        parts.append("<h2>Not reported</h2><ul>" + "".join(f"<li>{e(x)}</li>" for x in skipped)
                     + "</ul>")
    for p in pages:
        parts.append(f'<h2>{e(p.title)}</h2><a href="{p.name}.html">'
                     f'<img src="{p.name}/strip.png" alt="{e(p.title)} strip chart"></a>')
    return page("ledl debrief", "\n".join(parts))


def _campaign_link(pages):
    """A link to OUT/campaign/index.html (ledl campaign, docs/CAMPAIGN.md) when this is a
    logger folder's report (OUT/<id>/report/) and the campaign page is there."""
    out = pages[0].html.parent if pages else None
    if out is None or not (out.parent.parent / "campaign" / "index.html").is_file():
        return []
    return ['<p><a href="../../campaign/index.html">The campaign</a>: every flight, the test '
            "card's coverage, Table 6 across flights</p>"]


def _flights_table(pages):
    def count(ms, v):
        return sum(m.verdict == v for m in ms)

    rows = ["<h2>Flights</h2><table><tr><th>flight</th><th>start</th><th>duration</th>"
            "<th>gaps</th><th>marks</th><th>manoeuvres</th><th>estimation</th>"
            "<th>qualitative</th><th>refly</th></tr>"]
    for p in pages:
        ms = p.manoeuvres
        rows.append(f'<tr><td><a href="{p.name}.html">{e(p.title)}</a></td>'
                    f"<td>{e(when(p.fl))}</td><td class=num>{p.fl.duration_s:.0f} s</td>"
                    f"<td class=num>{len(p.fl.gaps)}</td><td class=num>{len(p.fl.marks)}</td>"
                    f"<td class=num>{len(ms)}</td><td class=num>{count(ms, 'estimation')}</td>"
                    f"<td class=num>{count(ms, 'qualitative')}</td>"
                    f"<td class=num>{count(ms, 'refly')}</td></tr>")
    return "".join(rows) + "</table>"
