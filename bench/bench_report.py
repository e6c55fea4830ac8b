"""Seconds for `ledl report` of a 5-minute flight, whole process (issue 13 goal: <= 5 s).

    .venv/bin/python bench/bench_report.py [--repeat 3] [--calibrated]

The flight is the flight model's `day` scenario (8 manoeuvres, 310 s) through the
logger's filter into the host's HDF5 writer (tests/analysis/flightgen.py); the timing is
of the `ledl` console script as a user runs it: start-up, imports, reading, finding and
judging the manoeuvres, 11 figures and two pages.
"""
import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests" / "analysis"))

import dayflights as flightgen  # noqa: E402


def _child_cpu():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def run(flight, out):
    """(wall s, CPU s) of one `ledl report` process."""
    script = Path(sys.executable).with_name("ledl")
    c0, t0 = _child_cpu(), time.perf_counter()
    subprocess.run([str(script), "report", str(flight), "--out", str(out)], check=True,
                   stdout=subprocess.DEVNULL)
    return time.perf_counter() - t0, _child_cpu() - c0


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--calibrated", action="store_true",
                    help="engineering-unit file (as the calibration issue writes)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        flight, _ = flightgen.day_flight(Path(tmp) / "flight-001.h5",
                                         calibrated=args.calibrated)
        runs = [run(flight, Path(tmp) / f"r{k}") for k in range(args.repeat)]
        times, cpu = [w for w, _ in runs], [c for _, c in runs]
        pngs = list((Path(tmp) / "r0").rglob("*.png"))
        size = sum(p.stat().st_size for p in pngs)
    print(f"ledl report, {flightgen.day_seconds():.0f} s day flight "
          f"({'engineering units' if args.calibrated else 'counts'}): "
          f"first {times[0]:.2f} s, best {min(times):.2f} s of {args.repeat} (goal <= 5 s); "
          f"CPU {min(cpu):.2f} s; {len(pngs)} figures, {size / 1e3:.0f} kB; "
          f"load average {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
