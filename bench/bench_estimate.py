"""Seconds for `ledl estimate` (issue 14 goals: one doublet with the lag model <= 10 s,
a joint fit of a day's doublets <= 60 s), the whole job from the flight files on.

    .venv/bin/python bench/bench_estimate.py [--flights 5]

A "day" is --flights flight-model `day` flights (seeds 0..N-1, calm air), each with its
two rudder doublets listed in a manoeuvre table as the debrief would write it, fitted
jointly (shared derivatives, each doublet with its own initial state and biases). The
files are calibrated with the simulated sensors' calibration and the installation
measured from the simulator, as in the tests (the boom is the default, flexible one).

Wall-clock is what the goal is about; process CPU time is printed beside it because on
this shared two-core machine the wall time of the same fit varies 2-3x with the load.
"""
import argparse
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests" / "analysis"))

import flightgen as fg  # noqa: E402
from ledl.analysis.estimate import run  # noqa: E402

CALM = {"atmosphere.sigma_uv": 0, "atmosphere.sigma_w": 0}


def day_flight(directory, seed):
    frames, src = fg.simulate("day", seed=seed, overrides=CALM)
    starts = src.plan.starts()
    rows = [(s, s + mv.length, "rudder_doublet", "estimation")      # the inputs' span
            for s, (_, mv) in zip(starts, src.plan.items) if mv.name == "rudder-doublet"]
    others = [(s, s + mv.length, mv.name.replace("-", "_"), "qualitative")
              for s, (_, mv) in zip(starts, src.plan.items) if mv.name != "rudder-doublet"]
    rows = sorted(rows + others)
    return fg.write_flight(Path(directory) / f"flight-{seed:03d}.h5", frames, rows)


def timed(paths, **kw):
    t0, c0 = time.perf_counter(), time.process_time()
    done = run.run(paths, run.Request(**kw))
    timed.cpu = time.process_time() - c0
    return time.perf_counter() - t0, done


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--flights", type=int, default=5)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as d:
        single_frames, src = fg.simulate("rudder-doublet", seed=0, overrides=CALM)
        single = fg.write_flight(Path(d) / "flight-100.h5", single_frames)
        ac, _ = fg.installation_toml(src, Path(d) / "installation.toml")
        sec, done = timed([single], kind="lag", aircraft_file=ac)
        fit = done.estimates["lag"].fit
        print(f"one doublet, lag model:        {sec:6.2f} s  (goal <= 10)  "
              f"cpu {timed.cpu:.2f} s, {fit.evaluations} evaluations, "
              f"{fit.relaxations} relaxations")
        sec, done = timed([single], kind="lag", compare=True, aircraft_file=ac)
        print(f"one doublet, lag + rigid:      {sec:6.2f} s  cpu {timed.cpu:.2f} s")
        paths = [day_flight(d, s) for s in range(args.flights)]
        sec, done = timed(paths, kind="lag", aircraft_file=ac)
        est = done.estimates["lag"]
        print(f"day: {len(est.segments)} doublets jointly, lag: {sec:6.2f} s  (goal <= 60)  "
              f"cpu {timed.cpu:.2f} s, {len(est.fit.names)} parameters, "
              f"converged={est.fit.converged}")
        tau = done.data["lag"]["parameters"]["tau"]
        print(f"  tau {tau['estimate']:.4f} +- {tau['cr_bound']:.4f} s")


if __name__ == "__main__":
    main()
