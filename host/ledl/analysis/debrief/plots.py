"""Debrief figures: one small function per figure, panels configured by tables.

matplotlib through the Figure API on the Agg canvas: no pyplot state, no display, no
figure left open; `save` writes a PNG without a timestamp, so the same flight gives the
same bytes. Every axis says what it shows and in which units (the file's `units`).
"""
import fnmatch

import numpy as np

from ..figures import grid_lines, new_figure, style, unit_label

VERDICT_COLOURS = {"estimation": "#2ca02c", "qualitative": "#f0a020", "refly": "#d62728",
                   "": "#7f7f7f"}
GAP_COLOUR = "#b0b0b0"
MARK_COLOUR = "#5050a0"
AXIS_WORDS = {("gyro", "x"): "roll rate p", ("gyro", "y"): "pitch rate q",
              ("gyro", "z"): "yaw rate r", ("accel", "x"): "longitudinal accel",
              ("accel", "y"): "lateral accel", ("accel", "z"): "normal accel"}

# (panel title, channel selectors): a name, a glob ("gyro*") or glob@axis ("accel*@z")
STRIP_PANELS = (
    ("Controls", ("elevator", "rudder", "aileron")),
    ("Rates", ("gyro*",)),
    ("Lateral accel", ("accel*@y",)),
    ("Normal accel", ("accel*@z",)),
    ("Longitudinal accel", ("accel*@x",)),
    ("Wing bending", ("rwing", "lwing")),
    ("Tail-boom bending", ("tail_up", "tail_side")),
    ("Air angles", ("alpha", "beta")),
    ("Airspeed", ("airspeed",)),
)
LATERAL_PANELS = (
    ("Rates", ("gyro*",)),
    ("Sideslip", ("beta",)),
    ("Lateral accel", ("accel*@y",)),
    ("Tail-boom side bending", ("tail_side",)),
    ("Wing bending", ("rwing", "lwing")),
)
LONGITUDINAL_PANELS = (
    ("Rates", ("gyro*",)),
    ("Normal accel", ("accel*@z", "accel*@x")),
    ("Angle of attack", ("alpha",)),
    ("Airspeed", ("airspeed",)),
    ("Tail-boom up bending", ("tail_up",)),
    ("Wing bending", ("rwing", "lwing")),
)
SPECTRUM_PANELS = (
    ("Strain gauges", ("rwing", "lwing", "tail_up", "tail_side")),
    ("Rate gyros", ("gyro*",)),
)


def channel_label(fl, name):
    axis = fl.axes.get(name, "none")
    for kind in ("gyro", "accel"):
        if name.startswith(kind) and (kind, axis) in AXIS_WORDS:
            return f"{AXIS_WORDS[(kind, axis)]} ({name})"
    return name


def select(fl, selectors):
    """Channel names of fl matching the selectors, in the order given, no repeats."""
    out = []
    for sel in selectors:
        pattern, _, axis = sel.partition("@")
        for name in fl.channels:
            if fnmatch.fnmatchcase(name, pattern) and name not in out and \
                    (not axis or fl.axes.get(name) == axis):
                out.append(name)
    return out


def layout(fl, panels):
    """[(title, [channels])] of the panels that have any channel in this flight."""
    rows = [(title, select(fl, sels)) for title, sels in panels]
    return [(t, names) for t, names in rows if names]


def _grid_axes(axes, t0, t1):
    """One time axis for a stack of panels, nine ticks labelled on the bottom panel; five
    y ticks a panel; the grid lines at the ticks drawn as one collection a panel. The
    upper panels get no x tick objects at all, no tick draws a grid line (a tick is a
    mark, a grid line and two labels: most of a figure's drawing time)."""
    from matplotlib.ticker import FixedLocator, MaxNLocator, NullLocator

    xs = [x for x in MaxNLocator(9).tick_values(t0, t1) if t0 <= x <= t1]
    for ax in axes:
        ax.set_xlim(t0, t1)
        ax.xaxis.set_major_locator(NullLocator())
        lo, hi = ax.get_ylim()                 # autoscaled now; the grid does not move it
        ys = [y for y in MaxNLocator(5).tick_values(lo, hi) if lo <= y <= hi]
        ax.yaxis.set_major_locator(FixedLocator(ys))
        grid_lines(ax, xs, ys)
    axes[-1].xaxis.set_major_locator(FixedLocator(xs))


