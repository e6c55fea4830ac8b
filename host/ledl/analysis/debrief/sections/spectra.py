"""Power spectra of the strain gauges and rate gyros, and the seed's Table 4 modes
against the peaks found in flight."""
from ...frequency.spectra import TABLE4_MODES, flight_spectra, mode_table, unmatched_peaks
from ..markup import e
from ..plots import spectra_figure
from ..section import Section


def section(ctx):
    spectra = flight_spectra(ctx.fl)
    if not spectra:
        return None
    fig = ctx.figure("spectra.png", spectra_figure, ctx.fl, spectra, TABLE4_MODES)
    return Section(["<h2>Spectra and structural modes</h2>", fig.img("power spectra"),
                    _modes_table(spectra)], [fig])


def _modes_table(spectra):
    rows = "".join(
        f"<tr><td class=num>{n}</td><td>{e(d)}</td><td class=num>{f0:.3f}</td>"
        f"<td class=num>{'%.2f' % f if f else '–'}</td><td>{e(', '.join(c))}</td></tr>"
        for n, f0, d, f, c in mode_table(spectra))
    extra = ", ".join(f"{f:.2f} Hz ({', '.join(c)})" for f, c in unmatched_peaks(spectra))
    return ("<table><tr><th>mode</th><th>description (seed Table 4)</th><th>predicted [Hz]"
            "</th><th>peak in flight [Hz]</th><th>seen on</th></tr>" + rows + "</table>"
            f"<p class=small>A peak within 15 % of a predicted mode is listed against it. "
            f"Other peaks: {e(extra or 'none')}.</p>")
