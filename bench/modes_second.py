"""The short-lag SSI pass beside SSI-COV for `ledl modes` (issue 23, third pass;
modes.short_lag_pass), measured on cached simulated cruises so that each
seed is flown once (docs/FREQUENCY.md "Measured"):

    .venv/bin/python bench/modes_second.py fly [--seeds 0-15] [--cache DIR] [--seconds S]
    .venv/bin/python bench/modes_second.py score [--seeds 0-15] [--cache DIR] [--set k=v]
    .venv/bin/python bench/modes_second.py ceiling [--seeds 0-7] [--cache DIR] [--set k=v]

`fly` writes DIR/cruise-N.h5 and DIR/truth-N.json (the simulator's modes, for scoring
only); `score` runs modes.flight_modes on each with ModalSettings fields replaced by
--set (default: the command's own settings, with the short-lag pass; SSI-COV alone:
--set short_lag_rows=0; other lags: --set short_lag_rows=24) and scores as
bench_frequency.py does; `ceiling` lists the true modes some cluster of each pass
matches, kept or not (an oracle's pick).
"""
import argparse
import json
import sys
import time
from dataclasses import replace
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "tests" / "analysis"))

import freqtruth  # noqa: E402
from ledl.analysis.flightdata import load_flight  # noqa: E402
from ledl.analysis.frequency import modes  # noqa: E402
from ledl.analysis.frequency.settings import MODAL  # noqa: E402


def seeds_of(text):
    a, _, b = text.partition("-")
    return range(int(a), int(b or a) + 1)


def fly(seeds, cache, seconds=None):
    cache.mkdir(parents=True, exist_ok=True)
    for seed in seeds:
        path, truth = freqtruth.cruise(cache, seed, seconds)
        (cache / f"truth-{seed}.json").write_text(json.dumps(truth))
        print(f"seed {seed}: {path}", flush=True)


def as_json(m):
    return {"kind": m.kind, "frequency_hz": m.freq_hz, "damping": m.damping,
            "frequency_bound": m.freq_bound, "damping_bound": m.damping_bound}


STRICT = (0.03, 0.05)   # stricter readings of "not a true mode": none within this share


def _beyond(reported, truth, share):
    return sum(1 for m in reported if m["kind"] == "mode" and
               min(abs(m["frequency_hz"] / f0 - 1) for _, f0, _ in truth) > share)


def _pedalling_ok(reported):
    """The issue's harmonic check (as tests/analysis/test_modes.py, whatever the
    cadence): a pedalling line in 1.5-2.6 Hz and its second harmonic reported as
    harmonics, no lightly damped mode at them."""
    lines = [m["frequency_hz"] for m in reported if m["kind"] == "harmonic"]
    f0 = next((f for f in lines if 1.5 <= f <= 2.6), None)
    if f0 is None or not any(abs(f - 2 * f0) < 0.05 * 2 * f0 for f in lines):
        return False
    return not freqtruth.modes_at_lines(reported, f0)


def score(seeds, cache, s):
    found, wrong, times, pedalling = [], [], [], []
    strict = {share: [] for share in STRICT}
    for seed in seeds:
        truth = json.loads((cache / f"truth-{seed}.json").read_text())
        fl = load_flight(cache / f"cruise-{seed}.h5")
        t0 = time.process_time()
        res = modes.flight_modes(fl, None, s)
        times.append(time.process_time() - t0)
        reported = [as_json(m) for m in res.modes]
        matched, false = freqtruth.score_modes(reported, truth)
        pedalling.append(_pedalling_ok(reported))
        found.append(len(matched))
        wrong.append(len(false))
        for share in STRICT:
            strict[share].append(_beyond(reported, truth, share))
        print(f"seed {seed}: matched {sorted(matched)} not true "
              f"{[round(m['frequency_hz'], 2) for m in false]}"
              f"{'' if pedalling[-1] else ' PEDALLING NOT AS HARMONICS'} ({times[-1]:.1f} s CPU)",
              flush=True)
    goal = sum(f >= 4 and x <= 1 for f, x in zip(found, wrong))
    print(f"matched {found} ({sum(found)}), not true {wrong} ({sum(wrong)}); goal on "
          f"{goal} of {len(found)}; CPU max {max(times):.1f} s; pedalling as harmonics "
          f"on {sum(pedalling)} of {len(found)}", flush=True)
    for share, beyond in strict.items():
        goal = sum(f >= 4 and x <= 1 for f, x in zip(found, beyond))
        print(f"  'not true' = no true mode within {share:.0%}: {sum(beyond)} such modes, "
              f"goal on {goal} of {len(found)}", flush=True)


def settings_of(pairs):
    out = {}
    for p in pairs or ():
        k, _, v = p.partition("=")
        kind = type(getattr(MODAL, k))
        out[k] = tuple(float(x) for x in v.split(",")) if kind is tuple else kind(float(v))
    return replace(MODAL, **out)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("what", choices=("fly", "score", "ceiling"))
    ap.add_argument("--seeds", default="0-15", help="first-last")
    ap.add_argument("--cache", type=Path, default=Path("/tmp/modes-second"))
    ap.add_argument("--seconds", type=float, help="fly: the cruise's length (default 300 s)")
    ap.add_argument("--set", action="append", help="score: a ModalSettings field=value")
    a = ap.parse_args()
    if a.what == "fly":
        fly(seeds_of(a.seeds), a.cache, a.seconds)
    elif a.what == "score":
        score(seeds_of(a.seeds), a.cache, settings_of(a.set))
    else:
        ceiling(seeds_of(a.seeds), a.cache, settings_of(a.set))


def ceiling(seeds, cache, s):
    """Per seed, the true modes some cluster (kept or not) of SSI-COV alone and of the
    short-lag pass matches (3 %, 40 %): what any acceptance rule could reach on each."""
    for seed in seeds:
        truth = json.loads((cache / f"truth-{seed}.json").read_text())
        fl = load_flight(cache / f"cruise-{seed}.h5")
        pedal = modes._pedal_channels(fl)
        lines, _, grouped = modes.group_records(fl, pedal, modes._stretch(fl, pedal, None), s)
        hit = {"ssi": set(), "short": set(), "short kept": set(), "ssi kept": set()}
        for group, Z in grouped:
            for name, res in (("ssi", modes.identify_group(Z, fl.rate_hz, s)),
                              ("short", modes.short_lag_pass(Z, fl.rate_hz, s))):
                if res is None:
                    continue
                for kept, ms in ((True, res.modes), (False, res.rejected)):
                    for m in ms:
                        n, f0, z0 = min(truth, key=lambda t: abs(t[1] - m.freq_hz))
                        if abs(m.freq_hz / f0 - 1) <= 0.03 and abs(m.damping / z0 - 1) <= 0.4:
                            hit[name].add(n)
                            if kept:
                                hit[name + " kept"].add(n)
        print(f"seed {seed}: " + "; ".join(f"{k} {sorted(v)}" for k, v in hit.items()),
              flush=True)


if __name__ == "__main__":
    main()