def _plot_panel(ax, fl, title, names, sl):
    units = {fl.units.get(n, "count") for n in names}
    t = fl.time[sl]
    for name in names:
        label = channel_label(fl, name)
        if len(units) > 1:
            label += f" [{unit_label(fl.units.get(name))}]"
        ax.plot(t, fl.channels[name][sl], lw=0.9, label=label)
    ylabel = title if len(units) > 1 else f"{title}\n[{unit_label(units.pop())}]"
    ax.set_ylabel(ylabel)
    labels = [ln.get_label() for ln in ax.get_lines()]
    kept = ax.get_legend()       # a kept figure's: still right when the labels are the same
    if kept and [t.get_text() for t in kept.get_texts()] != labels:
        kept.remove()
        kept = None
    if labels and not kept:
        ax.legend(loc="upper right", ncol=min(4, len(names)), framealpha=0.8)


def _decorate(axes, fl, manoeuvres, t0, t1, label_manoeuvres=True):
    """Gaps shaded grey, marks as dashed lines, manoeuvres in their verdict colour (a
    collection of each per panel)."""
    from matplotlib.collections import LineCollection, PolyCollection

    def bands(spans):
        return [[(a, 0), (a, 1), (b, 1), (b, 0)] for a, b in spans]

    gaps = [(g0, g1) for g0, g1 in fl.gaps if g1 >= t0 and g0 <= t1]
    shown = [m for m in manoeuvres if m.end >= t0 and m.start <= t1]
    marks = [tm for tm in fl.marks if t0 <= tm <= t1]
    for ax in axes:
        across = ax.get_xaxis_transform()     # x in data, y from bottom (0) to top (1)
        if gaps:
            ax.add_collection(PolyCollection(bands(gaps), transform=across, hatch="//",
                                             facecolors=GAP_COLOUR, edgecolors=GAP_COLOUR,
                                             alpha=0.6, linewidths=0), autolim=False)
        if shown:
            ax.add_collection(PolyCollection(
                bands((m.start, m.end) for m in shown), transform=across, alpha=0.18,
                linewidths=0, facecolors=[VERDICT_COLOURS.get(m.verdict, "#7f7f7f")
                                          for m in shown]), autolim=False)
        if marks:
            ax.add_collection(LineCollection([[(tm, 0), (tm, 1)] for tm in marks],
                                             transform=across, colors=MARK_COLOUR,
                                             linestyles="--", linewidths=0.9),
                              autolim=False)
    top = axes[0]
    room = (t1 - t0) / 50  # labels closer than this would overlap: the later is left out
    last = -np.inf
    for k, tm in enumerate(fl.marks):
        if t0 <= tm <= t1 and tm - last >= room:
            last = tm
            top.annotate(f"M{k + 1}", (tm, 1.0), xycoords=("data", "axes fraction"),
                         xytext=(2, 2), textcoords="offset points", fontsize=8,
                         color=MARK_COLOUR)
    if label_manoeuvres:
        last = -np.inf
        for k, m in enumerate(manoeuvres):
            mid = (m.start + m.end) / 2
            if m.end >= t0 and m.start <= t1 and mid - last >= room:
                last = mid
                top.annotate(f"{k + 1}", ((m.start + m.end) / 2, 1.0),
                             xycoords=("data", "axes fraction"), xytext=(0, 10),
                             textcoords="offset points", ha="center", fontsize=8,
                             fontweight="bold", color=VERDICT_COLOURS.get(m.verdict))


