"""The structural modes found in flight beside the seed's Table 4, with their damping
(`ledl modes`' analysis), the stabilisation diagram, and modes.json for the day page's
modal damping of each flight (day_table).

Output-only modal analysis wants the structure shaken by turbulence and the pilot, not
by the manoeuvres' inputs: the page analyses the longest stretch clear of manoeuvres (5 s
before each to 10 s after), when it is two minutes or more, and otherwise says so (a
test card's flight with a manoeuvre every 30 s has none: `ledl modes --window` then)."""
import json

from ....store.atomic import atomic_path
from ..markup import e
from ..section import Section

DATA_FILE = "modes.json"      # in the page's folder: what the day page lists
CLEAR_BEFORE_S, CLEAR_AFTER_S = 5.0, 10.0    # a manoeuvre's input and its response
MIN_STRETCH_S = 120.0         # two bootstrap blocks of 60 s (ModalSettings.segment_s)


def section(ctx):
    from ...frequency import FrequencyError
    from ...frequency.modes import flight_modes, modal_channels
    from ...frequency.output import modes_dict
    from ...frequency.plots import stabilisation_figure
    from ...frequency.spectra import TABLE4_MODES

    if not modal_channels(ctx.fl):
        return None
    window = quiet_stretch(ctx.fl.time, ctx.manoeuvres)
    if window is None:
        return Section(["<h2>Structural modes</h2>", "<p>No stretch of two minutes clear "
                        "of manoeuvres: the modes need the structure shaken by the air and "
                        "the pilot alone (<code>ledl modes --window START:END</code> on "
                        "another flight or stretch).</p>"])
    try:
        res = flight_modes(ctx.fl, window)
    except FrequencyError as exc:
        return Section(["<h2>Structural modes</h2>", f"<p>{e(exc)}</p>"])
    fig = ctx.figure("stabilisation.png", stabilisation_figure, res)
    data = ctx.img_dir / DATA_FILE
    ctx.img_dir.mkdir(parents=True, exist_ok=True)
    with atomic_path(data, force=True) as tmp:
        tmp.write_text(json.dumps(modes_dict(ctx.h5_path, res)))
    return Section(["<h2>Structural modes (SSI-COV, output only)</h2>",
                    _table(res, TABLE4_MODES), fig.img("stabilisation diagram")],
                   [fig], [data])


def quiet_stretch(time, manoeuvres):
    """(start, end) s of the longest stretch clear of every manoeuvre, or None when
    shorter than MIN_STRETCH_S."""
    if not len(time):
        return None
    busy = sorted((m.start - CLEAR_BEFORE_S, m.end + CLEAR_AFTER_S) for m in manoeuvres)
    edges, t = [], float(time[0])
    for a, b in busy:
        if a > t:
            edges.append((t, a))
        t = max(t, b)
    edges.append((t, float(time[-1])))
    start, end = max(edges, key=lambda w: w[1] - w[0])
    return (start, end) if end - start >= MIN_STRETCH_S else None


def _pm(value, bound, digits=3):
    if bound is None or bound != bound:
        return f"{value:.{digits}f}"
    return f"{value:.{digits}f} ± {bound:.{digits}f}"


def _table(res, table4):
    by_number = {}
    for m in res.modes:
        if m.kind == "mode" and m.table4:
            by_number.setdefault(m.table4, []).append(m)
    rows = []
    for number, f0, desc in table4:
        found = by_number.get(number, [])
        cells = ("<td>–</td><td>–</td><td></td>" if not found else
                 "<td class=num>" + "<br>".join(_pm(m.freq_hz, m.freq_bound) for m in found)
                 + "</td><td class=num>" + "<br>".join(_pm(m.damping, m.damping_bound)
                                                        for m in found)
                 + "</td><td>" + "<br>".join(e(", ".join(m.channels)) for m in found) + "</td>")
        rows.append(f"<tr><td class=num>{number}</td><td>{e(desc)}</td>"
                    f"<td class=num>{f0:.3f}</td>{cells}</tr>")
    others = [m for m in res.modes if m.kind == "harmonic" or not m.table4]
    extra = "".join(
        f"<li>{e(m.kind)} {_pm(m.freq_hz, m.freq_bound)} Hz, damping "
        f"{_pm(m.damping, m.damping_bound)}: {e(m.note or ', '.join(m.channels))}</li>"
        for m in others)
    pairs = "".join(f"<li>Table 4 {p['table4'][0]}/{p['table4'][1]}: {e(p['note'])}</li>"
                    for p in res.pairs)
    return ("<table><tr><th>mode</th><th>description (seed Table 4)</th><th>predicted [Hz]"
            "</th><th>in flight [Hz]</th><th>damping ratio</th><th>seen on</th></tr>"
            + "".join(rows) + "</table>"
            + (f"<p>Not in Table 4:</p><ul>{extra}</ul>" if extra else "")
            + f"<ul>{pairs}</ul><p class=small>Window {res.window[0]:.0f}–"
              f"{res.window[1]:.0f} s; ± one standard deviation (bootstrap over 60-s blocks "
              "and model orders).</p>")


def day_table(pages):
    """The day page's modal damping of each flight (the start of a damping-against-
    airspeed plot): one row per flight that has a modes.json."""
    rows = []
    for p in pages:
        path = p.html.parent / p.name / DATA_FILE
        if not path.exists():
            continue
        modes = [m for m in json.loads(path.read_text())["modes"] if m["kind"] == "mode"]
        cells = ", ".join(
            f"{m['frequency_hz']:.2f} Hz ζ {m['damping']:.2f}"
            + (f"±{m['damping_bound']:.2f}" if m["damping_bound"] is not None else "")
            + (f" (T4 {m['table4']})" if m["table4"] else "") for m in modes)
        speed = p.fl.channels.get("airspeed")
        v = (f"{float(_median(speed)):.1f} {p.fl.units.get('airspeed', '')}"
             if speed is not None else "–")
        rows.append(f'<tr><td><a href="{p.name}.html">{e(p.title)}</a></td>'
                    f"<td class=num>{v}</td><td>{e(cells or 'none found')}</td></tr>")
    if not rows:
        return ""
    return ("<h2>Modal damping</h2><table><tr><th>flight</th><th>airspeed [median]</th>"
            "<th>modes: frequency, damping ratio ± 1σ, Table 4 mode</th></tr>"
            + "".join(rows) + "</table>")


def _median(x):
    import numpy as np

    return np.nanmedian(x)
