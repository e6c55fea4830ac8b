"""What `ledl frequency` and `ledl modes` say: a text for people, JSON for programs
(docs/FREQUENCY.md has the layout), written through a temporary file and a rename."""
import json

import numpy as np

from ...store.atomic import atomic_path

CONVENTIONS = ("magnitude_db: 20 log10 |H| in the output's unit per the input's (as in the "
               "HDF5); phase_deg unwrapped; coherence gamma^2; random_error the normalised "
               "1-sigma error of |H| (Bendat & Piersol); cost_J the CIFER cost (<= 100 "
               "acceptable, <= 50 excellent); cr_bound 1-sigma Cramer-Rao; rates in rad/s, "
               "delays in s")


def _num(x, digits=6):
    if x is None:
        return None
    x = float(x)
    return round(x, digits) if np.isfinite(x) else None


def fit_dict(sweep, output, fit):
    params = {n: {"estimate": _num(v), "cr_bound": _num(c),
                  "cr_percent": _num(100 * c / abs(v), 2) if v else None,
                  "insensitivity": _num(i)}
              for n, v, c, i in zip(fit.names, fit.values, fit.cr_bounds, fit.insensitivity)}
    return {"sweep": sweep.number, "input": sweep.input, "output": output,
            "numerator": [_num(c) for c in fit.numerator()],
            "denominator": [_num(c) for c in fit.denominator()],
            "delay_s": _num(fit.delay_s), "poles": [[_num(p.real), _num(p.imag)]
                                                    for p in fit.poles()],
            "cost_J": _num(fit.cost, 3), "band_hz": [_num(b, 4) for b in fit.band_hz],
            "order": list(fit.layout.order), "parameters": params}


def frequency_dict(path, sweeps, rigid_rows):
    responses, fits, bandwidth = [], [], []
    for sw in sweeps:
        for r in sw.responses:
            responses.append({"sweep": sw.number, **r.to_dict()})
        for out, f in sw.fits.items():
            fits.append(fit_dict(sw, out, f))
        if sw.bandwidth is not None:
            bandwidth.append({"sweep": sw.number, **sw.bandwidth})
    return {"flight": str(path),
            "sweeps": [{"number": sw.number, "type": sw.manoeuvre.type, "input": sw.input,
                        "start": sw.start, "end": sw.end, "verdict": sw.verdict,
                        "reasons": list(sw.manoeuvre.reasons), "notes": list(sw.notes)}
                       for sw in sweeps],
            "responses": responses, "fits": fits, "bandwidth": bandwidth,
            "rigid_modes": rigid_rows, "conventions": CONVENTIONS}


def frequency_text(path, sweeps, rigid_rows):
    lines = [f"{path}"]
    if not sweeps:
        return "\n".join(lines + ["no rudder or elevator sweep in this flight"])
    for sw in sweeps:
        lines.append(f"\nSweep {sw.number}: {sw.input}, {sw.start:.1f}-{sw.end:.1f} s, "
                     f"verdict {sw.verdict}" + (f" ({'; '.join(sw.manoeuvre.reasons)})"
                                                if sw.manoeuvre.reasons else ""))
        for note in sw.notes:
            lines.append(f"  note: {note}")
        lines.append(f"  {'output':<22}{'channel':<10}{'reliable band (Hz)':>20}"
                     f"{'fit J':>8}{'order':>7}{'delay s':>9}")
        for r in sw.responses:
            band = r.reliable_band()
            f = sw.fits.get(r.output)
            bt = f"{band[0]:.2f}-{band[1]:.2f}" if band else "none"
            ft = (f"{f.cost:8.1f}{'%d/%d' % f.layout.order[::-1]:>7}{f.delay_s:9.3f}"
                  if f else f"{'-':>8}{'':>7}{'':>9}")
            lines.append(f"  {r.output:<22}{r.channel:<10}{bt:>20}{ft}")
        bw = sw.bandwidth
        if bw and bw.get("frequency_hz"):
            more = " (at least: the reliable data end there)" if bw["limited_by_data"] else ""
            lines.append(f"  rudder authority bandwidth: tail side bending per degree of "
                         f"rudder -3 dB at {bw['frequency_hz']:.2f} Hz{more}")
        elif bw:
            lines.append(f"  rudder authority bandwidth: {bw.get('note', 'not determined')}")
    for row in rigid_rows:
        eigs = ", ".join(_eig(e) for e in row["sweep_eigenvalues"]) or "none in the band"
        lines.append(f"\n{row['mode'].replace('_', ' ')} from sweep {row['sweep']} "
                     f"({row['output']} fit): {eigs}")
        for c in row["comparisons"]:
            verdict = {True: "agree within bounds", False: "DO NOT agree within bounds",
                       None: "not comparable"}[c["agree"]]
            refs = ", ".join(_eig(p["reference"]) for p in c["pairs"])
            lines.append(f"  {c['source']}: {refs}: {verdict}")
            for p in c["pairs"]:
                if p.get("note"):
                    lines.append(f"    {p['note']}")
        if row.get("note"):
            lines.append(f"  {row['note']}")
    return "\n".join(lines)


