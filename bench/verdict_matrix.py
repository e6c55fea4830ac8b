"""The manoeuvre verdicts across the conditions of the seed's test matrix (Table 5):
the `day` scenario at each trim speed, gliding and pedalling, several seeds; per
manoeuvre type how many were judged usable for estimation, and the reasons of the rest.

    .venv/bin/python bench/verdict_matrix.py [--seeds 3] [--speeds 6.7,7.8,8.9]
                                             [--powered both|no|yes] [--scenario day]

Flight files are made without a serial line (tests/analysis/dayflights.py: the flight
model's counts through the logger's filter into the host's writer, calibrated with the
simulated sensors' own calibration). A science check over seeds, not a test.
"""
import argparse
import collections
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(REPO / "tests" / "analysis"), str(REPO / "tests" / "e2e")]

import dayflights  # noqa: E402
from ledl.analysis.flightdata import load_flight  # noqa: E402
from ledl.analysis.manoeuvres.table import analyse  # noqa: E402
from ledlmodel import Params, scenario_source  # noqa: E402
from reference import reference_samples  # noqa: E402


def fly(path, scenario, speed, powered, seed):
    kw = {} if powered is None else {"powered": powered}
    try:
        src = scenario_source(scenario, seed=seed,
                              params=Params().with_flat({"airframe.speed": speed}), **kw)
    except TypeError:
        raise SystemExit("this flight model cannot fly a scenario powered or not as "
                         "asked (use --powered no)") from None
    samples = reference_samples(src.next_ticks(int(round(src.seconds * src.tick_hz))))
    return dayflights.write(path, samples, marks=[t / src.tick_hz for t in src.event_marks],
                            calibrated=True)


def tally(scenario, speed, powered, seeds, tmp):
    counts = collections.defaultdict(collections.Counter)
    reasons = collections.defaultdict(collections.Counter)
    for seed in seeds:
        path = fly(Path(tmp) / "flight.h5", scenario, speed, powered, seed)
        for m in analyse(load_flight(path)):
            counts[m.type][m.verdict] += 1
            for r in m.reasons:
                reasons[m.type][r.split(":")[0]] += 1
    return counts, reasons


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--speeds", default="6.7,7.8,8.9")
    ap.add_argument("--powered", choices=("both", "no", "yes"), default="both")
    ap.add_argument("--scenario", default="day")
    args = ap.parse_args()
    powered = {"both": (False, True), "no": (None,), "yes": (True,)}[args.powered]
    with tempfile.TemporaryDirectory() as tmp:
        for pw in powered:
            for speed in (float(v) for v in args.speeds.split(",")):
                counts, reasons = tally(args.scenario, speed, pw, range(args.seeds), tmp)
                state = "pedalling" if pw else "gliding"
                print(f"{args.scenario} at {speed} m/s, {state}, {args.seeds} seeds")
                for kind in sorted(counts):
                    c = counts[kind]
                    why = "; ".join(f"{r} x{n}" for r, n in reasons[kind].most_common())
                    print(f"  {kind:<17} estimation {c['estimation']}/{sum(c.values())}"
                          + (f"   ({why})" if why else ""))


if __name__ == "__main__":
    main()
