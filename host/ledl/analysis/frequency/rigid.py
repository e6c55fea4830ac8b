"""The sweeps' rigid-body modes (Dutch roll from the rudder, short period from the
elevator) beside eigenvalues from elsewhere (`ledl estimate`'s models from the doublets),
in one unit: eigenvalues in rad/s, 1-sigma bounds on their real and imaginary parts.

From a sweep: the poles of the fit to the output that carries the mode (yaw rate for the
rudder, pitch rate for the elevator, else the next output of its list), those slower than
the mode's limit (the faster ones are the control lag and the tail boom the input also
drives). The references are plain data (`Reference`): whoever has the other model turns
it into eigenvalues (the debrief does it for the estimator's; this room does not import
that one).

Agreement: the reference eigenvalues inside the sweep's fit band and the sweep's poles
are paired one to one, nearest first; a pair agrees when it differs by less than
AGREE_SIGMAS combined bounds (real and imaginary parts each). One outside the band is
"not seen by the sweep"; one left without a pole is "not resolved" (an overdamped short
period's two real roots against a low-order fit's one pole and equivalent delay).
"""
from dataclasses import dataclass

import numpy as np

AGREE_SIGMAS = 2.0
# the outputs whose fits carry each mode, best first, and the fastest pole that is still
# the mode (rad/s): Dutch roll of a 34-m glider ~0.1-0.3 Hz, its short period ~1 Hz; the
# rudder lag (1/0.14 s) and tail-boom bending (1.2, 2.3 Hz) lie above these
MODE_OUTPUTS = {
    "dutch_roll": ("rudder", ("yaw rate", "sideslip", "roll rate"), 2 * np.pi * 0.6),
    "short_period": ("elevator", ("pitch rate", "angle of attack", "normal acceleration"),
                     2 * np.pi * 1.5),
}


@dataclass(frozen=True)
class Reference:
    mode: str                     # "dutch_roll" | "short_period"
    source: str                   # e.g. "ledl estimate, lag model"
    eigenvalues: tuple            # complex, rad/s
    bounds: tuple                 # complex: 1-sigma on the real and imaginary parts
    note: str = ""


def sweep_mode(sweep, mode):
    """(output, [(eigenvalue, bound)], band (lo, hi) rad/s) of the sweep's fit that
    carries the mode; None when the sweep is of the other input or has no such fit."""
    control, outputs, limit = MODE_OUTPUTS[mode]
    if sweep.input != control:
        return None
    for out in outputs:
        fit = sweep.fits.get(out)
        if fit is None:
            continue
        eigs = []
        for vals, bounds in fit.pole_table():
            for v, b in zip(vals, bounds):
                v = complex(v)
                if abs(v) <= limit and v.imag >= 0:
                    eigs.append((v, complex(b)))
        band = (2 * np.pi * fit.band_hz[0], 2 * np.pi * fit.band_hz[1])
        return out, eigs, band
    return None


def _agree(a, ba, b, bb):
    re = abs(a.real - b.real) <= AGREE_SIGMAS * np.hypot(ba.real, bb.real)
    im = abs(abs(a.imag) - abs(b.imag)) <= AGREE_SIGMAS * np.hypot(ba.imag, bb.imag) + 1e-9
    return bool(re and im)


def compare(sweeps, references):
    """Per sweep mode and reference: the pairs of eigenvalues and whether they agree."""
    out = []
    for mode in MODE_OUTPUTS:
        for sw in sweeps:
            got = sweep_mode(sw, mode)
            if got is None:
                continue
            output, eigs, band = got
            row = {"mode": mode, "sweep": sw.number, "output": output,
                   "sweep_eigenvalues": [_c(v, b) for v, b in eigs],
                   "band_rad_s": [float(band[0]), float(band[1])], "comparisons": []}
            for ref in (r for r in references if r.mode == mode):
                row["comparisons"].append(_against(ref, eigs, band))
            if not row["comparisons"]:
                row["note"] = "no other model of this mode in the flight file"
            out.append(row)
    return out


def _against(ref, eigs, band):
    pairs, mine = [], []
    for v, b in zip(ref.eigenvalues, ref.bounds):
        v, b = complex(v), complex(b)
        if v.imag < 0:
            continue
        entry = {"reference": _c(v, b)}
        if not band[0] / 1.5 <= abs(v) <= band[1] * 1.5:
            entry.update(agree=None, note=f"|lambda| {abs(v):.2f} rad/s: outside the sweep's "
                                          f"fit band {band[0]:.2f}-{band[1]:.2f} rad/s")
        elif not eigs:
            entry.update(agree=False, note="the sweep's fit has no pole this slow")
        else:
            mine.append((v, b, entry))
        pairs.append(entry)
    for (v, b, entry), got in zip(mine, _one_to_one([m[0] for m in mine], eigs)):
        if got is None:
            # a low-order fit of an overdamped mode (two real roots) may show one pole and
            # fold the faster into its equivalent delay: not resolved, not a disagreement
            entry.update(agree=None, note="not resolved by the sweep's low-order fit "
                                          "(its other pole took the nearer root)")
        else:
            s, sb = got
            entry.update(sweep=_c(s, sb), agree=_agree(s, sb, v, b))
    judged = [p["agree"] for p in pairs if p["agree"] is not None]
    verdict = None if not judged else all(judged)
    return {"source": ref.source, "pairs": pairs, "agree": verdict, "note": ref.note}


def _one_to_one(refs, eigs):
    """Per reference eigenvalue, the sweep's (pole, bound) paired with it, nearest pairs
    first, each pole used once (None where the sweep has fewer poles)."""
    out = [None] * len(refs)
    todo = sorted((abs(e[0] - v), i, j) for i, v in enumerate(refs)
                  for j, e in enumerate(eigs))
    used = set()
    for _, i, j in todo:
        if out[i] is None and j not in used:
            out[i] = eigs[j]
            used.add(j)
    return out


def _c(v, b):
    return {"real": float(v.real), "imag": float(v.imag),
            "real_bound": _f(b.real), "imag_bound": _f(b.imag)}


def _f(x):
    return float(x) if np.isfinite(x) else None
