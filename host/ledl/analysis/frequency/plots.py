"""The frequency room's figures: a Bode page per sweep and the stabilisation diagram.

Figure API on Agg through analysis/figures.py (one function per figure, returning the
Figure; `save` writes it atomically). What the data do not support is drawn grey: on a
Bode page the frequencies below the reliable coherence, in the diagram the unstable poles.
"""
import textwrap

import numpy as np

from ..figures import grid_lines, new_figure, unit_label
from .spectra import TABLE4_MODES

RELIABLE_COLOUR = "#1f4e9c"
UNRELIABLE_COLOUR = "#c8c8c8"
FIT_COLOUR = "#d62728"
HARMONIC_COLOUR = "#f0a020"
MODE_COLOUR = "#2ca02c"
FREQ_TICKS = (0.1, 0.2, 0.5, 1.0, 2.0, 5.0)
GROUP_COLOURS = ("#2ca02c", "#1f77b4", "#9467bd", "#8c564b")
GROUP_MARKERS = ("o", "s", "^", "D")


def _runs(mask):
    """Index runs where mask holds, as slices (for drawing reliable stretches solid)."""
    edges = np.flatnonzero(np.diff(np.concatenate([[0], mask.astype(np.int8), [0]])))
    return [slice(a, b) for a, b in zip(edges[::2], edges[1::2])]


def _panel(axes, resp, fit):
    f = resp.freq_hz
    mag, ph, g2 = resp.magnitude_db, resp.phase_deg, resp.coherence
    ok = resp.reliable
    am, ap, ac = axes
    for ax, y in ((am, mag), (ap, ph)):
        ax.semilogx(f, y, color=UNRELIABLE_COLOUR, lw=1.2)
        for sl in _runs(ok):
            ax.semilogx(f[sl], y[sl], color=RELIABLE_COLOUR, lw=1.6)
    if fit is not None:
        ff = np.geomspace(fit.band_hz[0], fit.band_hz[1], 200)
        T = fit.response(ff)
        am.semilogx(ff, 20 * np.log10(np.abs(T)), color=FIT_COLOUR, lw=1.1, ls="--",
                    label=f"fit, J = {fit.cost:.0f}")
        # the fit's phase on the data's branch (unwrapping may differ by 360 deg)
        tph = np.degrees(np.unwrap(np.angle(T)))
        ref = np.interp(ff[0], f[np.isfinite(ph)], ph[np.isfinite(ph)])
        tph += 360.0 * np.round((ref - tph[0]) / 360.0)
        ap.semilogx(ff, tph, color=FIT_COLOUR, lw=1.1, ls="--")
        am.legend(loc="best", fontsize=7)
    ac.semilogx(f, g2, color=RELIABLE_COLOUR, lw=1.2)
    ac.axhline(resp.reliable_coherence, color="k", lw=0.6, ls=":")
    ac.axhline(resp.usable_coherence, color="0.5", lw=0.6, ls=":")
    ac.set_ylim(0, 1.05)
    am.set_title(f"{resp.output} ({resp.channel})", fontsize=9)
    am.set_ylabel(f"dB ({unit_label(resp.output_units)}/{unit_label(resp.input_units)})")
    ap.set_ylabel("phase (deg)")
    ac.set_ylabel("coherence γ²")
    ac.set_xlabel("frequency (Hz)")


def _bode_axes(axes, lo, hi):
    """One frequency axis per column, labelled at FREQ_TICKS on the bottom row only; five
    y ticks a panel; grid lines as one collection a panel (analysis/figures.grid_lines).
    Tick objects (a log axis's minor ones above all) were most of a 15-panel page's cost."""
    from matplotlib.ticker import FixedLocator, MaxNLocator, NullLocator

    xs = [x for x in FREQ_TICKS if lo <= x <= hi]
    for row, line in enumerate(axes):
        for ax in line:
            ax.set_xlim(lo, hi)
            ax.xaxis.set_minor_locator(NullLocator())
            y0, y1 = ax.get_ylim()
            ys = [y for y in MaxNLocator(5).tick_values(y0, y1) if y0 <= y <= y1]
            ax.yaxis.set_major_locator(FixedLocator(ys))
            grid_lines(ax, xs, ys)
            if row < len(axes) - 1:
                ax.xaxis.set_major_locator(NullLocator())
            else:
                ax.xaxis.set_major_locator(FixedLocator(xs))
                ax.set_xticklabels([f"{t:g}" for t in xs])


