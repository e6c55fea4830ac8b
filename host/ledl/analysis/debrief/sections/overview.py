"""The flight page's first sections: what was flown and how it was judged."""
from .. import plots
from ..markup import e, manoeuvre_rows, verdict, when
from ..section import Section


def heading(ctx):
    fl = ctx.fl
    return Section([f'<p><a href="index.html">← day page</a></p><h1>{e(ctx.title)}</h1>'
                    f"<p class=small>{e(when(fl))}</p>", "<h2>Summary</h2>", _summary(fl)])


def _summary(fl):
    lost = int(fl.attrs.get("lost_frames", 0) or 0)
    gaps = ", ".join(f"{a:.1f}–{b:.1f} s ({c})" for (a, b), c in
                     zip(fl.gaps, fl.gap_causes)) or "none"
    rows = [("Logger", fl.attrs.get("logger_id", "?")), ("Flight", fl.attrs.get("flight", "?")),
            ("Start", when(fl)), ("Duration", f"{fl.duration_s:.1f} s"),
            ("Frames", f"{len(fl.time)} at {fl.rate_hz:g} Hz"),
            ("Gaps", f"{len(fl.gaps)} ({lost} frames): {gaps}"),
            ("Marks", ", ".join(f"M{k + 1} {t:.1f} s" for k, t in enumerate(fl.marks)) or "none"),
            ("Calibration", fl.calibration_summary()),
            ("Firmware", fl.attrs.get("firmware", "?")), ("Notes", fl.attrs.get("notes") or "–"),
            ("File", fl.path.name)]
    return "<table>" + "".join(f"<tr><th>{e(k)}</th><td>{e(v)}</td></tr>" for k, v in rows) \
        + "</table>"


def manoeuvre_table(ctx):
    head, rows = manoeuvre_rows(ctx.manoeuvres)
    return Section(["<h2>Manoeuvres</h2>",
                    f"<table>{head}{''.join(rows)}</table>" if rows else
                    "<p>No manoeuvres found (no marks and no control inputs beyond trim).</p>"])


def whole_flight(ctx):
    strip = ctx.figure("strip.png", plots.strip_chart, ctx.fl, ctx.manoeuvres,
                       f"{ctx.title} · {when(ctx.fl)}")
    return Section(["<h2>Whole flight</h2>", strip.img("strip chart"),
                    "<p class=small>Shaded: manoeuvres in their verdict colour (green "
                    "estimation, amber qualitative, red re-fly), grey hatched: missing frames; "
                    "dashed: pilot marks.</p>"], [strip])


def manoeuvre_figures(ctx):
    """A heading, the verdict's reasons and a figure per manoeuvre (the seed's Fig. 6)."""
    parts, jobs = [], []
    for k, m in enumerate(ctx.manoeuvres, 1):
        # one batch a layout: a worker draws the next on the figure it kept
        job = ctx.figure(f"manoeuvre-{k:02d}.png", plots.kept_manoeuvre_figure, ctx.fl, m, k,
                         batch=plots.manoeuvre_batch(ctx.fl, m))
        jobs.append(job)
        reasons = "; ".join(m.reasons) or "all checks passed"
        parts.append(f'<h2 id="m{k}">{k}. {e(m.type.replace("_", " "))} '
                     f'{verdict(m.verdict)}</h2><p>{e(reasons)}</p>'
                     + job.img(f"manoeuvre {k}"))
    return Section(parts, jobs) if parts else None
