"""Seconds to generate a 5-minute flight (issue 4 goal: <= 2 s), per scenario.

    .venv/bin/python bench/bench_flightmodel.py [--seconds 300] [--repeat 3]

The model's matrix products are small; on a busy two-core machine OpenBLAS's threads
cost more than they give (measured 0.13 s single-threaded against 0.3-1.4 s threaded
with the load at 4.7). Set OPENBLAS_NUM_THREADS yourself to compare; unset, this script
reports whatever the environment gives.
"""

import argparse
import os
import time

from ledlmodel import scenario_source

SCENARIOS = ("rudder-doublet", "steady-turn", "powered-cruise", "day")


def generate(name, seconds, seed=0):
    t0 = time.perf_counter()
    src = scenario_source(name, seed=seed)
    done = 0
    n = int(seconds * src.tick_hz)
    while done < n:                          # in the server's 1-second blocks
        done += len(src.next_ticks(min(200, n - done)))
    return time.perf_counter() - t0


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=300.0)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    generate("rudder-doublet", 5.0)          # warm-up (imports, first allocations)
    print(f"flight model: seconds to generate a {args.seconds:.0f} s flight "
          f"(best of {args.repeat}; OPENBLAS_NUM_THREADS="
          f"{os.environ.get('OPENBLAS_NUM_THREADS', 'unset')})")
    for name in SCENARIOS:
        best = min(generate(name, args.seconds, seed=i) for i in range(args.repeat))
        print(f"  {name:16s} {best:6.3f} s   ({args.seconds / best:7.0f}x real time)")


if __name__ == "__main__":
    main()