def bode_figure(sweep, title=""):
    """Magnitude, phase and coherence of each response of one sweep that has a reliable
    frequency or a fit (the others are named in the title: an all-grey column says
    less than the page's table and costs a third of the page), the fits over the data,
    unreliable frequencies grey, the authority bandwidth marked."""
    shown = [r for r in sweep.responses
             if r.reliable_band() is not None or r.output in sweep.fits] or sweep.responses
    left_out = [r.output for r in sweep.responses if r not in shown]
    n = max(1, len(shown))
    width = max(3.4 * n + 1.0, 6.0)          # one column still has room for the title
    fig = new_figure(width, 7.2)
    fig.subplots_adjust(wspace=0.33)     # room for each column's own y label
    axes = fig.subplots(3, n, squeeze=False)
    for j, resp in enumerate(shown):
        _panel(axes[:, j], resp, sweep.fits.get(resp.output))
    freqs = [f for r in shown for f in (r.freq_hz[0], r.freq_hz[-1])]
    if freqs:
        _bode_axes(axes, min(freqs), max(freqs))
    bw = sweep.bandwidth or {}
    if bw.get("frequency_hz"):
        j = next((k for k, r in enumerate(shown) if r.output == bw["output"]), None)
        if j is not None:
            for ax in axes[:, j]:
                ax.axvline(bw["frequency_hz"], color="k", lw=0.8, ls="--")
            axes[0, j].text(bw["frequency_hz"], axes[0, j].get_ylim()[0],
                            f" -3 dB {bw['frequency_hz']:.2f} Hz", fontsize=7,
                            va="bottom")
    if not title:
        title = f"Sweep {sweep.number}: {sweep.input} ({sweep.verdict}); grey: coherence below 0.8"
        if left_out:
            # ~12 characters of 10-pt text an inch
            title += "\n" + "\n".join(textwrap.wrap(
                f"not drawn, no frequency of coherence 0.8 or more: {', '.join(left_out)}",
                int(12 * width)))
    lines = title.count("\n") + 1
    fig.subplots_adjust(top=1 - (0.45 + 0.17 * lines) / 7.2)    # the title's lines clear
    fig.suptitle(title, fontsize=10)
    return fig


def stabilisation_figure(result, title=""):
    """Model order against frequency: every in-band pole (grey), the stable ones (a
    marker per channel group), the modes found (solid lines), harmonics (dashed
    orange), Table 4 (ticks on top), the groups' summed spectrum behind (right axis)."""
    fig = new_figure(11.0, 6.0)
    # room for the spectrum's axis, and for the legend under the frequency axis
    fig.subplots_adjust(right=1 - 0.8 / 11.0, bottom=1.05 / 6.0)
    ax = fig.subplots()
    from .modes import FIT_NOTE, SHORT_LAGS   # here: a Bode page needs none of the modes' code

    groups = list(dict.fromkeys(g.removesuffix(SHORT_LAGS) for g, _ in result.points))
    for k, g in enumerate(groups):
        # a group's short-lag pass (modes.short_lag_pass): its colour, crosses
        for name, marker in ((g, GROUP_MARKERS[k % 4]), (g + SHORT_LAGS, "x")):
            pts = [p for gg, p in result.points if gg == name]
            un = [p for p in pts if not p.stable]
            st = [p for p in pts if p.stable]
            ax.plot([p.freq_hz for p in un], [p.order for p in un], ".",
                    color=UNRELIABLE_COLOUR, ms=3, label="pole" if k == 0 and name == g else None)
            if st:
                ax.plot([p.freq_hz for p in st], [p.order for p in st], marker,
                        color=GROUP_COLOURS[k % 4], ms=3.5, mfc="none",
                        label=f"stable: {g}" if name == g else None)
    if any(g.endswith(SHORT_LAGS) for g, _ in result.points):
        ax.plot([], [], "x", color="0.3", ms=3.5, label="x: the short-lag pass's, the "
                "group's colour")
    fitted = False
    for m in result.modes:
        colour = HARMONIC_COLOUR if m.kind == "harmonic" else MODE_COLOUR
        # a mode only the spectral fit gave (mlpass.py) has no poles here: dotted
        by_fit = FIT_NOTE in m.note
        fitted |= by_fit
        ax.axvline(m.freq_hz, color=colour, lw=1.4 if by_fit else 1.2, alpha=0.8,
                   ls="--" if m.kind == "harmonic" else (":" if by_fit else "-"))
    if fitted:
        ax.plot([], [], ":", color=MODE_COLOUR, label="dotted: a mode of the spectral fit")
    top = ax.secondary_xaxis("top")
    top.set_xticks([f for _, f, _ in TABLE4_MODES])
    top.set_xticklabels([str(n) for n, _, _ in TABLE4_MODES], fontsize=7)
    top.set_xlabel("Table 4 modes", fontsize=8)
    if result.spectrum is not None:
        f, p = result.spectrum
        ax2 = ax.twinx()
        ax2.semilogy(f, p, color="0.35", lw=0.8)
        ax2.set_ylabel("summed spectrum (normalised)", fontsize=8)
    ax.set_xlim(0.0, max(5.2, max((m.freq_hz for m in result.modes), default=0) + 0.3))
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("model order")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=3, fontsize=7,
              frameon=False)
    ax.grid(alpha=0.3)
    fig.suptitle(title or "Stabilisation diagram (SSI-COV): green lines modes, orange "
                 "dashed pedalling harmonics", fontsize=10)
    return fig
