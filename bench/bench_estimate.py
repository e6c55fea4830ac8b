"""`ledl estimate`: seconds (issue 22 goals: one doublet by filter error <= 10 s, a day's
doublets jointly <= 60 s) and the statistics against the flight model's truth.

    .venv/bin/python bench/bench_estimate.py [--quick] [--only timing|rudder|...|dutch]

Timing: one calm-dawn rudder doublet (filter error, chosen by the method's own test) and
a "day": five `day` flights' rudder, aileron and Dutch-roll doublets from their
manoeuvre table, fitted jointly (shared derivatives, each manoeuvre its own initial
state and biases). Wall-clock is the goal; CPU time beside it, and the load average: on
this shared two-core machine the wall time of the same fit varies 2-3x with the load.

Statistics (stiff tail boom; truth from the flight model's Params, mapped here): per
derivative, the seeds whose estimate is within 3 reported bounds of the truth, and the
scatter of the estimates over the seeds against their rms bound (1: bounds honest):

    rudder    single rudder doublets, 10 seeds: calm dawn (the default air), still air,
              and 5 seeds at three times the default turbulence
    elevator  a flight of three elevator doublets in the longitudinal mount, 5 seeds,
              calm dawn and still air
    aileron   a flight of three aileron doublets, 5 seeds, calm dawn and still air (and
              still air with other aileron derivatives)
    dutch     a flight of three Dutch-roll doublets (rudder and aileron), 5 seeds, calm
              dawn
"""
import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests" / "analysis"))

import flightgen as fg  # noqa: E402
from ledl.analysis.estimate import run  # noqa: E402

STIFF = {"control_through_boom": "false"}
STILL = {"atmosphere.sigma_uv": 0, "atmosphere.sigma_w": 0}
TRIPLE = {"atmosphere.sigma_uv": 0.6, "atmosphere.sigma_w": 0.3}
OTHER_AILERONS = {"lateral.Clda": 0.0025, "lateral.Cnda": -0.0018}   # not the defaults
RUDDER = ("Cy_beta", "Cy_dr", "Cl_beta", "Cl_r", "Cn_beta", "Cn_r", "Cn_dr", "Cn0", "tau",
          "vane_x")
ELEVATOR = ("CL_alpha", "CL_q", "CL_de", "Cm_alpha", "Cm_q", "Cm_de", "tau_e")
AILERON = ("Cl_da", "Cn_da", "tau_a", "Cy_beta", "Cl_beta", "Cn_beta", "Cn_r")
DUTCH = RUDDER + ("Cl_da", "Cn_da", "tau_a")


def timed(paths, **kw):
    t0, c0 = time.perf_counter(), time.process_time()
    done = run.run(paths, run.Request(**kw))
    return time.perf_counter() - t0, time.process_time() - c0, done


def load():
    return "load %.1f" % os.getloadavg()[0]


def day_flight(directory, seed):
    frames, src = fg.simulate("day", seed=seed, overrides=STIFF)
    kinds = {"rudder-doublet": "rudder_doublet", "aileron-doublet": "aileron_doublet",
             "dutch-roll": "dutch_roll"}
    rows = sorted((s, s + mv.length, kinds.get(mv.name, mv.name.replace("-", "_")),
                   "estimation" if mv.name in kinds else "qualitative")
                  for s, mv in zip(src.plan.starts(), (m for _, m in src.plan.items)))
    return fg.write_flight(Path(directory) / f"flight-{seed:03d}.h5", frames, rows,
                           axes=src.axes)


def timing(d, flights):
    frames, src = fg.simulate("rudder-doublet", seed=0, overrides=STIFF)
    single = fg.write_flight(Path(d) / "flight-100.h5", frames)
    sec, cpu, done = timed([single], kind="lag")
    data = done.data["lag"]
    print(f"one doublet, {data['method']}: {sec:6.2f} s wall (goal <= 10), "
          f"cpu {cpu:.2f} s, {load()}")
    paths = [day_flight(d, s) for s in range(flights)]
    sec, cpu, done = timed(paths, kind="lag")
    data = done.data["lag"]
    print(f"day: {len(data['manoeuvres'])} doublets of {flights} flights jointly, "
          f"{data['method']}: {sec:6.2f} s wall (goal <= 60), cpu {cpu:.2f} s, "
          f"{len(done.estimates['lag'].fit.names)} parameters, converged "
          f"{data['converged']}, {load()}")
    p = data["parameters"]
    print("  " + ", ".join(f"{n} {p[n]['estimate']:.4g} ± {p[n]['cr_bound']:.2g}"
                           for n in ("tau", "tau_a", "Cl_da", "Cn_da") if p[n]["cr_bound"]))


