"""What the simulator's estimation scenarios give the debrief: per scenario and trim speed,
the manoeuvres the host's finder names, their verdicts, and the response SNRs (response
standard deviation over its white-noise level, `ledl.analysis.manoeuvres.verdicts.response_snr`) of
the channels each input should move, in the default air (turbulence on).

    .venv/bin/python bench/scenario_snr.py [--seeds 3] [--speeds 6.7,7.8,8.9] [SCENARIO...]

Flight files are made without a serial line (tests/analysis/dayflights.py): the flight
model's counts through the logger's filter into the host's writer, calibrated with the
simulated sensors' own calibration. A science check over seeds, not a test.
"""
import argparse
import collections
import sys
import tempfile
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(REPO / "tests" / "analysis"), str(REPO / "tests" / "e2e")]

import dayflights  # noqa: E402
from ledl.analysis.flightdata import load_flight  # noqa: E402
from ledl.analysis.manoeuvres.table import analyse  # noqa: E402
from ledl.analysis.manoeuvres.verdicts import TAIL_S, response_snr  # noqa: E402

# the scenarios and the channels (by role) whose SNR is reported
SCENARIOS = {
    "rudder-doublets": ("yaw", "roll", "lateral", "beta", "tail_side"),
    "elevator-doublets": ("pitch", "normal", "longitudinal", "alpha", "tail_up"),
    "aileron-doublets": ("roll", "yaw", "lateral", "beta", "tail_side"),
    "dutch-roll-doublets": ("roll", "yaw", "lateral", "beta", "tail_side"),
    "rudder-sweeps": ("yaw", "roll", "lateral", "beta", "tail_side"),
    "elevator-sweeps": ("pitch", "normal", "alpha", "tail_up"),
}
ROLES = {"gyro": {"x": "roll", "y": "pitch", "z": "yaw"},
         "accel": {"x": "longitudinal", "y": "lateral", "z": "normal"}}


def channel_for(fl, role):
    for name, axis in fl.axes.items():
        if ROLES.get(name.rstrip("12"), {}).get(axis) == role and name in fl.channels:
            return name
    return role if role in fl.channels else None


def measure(scenario, speed, seeds, tmp):
    snr, verdicts = collections.defaultdict(list), collections.Counter()
    for seed in seeds:
        path = Path(tmp) / f"{scenario}-{speed}-{seed}.h5"
        dayflights.fly(path, scenario, seed=seed, overrides={"airframe.speed": speed})
        fl = load_flight(path)
        for m in analyse(path):
            verdicts[(m.type, m.verdict)] += 1
            win = (fl.time >= m.start) & (fl.time < m.end + TAIL_S)
            for role in SCENARIOS[scenario]:
                name = channel_for(fl, role)
                if name:
                    snr[role].append(response_snr(fl.channels[name][win]))
    return snr, verdicts


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenarios", nargs="*", default=list(SCENARIOS))
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--speeds", default="6.7,7.8,8.9")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        for scenario in args.scenarios:
            print(scenario)
            for speed in (float(v) for v in args.speeds.split(",")):
                snr, verdicts = measure(scenario, speed, range(args.seeds), tmp)
                cells = " ".join(f"{r} {np.median(v):.1f} ({min(v):.1f})"
                                 for r, v in snr.items())
                found = ", ".join(f"{n} {t} {v}" for (t, v), n in sorted(verdicts.items()))
                print(f"  {speed} m/s  SNR median (min): {cells}\n           {found}")


if __name__ == "__main__":
    main()