def _blank(fig):
    """Empty the axes of a figure made by _time_panels for drawing again: its Axes and
    their tick objects (most of a figure's cost) are kept, and the legends, which
    _plot_panel keeps where the same lines are drawn again (the colour cycle restarts)."""
    for ax in fig.axes:
        for artist in [*ax.lines, *ax.patches, *ax.texts, *ax.collections]:
            artist.remove()
        ax.set_prop_cycle(None)
    return list(fig.axes)


def _time_panels(fl, panels, t0, t1, width, title, manoeuvres, label_manoeuvres=True,
                 reuse=None):
    """reuse: a dict in which figures are kept by layout and drawn again when the next
    call has the same panels (a report's manoeuvre figures); save before the next call."""
    rows = layout(fl, panels)
    key = (width, len(rows))       # a kept figure serves any layout of as many panels
    with style():
        if reuse is not None and key in reuse:
            fig = reuse[key]
            axes = _blank(fig)
        else:
            fig = new_figure(width, 0.4 + 1.55 * max(1, len(rows)))
            axes = fig.subplots(max(1, len(rows)), 1, squeeze=False)[:, 0]
            if reuse is not None:
                reuse[key] = fig
        sl = slice(*np.searchsorted(fl.time, [t0, t1 + 1e-9]))
        for ax, (ptitle, names) in zip(axes, rows):
            _plot_panel(ax, fl, ptitle, names, sl)
            ax.relim()
            ax.autoscale_view()
        _grid_axes(list(axes), t0, t1)
        _decorate(list(axes), fl, manoeuvres, t0, t1, label_manoeuvres)
        axes[-1].set_xlabel("time since flight start [s]")
        fig.suptitle(title, fontsize=11, y=1 - 0.12 / fig.get_figheight(), va="top")
    return fig


def leftover_panels(fl, panels, skip=("vref", "spare"), per_panel=4):
    """Panels for the channels no panel of the table shows (a flight whose header was
    lost has only ch00..ch15), by unit, at most per_panel a panel."""
    shown = {n for _, names in layout(fl, panels) for n in names}
    rest = [n for n in fl.channels if n not in shown and n not in skip]
    by_unit = {}
    for n in rest:
        by_unit.setdefault(fl.units.get(n, "count"), []).append(n)
    out = []
    for names in by_unit.values():
        for k in range(0, len(names), per_panel):
            out.append(("Other channels", tuple(names[k:k + per_panel])))
    return tuple(out)


def strip_chart(fl, manoeuvres, title=""):
    """The whole flight: controls, rates, accelerations, strains, air data (and any
    channel the table does not know); one time axis."""
    t1 = float(fl.time[-1]) if len(fl.time) else 1.0
    panels = STRIP_PANELS + leftover_panels(fl, STRIP_PANELS)
    return _time_panels(fl, panels, 0.0, t1, 12.0, title or "Whole flight", manoeuvres)


def manoeuvre_panels(fl, m):
    """The panels of m's figure: the inputs used, then the responses of their axis."""
    controls = list(m.inputs) or [c for c in ("elevator", "rudder", "aileron")
                                  if c in fl.channels]
    family = LONGITUDINAL_PANELS if m.inputs and set(m.inputs) <= {"elevator"} \
        else LATERAL_PANELS
    return (("Controls", tuple(controls)),) + family


def manoeuvre_batch(fl, m):
    """Manoeuvre figures of one batch can be drawn again on one kept figure."""
    return f"manoeuvre figure of {len(layout(fl, manoeuvre_panels(fl, m)))} panels"