def statistics(d, label, scenario, seeds, overrides, key, names, truth_of, **kw):
    rows, t0 = [], time.process_time()
    methods = set()
    for seed in seeds:
        frames, src = fg.simulate(scenario, seed=seed, overrides={**STIFF, **overrides})
        path = fg.write_flight(Path(d) / f"{label}-{seed}.h5", frames, axes=src.axes)
        data = run.run([path], run.Request(kind="lag", **kw)).data[key]
        methods.add(data["method"])
        truth, p = truth_of(src), data["parameters"]
        rows.append({n: (p[n]["estimate"], p[n]["cr_bound"], truth[n]) for n in names
                     if p[n]["cr_bound"]})
    print(f"{label}: {len(seeds)} seeds, {'/'.join(sorted(methods))}, "
          f"cpu {time.process_time() - t0:.0f} s")
    every = sum(all(abs(e - t) <= 3 * b for e, b, t in r.values()) for r in rows)
    print(f"  every estimated derivative within 3 bounds: {every} of {len(rows)} seeds")
    for n in names:
        got = [r[n] for r in rows if n in r]
        if not got:
            print(f"  {n:10s} not identified on any seed")
            continue
        e, b, t = map(np.array, zip(*got))
        within = int(np.sum(np.abs(e - t) <= 3 * b))
        ratio = np.std(e, ddof=1) / np.sqrt(np.mean(b ** 2)) if len(e) > 2 else np.nan
        print(f"  {n:10s} within 3 bounds {within}/{len(e)}"
              f"{'' if len(e) == len(rows) else ' (identified on ' + str(len(e)) + ')'}"
              f"   scatter/bound {ratio:4.2f}   mean (est - truth)/bound "
              f"{np.mean((e - t) / b):+5.2f}")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--flights", type=int, default=5)
    ap.add_argument("--quick", action="store_true", help="3 seeds where 10 and 5")
    ap.add_argument("--only", help="timing, rudder, elevator, aileron or dutch")
    args = ap.parse_args()
    ten, five = (range(3), range(3)) if args.quick else (range(10), range(5))
    lat, lon = fg.truth_parameters, fg.longitudinal_truth
    with tempfile.TemporaryDirectory() as d:
        if args.only in (None, "timing"):
            timing(d, args.flights)
        if args.only in (None, "rudder"):
            statistics(d, "rudder calm dawn", "rudder-doublet", ten, {}, "lag", RUDDER, lat)
            statistics(d, "rudder still air", "rudder-doublet", ten, STILL, "lag", RUDDER,
                       lat)
            statistics(d, "rudder 3x turbulence", "rudder-doublet", five, TRIPLE, "lag",
                       RUDDER, lat)
        if args.only in (None, "elevator"):
            statistics(d, "elevator calm dawn", "elevator-doublets", five, {},
                       "longitudinal-lag", ELEVATOR, lon)
            statistics(d, "elevator still air", "elevator-doublets", five, STILL,
                       "longitudinal-lag", ELEVATOR, lon)
        if args.only in (None, "aileron"):
            statistics(d, "aileron calm dawn", "aileron-doublets", five, {}, "lag", AILERON,
                       lat)
            statistics(d, "aileron still air", "aileron-doublets", five, STILL, "lag",
                       AILERON, lat)
            statistics(d, "aileron still air, another aircraft (Cl_da 0.0025, Cn_da -0.0018)",
                       "aileron-doublets", five, {**STILL, **OTHER_AILERONS}, "lag", AILERON,
                       lat)
        if args.only in (None, "dutch"):
            statistics(d, "dutch-roll doublets calm dawn", "dutch-roll-doublets", five, {},
                       "lag", DUTCH, lat)


if __name__ == "__main__":
    main()
