"""A Bode page per rudder or elevator sweep (magnitude, phase, coherence; the fit drawn
over the data; frequencies of coherence below 0.8 grey) and its table: reliable band,
fit cost J, delay, the rudder's authority bandwidth, and the Dutch roll against the
estimator's models when the flight holds them (docs/FREQUENCY.md)."""
from ..markup import e
from ..section import Section


def section(ctx):
    from ...frequency.sweeps import SWEEP_TYPES, flight_sweeps

    if not any(m.type in SWEEP_TYPES for m in ctx.manoeuvres):
        return None
    from ...frequency import rigid
    from ...frequency.plots import bode_figure
    from ..eigen import references

    sweeps = flight_sweeps(ctx.fl, ctx.manoeuvres)
    parts, figures = ["<h2>Frequency sweeps</h2>"], []
    for sw in sweeps:
        fig = ctx.figure(f"bode-{sw.number}.png", bode_figure, sw)
        figures.append(fig)
        parts += [f'<h3 id="bode{sw.number}">{sw.number}. {e(sw.input)} sweep, '
                  f"{sw.start:.1f}–{sw.end:.1f} s ({e(sw.verdict)})</h3>",
                  fig.img(f"Bode plot of sweep {sw.number}"), _table(sw)]
    rows = rigid.compare(sweeps, references(ctx.h5_path))
    if any(r["comparisons"] for r in rows):
        parts.append(_rigid(rows))
    return Section(parts, figures)


def _table(sw):
    rows = []
    for r in sw.responses:
        band = r.reliable_band()
        f = sw.fits.get(r.output)
        fit = (f"{f.cost:.0f}{' (poor)' if f.cost > 100 else ''}", f"{f.delay_s:.3f}",
               "%d/%d" % f.layout.order[::-1]) if f else ("–", "–", "–")
        rows.append(f"<tr><td>{e(r.output)}</td><td>{e(r.channel)}</td><td>{e(r.units)}"
                    f"</td><td class=num>{'%.2f–%.2f' % band if band else 'none'}</td>"
                    + "".join(f"<td class=num>{x}</td>" for x in fit) + "</tr>")
    bw = sw.bandwidth or {}
    note = ""
    if bw.get("frequency_hz"):
        note = (f"<p>Rudder authority bandwidth (tail side bending per degree of rudder "
                f"3 dB below its 0.2–0.4 Hz level): <b>{bw['frequency_hz']:.2f} Hz</b>"
                f"{' or more (the reliable data end there)' if bw['limited_by_data'] else ''}."
                "</p>")
    notes = "".join(f"<p class=small>{e(n)}</p>" for n in sw.notes)
    return ("<table><tr><th>output</th><th>channel</th><th>units</th><th>reliable band "
            "[Hz]</th><th>fit J</th><th>delay [s]</th><th>zeros/poles</th></tr>"
            + "".join(rows) + "</table>" + note + notes)


def _rigid(rows):
    out = ["<h3>Rigid-body modes: sweeps against the estimates</h3><ul>"]
    for row in rows:
        for c in row["comparisons"]:
            verdict = {True: "agree within bounds", False: "do <b>not</b> agree within bounds",
                       None: "not comparable"}[c["agree"]]
            out.append(f"<li>{e(row['mode'].replace('_', ' '))}, sweep {row['sweep']} "
                       f"({e(row['output'])} fit) and {e(c['source'])}: {verdict}</li>")
    return "".join(out) + "</ul>"