def manoeuvre_figure(fl, m, number, lead_s=5.0, tail_s=10.0, reuse=None):
    """One manoeuvre like the seed's Fig. 6: the inputs used on top, responses below.
    reuse: see _time_panels (a report passes one dict for all its manoeuvres)."""
    panels = manoeuvre_panels(fl, m)
    t0 = max(0.0, m.start - lead_s)
    t1 = min(float(fl.time[-1]), m.end + tail_s)
    title = f"{number}. {m.type.replace('_', ' ')}  {m.start:.1f}–{m.end:.1f} s  " \
            f"— {m.verdict or 'not judged'}"
    return _time_panels(fl, panels, t0, t1, 10.0, title, [m], label_manoeuvres=False,
                        reuse=reuse)


_KEPT = {}   # this process's manoeuvre figures by layout (see _time_panels' reuse)


def kept_manoeuvre_figure(fl, m, number):
    """manoeuvre_figure drawn again on this process's figure of the same layout: for a
    renderer that saves each figure before it draws the next."""
    return manoeuvre_figure(fl, m, number, reuse=_KEPT)


def _minor_log_grid(ax):
    """The 2..9 lines of each decade of a log y axis as one collection: as minor ticks
    they were 60 tick objects a panel, most of the figure's drawing time."""
    from matplotlib.ticker import LogLocator, NullLocator

    lo, hi = ax.get_ylim()                    # autoscaled now; the lines do not move it
    ys = [y for y in LogLocator(subs=np.arange(2, 10)).tick_values(lo, hi) if lo <= y <= hi]
    ax.yaxis.set_minor_locator(NullLocator())
    grid_lines(ax, ys=ys, linewidths=0.3, alpha=0.5)


def _mode_numbers(ax, modes, span_hz):
    """Table 4's numbers over their lines; a number closer to the last than its own
    width (10 and 11 at 1.13 and 1.18 Hz) goes a line higher."""
    room = span_hz / 60          # ~two digits of 7-pt text on the 10-in axis
    last, up = -np.inf, False
    for number, f0, _desc in modes:
        up = not up if f0 - last < room else False
        last = f0
        ax.annotate(str(number), (f0, 1.0), xycoords=("data", "axes fraction"),
                    xytext=(0, 9 if up else 2), textcoords="offset points", ha="center",
                    fontsize=7, color="#444444")


def spectra_figure(fl, spectra, modes):
    """Welch PSDs per panel, Table 4 modes as numbered lines, found peaks as dots."""
    by_name = {s.channel: s for s in spectra}
    rows = [(t, [n for n in select(fl, sels) if n in by_name]) for t, sels in SPECTRUM_PANELS]
    rows = [(t, names) for t, names in rows if names]
    with style():
        fig = new_figure(10.0, 0.5 + 2.8 * max(1, len(rows)))
        axes = fig.subplots(max(1, len(rows)), 1, sharex=True, squeeze=False)[:, 0]
        for ax, (title, names) in zip(axes, rows):
            units = {by_name[n].units for n in names}
            for name in names:
                s = by_name[name]
                line, = ax.semilogy(s.freq[1:], s.psd[1:], lw=0.9, label=channel_label(fl, name))
                pk = [p for p in s.peaks]
                ax.plot(pk, np.interp(pk, s.freq, s.psd), "o", ms=4, color=line.get_color())
            grid_lines(ax, [f0 for _, f0, _ in modes], colors="#444444", linestyles=":",
                       linewidths=0.8, alpha=1.0, zorder=2)
            _mode_numbers(ax, modes, min(6.0, fl.rate_hz / 2))
            u = unit_label(units.pop()) if len(units) == 1 else "units"
            ax.set_ylabel(f"{title}\nPSD [({u})²/Hz]")
            ax.grid(True, lw=0.3, alpha=0.5)
            _minor_log_grid(ax)
            ax.legend(loc="upper right", ncol=2)
        axes[-1].set_xlabel("frequency [Hz]  (dotted: Table 4 modes by number; dots: peaks found)")
        axes[0].set_xlim(0.0, min(6.0, fl.rate_hz / 2))
        fig.suptitle("Power spectra, whole flight (Welch, 25.6 s segments)", fontsize=11)
    return fig
