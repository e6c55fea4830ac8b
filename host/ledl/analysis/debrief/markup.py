"""The debrief's HTML: one style sheet, escaping, the page frame and the small pieces
every page uses (verdict badges, the manoeuvre table). Plain HTML and CSS, no scripts."""
import datetime as dt
import html

from .plots import VERDICT_COLOURS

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


def e(x):
    """Text made safe for HTML."""
    return html.escape(str(x))


def page(title, body, css=CSS):
    """A whole HTML page (the campaign's pages pass their own style sheet)."""
    return (f"<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<meta name=\"viewport\" content=\"width=device-width\"><title>{e(title)}</title>"
            f"<style>{css}</style></head><body>\n{body}\n</body></html>\n")


def img(src, alt):
    return f'<img src="{e(src)}" alt="{e(alt)}">'


def when(fl):
    """The flight's start as a reader wants it, in UTC."""
    t = fl.attrs.get("start_time_unix")
    if t is None:
        return "start time unknown"
    return dt.datetime.fromtimestamp(float(t), dt.timezone.utc).strftime("%Y-%m-%d %H:%M:%S UTC")


def verdict(v):
    colour = VERDICT_COLOURS.get(v, "#7f7f7f")
    return f'<span class="v" style="background:{colour}">{e(v or "-")}</span>'


def manoeuvre_rows(manoeuvres, link=None, flight=None):
    """(header row, [row]) of a manoeuvre table; numbered from 1 as the figures are;
    link: the flight page the names point into; flight: a first column naming it."""
    head = ("<tr>" + ("<th>flight</th>" if flight else "") + "<th>#</th><th>manoeuvre</th>"
            "<th>start [s]</th><th>end [s]</th><th>inputs</th><th>axes excited</th>"
            "<th>verdict</th><th>why</th></tr>")
    rows = []
    for k, m in enumerate(manoeuvres, 1):
        name = e(m.type.replace("_", " "))
        if link:
            name = f'<a href="{e(link)}#m{k}">{name}</a>'
        rows.append("<tr>" + (f"<td>{e(flight)}</td>" if flight else "")
                    + f"<td class=num>{k}</td><td>{name}</td><td class=num>{m.start:.1f}</td>"
                    f"<td class=num>{m.end:.1f}</td><td>{e(', '.join(m.inputs) or '–')}</td>"
                    f"<td>{e(', '.join(m.axes) or '–')}</td><td>{verdict(m.verdict)}</td>"
                    f"<td>{e('; '.join(m.reasons) or 'all checks passed')}</td></tr>")
    return head, rows
