"""The evidence behind each cluster of `ledl modes`' stabilisation diagrams, against the
simulator's modes: per seed, every cluster of every channel group (accepted by
frequency/evidence.py or not) with what the tool knows of it (bootstrap support, share
of the correlations, damping bound, the resamples' damping, orders) and whether it is a
true mode. The truth only labels and scores; the rules see what the tool sees
(docs/FREQUENCY.md "Measured"):

    .venv/bin/python bench/modes_evidence.py dump [--seeds 0-7] [--cache DIR]
        [--first-match] [--amplitude-band HZ] [--segment S]
    .venv/bin/python bench/modes_evidence.py table [--seeds 0-7] [--cache DIR]
    .venv/bin/python bench/modes_evidence.py rules [--seeds 0-7] [--cache DIR] [--rule NAME]

`dump` flies each seed's cruise and writes DIR/seed-N.json (~10 s a seed); `table`
prints each seed's clusters with their evidence and labels; `rules` replays acceptance
rules on the dump (evidence.distinct per group, modes._harmonic_of, modes._merge as the
command does) and scores them as bench_frequency.py does. --first-match dumps with the
bootstrap's matching before 2026-12-18 (with --amplitude-band 0.08, the rule "before" on
such a dump is the first pass's method).
"""
import argparse
import json
import sys
import tempfile
from dataclasses import replace
from pathlib import Path
from types import SimpleNamespace

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "tests" / "analysis"))

import freqtruth  # noqa: E402
from ledl.analysis.flightdata import load_flight  # noqa: E402
from ledl.analysis.frequency import evidence, harmonics, modes, oma  # noqa: E402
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


def candidates_of(fl, s=MODAL):
    """(lines, [dict of a cluster's evidence]) as flight_modes forms them."""
    pedal = modes._pedal_channels(fl)
    sl = modes._stretch(fl, pedal, None)
    lines, _, grouped = modes.group_records(fl, pedal, sl, s)
    seconds = (sl.stop - sl.start) / fl.rate_hz
    out = []
    for group, Z in grouped:
        res = modes.identify_group(Z, fl.rate_hz, s)
        for m in res.modes + res.rejected:
            out.append({"group": group.name, "kept": any(m is k for k in res.modes),
                        "freq": m.freq_hz, "damping": m.damping, "fb": m.freq_bound,
                        "zb": m.damping_bound,
                        "au": modes.au_damping_bound(m.freq_hz, m.damping, seconds),
                        "orders": list(m.orders), "support": m.support, "share": m.share,
                        "resampled": list(m.resampled),
                        "why_not": evidence.rejection(m)})
    return [h.freq_hz for h in lines], out


def label(c, truth):
    n, f0, z0 = min(truth, key=lambda t: abs(t[1] - c["freq"]))
    c["nearest"], c["true_f"], c["true_z"] = n, f0, z0
    c["close"] = abs(c["freq"] / f0 - 1) <= 0.03
    c["damped"] = abs(c["damping"] / z0 - 1) <= 0.4
    return c


def dump(seeds, cache, s=MODAL):
    cache.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        for seed in seeds:
            path, truth = freqtruth.cruise(Path(tmp), seed)
            lines, cands = candidates_of(load_flight(path), s)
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


def _support(k, share=evidence.MIN_SHARE, cv=evidence.MAX_DAMPING_CV):
    return lambda c, _: c.support >= k and c.share >= share and c.damping_bound < cv * c.damping


def _reproduced(c, lo=evidence.DAMPING_REPRODUCED[0], hi=evidence.DAMPING_REPRODUCED[1]):
    return lo <= c.resampled[1] / c.damping <= hi


def _groups_seeing(c, clusters, tol=0.02):
    return len({o.group for o in clusters if abs(o.freq_hz / c.freq_hz - 1) <= tol})


def _score(c):
    """A ranking for the cap: support times the log of the share over a noise pole's,
    over the damping's relative bound."""
    return c.support * np.log10(max(c.share, 1e-4) / 1e-3) / (0.2 + c.damping_bound / c.damping)


