"""The spectral-fit pass (mlpass.py) beside the SSI passes of `ledl modes` (issue 23,
fourth pass), on the cruises bench/modes_second.py flies (docs/FREQUENCY.md "Measured"):

    .venv/bin/python bench/modes_ml.py score [--seeds 0-15] [--cache DIR] [--set k=v]
    .venv/bin/python bench/modes_ml.py detail [--seeds 0-3] [--cache DIR] [--set k=v]

`score` runs modes.flight_modes as modes_second.py score does (the command's settings:
the fit off; --set ml_pass=1: with it, as `ledl modes --spectral-fit`), with the SSI
passes' results kept in DIR/ssi-cache (they do not depend on the ml_* settings, so trying
those costs the fit only; the cache is keyed by the settings the SSI passes use);
`detail` lists per group every pole the fit kept, its Cramer-Rao bounds, share and
whether it is reported (or why not), beside the truth (for study only: the tool never
sees it).
"""
import argparse
import hashlib
import json
import pickle
import sys
import time
from dataclasses import asdict
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent / "tests" / "analysis"))

import modes_second  # noqa: E402
from ledl.analysis.flightdata import load_flight  # noqa: E402
from ledl.analysis.frequency import mlpass, modes  # noqa: E402


def cached_ssi(cache):
    """modes.identify_group and short_lag_pass memoised on disk by their input."""
    folder = cache / "ssi-cache"
    folder.mkdir(exist_ok=True)
    real = modes.identify_group

    def key(Y, rate, s, rows):
        h = hashlib.sha1(Y.tobytes())
        fields = {k: v for k, v in asdict(s).items() if not k.startswith("ml_")}
        h.update(repr((rate, sorted(fields.items()), rows)).encode())
        return folder / f"{h.hexdigest()}.pkl"

    def identify_group(Y, rate, s=modes.MODAL, rows=None):
        path = key(Y, rate, s, rows)
        if path.exists():
            return pickle.loads(path.read_bytes())
        res = real(Y, rate, s, rows)
        path.write_bytes(pickle.dumps(res))
        return res

    modes.identify_group = identify_group
    real_ml = modes.spectral_pass
    accept = ("ml_min_share", "ml_max_damping_cv")

    def spectral_pass(Y, rate, ssi_results, lines, s=modes.MODAL):
        h = hashlib.sha1(Y.tobytes())
        fields = {k: v for k, v in asdict(s).items() if k not in accept}
        h.update(repr((rate, sorted(fields.items()), lines)).encode())
        path = folder / f"ml-{h.hexdigest()}.pkl"
        if path.exists():
            return pickle.loads(path.read_bytes())
        res = real_ml(Y, rate, ssi_results, lines, s)
        path.write_bytes(pickle.dumps(res))
        return res

    modes.spectral_pass = spectral_pass


def detail(seeds, cache, s):
    for seed in seeds:
        truth = json.loads((cache / f"truth-{seed}.json").read_text())
        fl = load_flight(cache / f"cruise-{seed}.h5")
        pedal = modes._pedal_channels(fl)
        lines, _, grouped = modes.group_records(fl, pedal, modes._stretch(fl, pedal, None), s)
        print(f"seed {seed}", flush=True)
        for group, Z in grouped:
            res = modes.identify_group(Z, fl.rate_hz, s)
            short = modes.short_lag_pass(Z, fl.rate_hz, s)
            ml = modes.spectral_pass(Z, fl.rate_hz, (res, short), lines, s)
            ssi = sorted(f"{m.freq_hz:.2f}" for m in res.modes + short.modes)
            print(f"  {group.name}: SSI kept {ssi}")
            reported = {m.freq_hz: m for m in mlpass.reported(ml, s)}
            for m, (fs, _) in zip(ml.modes, ml.starts):
                n, f0, z0 = min(truth, key=lambda t: abs(t[1] - m.freq_hz))
                hit = abs(m.freq_hz / f0 - 1) <= 0.03 and abs(m.damping / z0 - 1) <= 0.4
                why = (f"reported (bounds {reported[m.freq_hz].freq_bound:.3f}, "
                       f"{reported[m.freq_hz].damping_bound:.3f})" if m.freq_hz in reported
                       else mlpass.rejection(m, s) or "at its frequency limit")
                why += f", from SSI's {fs:.2f} Hz"
                print(f"    {m.freq_hz:5.2f} Hz z {m.damping:.3f} +-{m.freq_bound:.3f} "
                      f"+-{m.damping_bound:.3f} share {m.share:.3f}: {why}; truth {n} {f0} {z0}"
                      f"{' HIT' if hit else ''}", flush=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("what", choices=("score", "detail"))
    ap.add_argument("--seeds", default="0-15", help="first-last")
    ap.add_argument("--cache", type=Path, default=Path("/tmp/modes-second"))
    ap.add_argument("--set", action="append", help="a ModalSettings field=value")
    a = ap.parse_args()
    cached_ssi(a.cache)
    s = modes_second.settings_of(a.set)
    t0 = time.time()
    if a.what == "score":
        modes_second.score(modes_second.seeds_of(a.seeds), a.cache, s)
    else:
        detail(modes_second.seeds_of(a.seeds), a.cache, s)
    print(f"{time.time() - t0:.0f} s wall", flush=True)


if __name__ == "__main__":
    main()
