"""The evidence behind each cluster of `ledl modes`' stabilisation diagrams, against the
simulator's modes: per seed, every cluster of every channel group (kept by the default
acceptance or not) with what the tool knows of it (bootstrap support, share of the
correlations, damping bound, orders, shape consistency, how many groups see it) and
whether it is a true mode (the truth only labels, for checking rules on these figures):

    .venv/bin/python bench/modes_evidence.py dump [--seeds 0-4] [--cache DIR]
    .venv/bin/python bench/modes_evidence.py table [--seeds 0-4] [--cache DIR]

`dump` flies each seed's cruise and writes DIR/seed-N.json (the slow part, ~15 s a seed);
`table` prints each seed's clusters with their evidence and labels.
"""
import argparse
import json
import sys
import tempfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "tests" / "analysis"))

import freqtruth  # noqa: E402
from ledl.analysis.flightdata import load_flight  # noqa: E402
from ledl.analysis.frequency import harmonics, modes, oma  # noqa: E402
from ledl.analysis.frequency.groups import channel_groups  # noqa: E402
from ledl.analysis.frequency.settings import MODAL  # noqa: E402


def first_match(P, freq, damping, shape):
    """The bootstrap's matching before 2026-12-18: the best shape agreement within
    MATCH_FREQ, the first pole on a tie (a single channel: always the first)."""
    if not len(P.freq_hz):
        return None
    near = np.abs(P.freq_hz - freq) <= oma.MATCH_FREQ * freq
    if not near.any():
        return None
    m = oma.ssi.mac(shape, P.shapes[near])[0]
    k = int(np.argmax(m))
    return None if m[k] < oma.MATCH_MAC else (P.freq_hz[near][k], P.damping[near][k])


def seeds_of(text):
    a, _, b = text.partition("-")
    return range(int(a), int(b or a) + 1)


REFS = False        # --refs: every modal channel as a reference (SSI-COV/ref)


def candidates_of(fl, s=MODAL):
    """(lines, [dict of a cluster's evidence]) as flight_modes forms them."""
    names, pedal = modes.modal_channels(fl), modes._pedal_channels(fl)
    sl = modes._stretch(fl, pedal, None)
    YA = modes._highpassed(fl, pedal, sl, s)
    lines = harmonics.find(YA, pedal, fl.rate_hz, s)
    Y = harmonics.remove(YA[:, :len(names)], fl.rate_hz, lines)
    columns = {n: Y[:, k] for k, n in enumerate(names)}
    seconds = (sl.stop - sl.start) / fl.rate_hz
    out = []
    refs = Y / np.where(Y.std(axis=0) > 0, Y.std(axis=0), 1.0) if REFS else None
    for group in channel_groups(names, fl.axes):
        Z = group.columns(columns)
        Z = Z / np.where(Z.std(axis=0) > 0, Z.std(axis=0), 1.0)
        res = oma.identify(Z, fl.rate_hz, int(s.segment_s * fl.rate_hz),
                           modes._group_settings(s, Z.shape[1]), refs=refs)
        for m in res.modes + res.rejected:
            out.append({"group": group.name, "kept": any(m is k for k in res.modes),
                        "freq": m.freq_hz, "damping": m.damping, "fb": m.freq_bound, "zb": m.damping_bound,
                        "au": modes.au_damping_bound(m.freq_hz, m.damping, seconds),
                        "orders": list(m.orders), "support": m.support, "share": m.share,
                        "resampled": list(m.resampled),
                        "why_not": oma.evidence.rejection(m)})
    return [h.freq_hz for h in lines], out


def label(c, truth):
    n, f0, z0 = min(truth, key=lambda t: abs(t[1] - c["freq"]))
    c["nearest"], c["true_f"], c["true_z"] = n, f0, z0
    c["close"] = abs(c["freq"] / f0 - 1) <= 0.03
    c["damped"] = abs(c["damping"] / z0 - 1) <= 0.4
    return c


def dump(seeds, cache):
    cache.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        for seed in seeds:
            path, truth = freqtruth.cruise(Path(tmp), seed)
            lines, cands = candidates_of(load_flight(path))
            (cache / f"seed-{seed}.json").write_text(json.dumps(
                {"seed": seed, "lines": lines, "truth": truth, "candidates": cands}))
            print(f"seed {seed}: {len(cands)} clusters", flush=True)


def load(seeds, cache):
    out = []
    for seed in seeds:
        d = json.loads((cache / f"seed-{seed}.json").read_text())
        d["candidates"] = [label(c, d["truth"]) for c in d["candidates"]]
        out.append(d)
    return out


def table(seeds, cache):
    for d in load(seeds, cache):
        print(f"seed {d['seed']}  lines {[round(f, 3) for f in d['lines']]}")
        for c in sorted(d["candidates"], key=lambda c: c["freq"]):
            tag = ("TRUE" if c["close"] and c["damped"] else
                   "freq" if c["close"] else "    ")
            print(f"  {c['group'][:14]:14s} {'K' if c['kept'] else ' '} {c['freq']:6.3f} "
                  f"z {c['damping']:.3f}±{c['zb']:.3f} (au {c['au']:.3f}) "
                  f"n{len(c['orders']):3d} sup {c['support']:.2f} sh {c['share']:.3f} "
                  f"rep {c['resampled'][1] / c['damping']:5.2f}  {tag} {c['nearest']:2d} "
                  f"{c['true_f']:.3f}/{c['true_z']:.3f}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("what", choices=("dump", "table"))
    ap.add_argument("--seeds", default="0-4", help="first-last")
    ap.add_argument("--cache", type=Path, default=Path("/tmp/modes-evidence"))
    ap.add_argument("--amplitude-band", type=float,
                    help="harmonics.AMPLITUDE_BAND_HZ for the dump (default the module's)")
    ap.add_argument("--refs", action="store_true",
                    help="every modal channel as a reference (SSI-COV/ref)")
    ap.add_argument("--first-match", action="store_true",
                    help="the bootstrap's old matching (first_match)")
    a = ap.parse_args()
    if a.first_match:
        oma._match = first_match
    global REFS
    REFS = a.refs
    if a.amplitude_band:
        harmonics.AMPLITUDE_BAND_HZ = a.amplitude_band
    {"dump": dump, "table": table}[a.what](seeds_of(a.seeds), a.cache)


if __name__ == "__main__":
    main()