# name: (accept(cluster, every cluster of the flight), per-group cap or None); "before":
# the first pass's acceptance, without evidence.distinct and the harmonic band
BEFORE = "before"
RULES = {
    "default (evidence.py)": (lambda c, _: not evidence.rejection(c), None),
    BEFORE: (_support(0.9), None),
    "support 90 %, no reproduction": (_support(0.9), None),
    "support 85 %, no reproduction": (_support(0.85), None),
    "support 80 %, no reproduction": (_support(0.8), None),
    "support 90 % + reproduced": (lambda c, a: _support(0.9)(c, a) and _reproduced(c), None),
    "support 80 % + reproduced": (lambda c, a: _support(0.8)(c, a) and _reproduced(c), None),
    "support 70 % + reproduced": (lambda c, a: _support(0.7)(c, a) and _reproduced(c), None),
    "bound up to 100 % + reproduced": (
        lambda c, a: _support(0.85, cv=1.0)(c, a) and _reproduced(c), None),
    "bound up to 150 % + reproduced": (
        lambda c, a: _support(0.85, cv=1.5)(c, a) and _reproduced(c), None),
    "share 3 % + reproduced": (
        lambda c, a: _support(0.85, share=0.03)(c, a) and _reproduced(c), None),
    "seen by 2 groups": (lambda c, a: _support(0.5, cv=1.5)(c, a) and
                         _groups_seeing(c, a) >= 2, None),
    "top 3 a group (support >= 60 %)": (_support(0.6, cv=1.0), 3),
    "top 2 a group (support >= 60 %)": (_support(0.6, cv=1.0), 2),
}


def replay(d, accept, cap, before=False):
    """The reported modes (JSON-like dicts) of one dumped flight under a rule."""
    s = replace(MODAL, harmonic_band_hz=0.0) if before else MODAL
    clusters = [SimpleNamespace(freq_hz=c["freq"], damping=c["damping"], freq_bound=c["fb"],
                                damping_bound=c["zb"], support=c["support"],
                                share=c["share"], resampled=tuple(c["resampled"]),
                                group=c["group"], au=c["au"]) for c in d["candidates"]]
    lines = [SimpleNamespace(freq_hz=f, number=k + 1) for k, f in enumerate(d["lines"])]
    found = []
    for g in dict.fromkeys(c.group for c in clusters):
        mine = [c for c in clusters if c.group == g and accept(c, clusters)]
        if cap:
            mine = sorted(mine, key=_score, reverse=True)[:cap]
        for c in (mine if before else evidence.distinct(mine)):
            if modes._harmonic_of(c.freq_hz, c.damping, lines, s) is None:
                found.append(modes.ModalResult("mode", c.freq_hz, c.damping, c.freq_bound,
                                               max(c.damping_bound, c.au), [], group=g))
    return [{"kind": "mode", "frequency_hz": m.freq_hz, "damping": m.damping,
             "frequency_bound": m.freq_bound, "damping_bound": m.damping_bound}
            for m in modes._merge(found)]


def rules(seeds, cache, names=None):
    flights = load(seeds, cache)
    for name in names or RULES:
        accept, cap = RULES[name]
        found, wrong = [], []
        for d in flights:
            matched, false = freqtruth.score_modes(replay(d, accept, cap, name == BEFORE),
                                                   d["truth"])
            found.append(len(matched))
            wrong.append(len(false))
        goal = sum(f >= 4 and x <= 1 for f, x in zip(found, wrong))
        print(f"{name:40s} matched {found} ({sum(found)}), not true {wrong} ({sum(wrong)}); "
              f"goal on {goal} of {len(found)}", flush=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("what", choices=("dump", "table", "rules"))
    ap.add_argument("--seeds", default="0-7", help="first-last")
    ap.add_argument("--rule", action="append", choices=list(RULES), help="rules: only these")
    ap.add_argument("--cache", type=Path, default=Path("/tmp/modes-evidence"))
    ap.add_argument("--phase-smooth", type=float,
                    help="harmonics.PHASE_SMOOTH_HZ for the dump (default the module's)")
    ap.add_argument("--segment", type=float, help="dump: the bootstrap's block length, s")
    ap.add_argument("--first-match", action="store_true",
                    help="the bootstrap's old matching (first_match)")
    a = ap.parse_args()
    if a.first_match:
        oma._match = first_match
    if a.phase_smooth:
        harmonics.PHASE_SMOOTH_HZ = a.phase_smooth
    if a.what == "rules":
        rules(seeds_of(a.seeds), a.cache, a.rule)
    elif a.what == "dump":
        dump(seeds_of(a.seeds), a.cache,
             replace(MODAL, segment_s=a.segment) if a.segment else MODAL)
    else:
        table(seeds_of(a.seeds), a.cache)


if __name__ == "__main__":
    main()