def _eig(e):
    b = e.get("real_bound")
    bt = f" ± {b:.2f}" if b is not None else ""
    im = f" {'+' if e['imag'] >= 0 else '-'} {abs(e['imag']):.2f}j" if abs(e["imag"]) > 1e-9 \
        else ""
    return f"{e['real']:.2f}{im}{bt} rad/s"


def mode_dict(m):
    return {"frequency_hz": _num(m.freq_hz, 4), "damping": _num(m.damping, 4),
            "frequency_bound": _num(m.freq_bound, 4), "damping_bound": _num(m.damping_bound, 4),
            "kind": m.kind, "table4": m.table4, "table4_frequency_hz": m.table4_freq_hz,
            "channels": list(m.channels), "support": _num(m.support, 3),
            "orders": [int(o) for o in m.orders], "note": m.note}


def modes_dict(path, res):
    return {"flight": str(path), "window_s": [_num(w, 2) for w in res.window],
            "channels": list(res.channels), "modes": [mode_dict(m) for m in res.modes],
            "close_pairs": res.pairs, "notes": list(res.notes),
            "conventions": "frequency_bound, damping_bound: 1 sigma (bootstrap over 60-s "
                           "blocks and the spread over model orders; damping never below "
                           "Au's bound for the record); damping as a ratio of critical; "
                           "support: share of bootstrap resamples that found the mode "
                           "(null for a mode of the spectral fit, noted so: its bounds "
                           "are its curvature's and its distance from SSI's cluster)"}


def modes_text(path, res):
    from .spectra import TABLE4_MODES

    names = {n: d for n, _, d in TABLE4_MODES}
    lines = [f"{path}: {res.window[0]:.1f}-{res.window[1]:.1f} s, channels "
             f"{', '.join(res.channels)}"]
    lines += [f"  note: {n}" for n in res.notes]
    lines.append(f"  {'kind':<9}{'f (Hz)':>14}{'damping':>16}  {'Table 4':<38}channels")
    for m in res.modes:
        fb = f"±{m.freq_bound:.3f}" if np.isfinite(m.freq_bound) else ""
        zb = f"±{m.damping_bound:.3f}" if np.isfinite(m.damping_bound) else ""
        t4 = f"{m.table4} {m.table4_freq_hz:.3f} {names[m.table4]}" if m.table4 else \
            (m.note if m.kind == "harmonic" else "-")
        lines.append(f"  {m.kind:<9}{m.freq_hz:>8.3f}{fb:<7}{m.damping:>9.3f}{zb:<7}  "
                     f"{t4[:37]:<38}{', '.join(m.channels)}")
        if m.kind == "mode" and m.note:
            lines.append(f"  {'':<9}{m.note}")
    for p in res.pairs:
        lines.append(f"  Table 4 {p['table4'][0]}/{p['table4'][1]}: {p['note']}")
    return "\n".join(lines)


def write_json(data, path):
    with atomic_path(path, force=True) as tmp:
        with open(tmp, "w") as f:
            json.dump(data, f, indent=1)
            f.write("\n")
    return path
