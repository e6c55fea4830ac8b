"""Seconds for `ledl report` of a 5-minute flight, whole process (issue 26 goal: <= 2.5 s).

    .venv/bin/python bench/bench_report.py [--repeat 3] [--calibrated] [--workers N]

The flight is the flight model's `day` scenario (8 manoeuvres, 310 s) through the
logger's filter into the host's HDF5 writer (tests/analysis/dayflights.py). The time that
counts is of the `ledl` console script as a user runs it: start-up, imports, reading,
finding and judging the manoeuvres, 10 figures and two pages (wall and CPU, the workers'
included). Then one instrumented run in a process of its own gives the phases: imports
(ledl's command line and the debrief), read and analyse, sections and figures (the
workers' start, matplotlib's import before it), pages.
"""
import argparse
import json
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

PHASES = """
import json, resource, sys, time
def cpu():
    return sum(r.ru_utime + r.ru_stime for r in (resource.getrusage(resource.RUSAGE_SELF),
                                                resource.getrusage(resource.RUSAGE_CHILDREN)))
t0, c0 = time.perf_counter(), cpu()
from ledl.cli import cli  # noqa: F401 (what the console script imports first)
from ledl.analysis.debrief.report import build_report
t1, c1 = time.perf_counter(), cpu()
rep = build_report(sys.argv[1], sys.argv[2], int(sys.argv[3]) or None)
print(json.dumps({"imports": (t1 - t0, c1 - c0), **rep.timings}))
"""


def _child_cpu():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def run(flight, out, workers):
    """(wall s, CPU s) of one `ledl report` process (its workers included)."""
    script = Path(sys.executable).with_name("ledl")
    env = dict(os.environ)
    if workers:
        env["LEDL_REPORT_WORKERS"] = str(workers)
    c0, t0 = _child_cpu(), time.perf_counter()
    subprocess.run([str(script), "report", str(flight), "--out", str(out)], check=True,
                   stdout=subprocess.DEVNULL, env=env)
    return time.perf_counter() - t0, _child_cpu() - c0


def phases(flight, out, workers):
    r = subprocess.run([sys.executable, "-c", PHASES, str(flight), str(out), str(workers)],
                       check=True, capture_output=True, text=True)
    return json.loads(r.stdout)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--calibrated", action="store_true",
                    help="engineering-unit file (as the calibration issue writes)")
    ap.add_argument("--workers", type=int, default=0,
                    help="rendering processes (default: every core; 1: in the process)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        flight, _ = flightgen.day_flight(Path(tmp) / "flight-001.h5",
                                         calibrated=args.calibrated)
        load = os.getloadavg()[0]
        runs = [run(flight, Path(tmp) / f"r{k}", args.workers) for k in range(args.repeat)]
        steps = phases(flight, Path(tmp) / "phases", args.workers)
        times, cpu = [w for w, _ in runs], [c for _, c in runs]
        pngs = list((Path(tmp) / "r0").rglob("*.png"))
        size = sum(p.stat().st_size for p in pngs)
    print(f"ledl report, {flightgen.day_seconds():.0f} s day flight "
          f"({'engineering units' if args.calibrated else 'counts'}, "
          f"{args.workers or os.cpu_count()} worker(s)): best {min(times):.2f} s of "
          f"{args.repeat} (first {times[0]:.2f} s; goal <= 2.5 s); CPU {min(cpu):.2f} s; "
          f"{len(pngs)} figures, {size / 1e3:.0f} kB; load average {load:.1f} before, "
          f"{os.getloadavg()[0]:.1f} after")
    print("  phases (wall/CPU s): " + ", ".join(f"{k} {w:.2f}/{c:.2f}"
                                              for k, (w, c) in steps.items()))


if __name__ == "__main__":
    main()
