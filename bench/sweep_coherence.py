"""How well the simulator's sweeps define frequency responses: per response channel, the
share of 0.2-2 Hz where a plain Welch estimate (12.8 s windows) has coherence >= 0.8, and
there the largest difference from the simulator's noise-free truth
(`ledlmodel.response.frequency_response`), in the default air and in still air.

    .venv/bin/python bench/sweep_coherence.py [--seeds 2] [--speed 7.8]

A science check of the scenarios (rudder-sweeps, elevator-sweeps), not of any host tool:
the estimate here is the simplest one, so its errors bound what a better one (composite
windows) should reach.
"""
import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np
from scipy import signal

REPO = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(REPO / "tests" / "analysis"), str(REPO / "tests" / "e2e")]

import dayflights  # noqa: E402
from ledl.analysis.flightdata import load_flight  # noqa: E402
from ledlmodel.response import frequency_response  # noqa: E402

G0 = 9.80665            # the host's m s-2 per the model's g
SWEEPS = {"rudder-sweeps": ("rudder", ("gyro1", "gyro2", "accel1", "beta", "tail_side")),
          "elevator-sweeps": ("elevator", ("gyro1", "accel2", "alpha", "tail_up"))}
STILL = {"atmosphere.sigma_w": 0, "atmosphere.sigma_uv": 0}


def check(scenario, overrides, seed, tmp):
    control, outputs = SWEEPS[scenario]
    path = Path(tmp) / f"{scenario}-{seed}.h5"
    _, src = dayflights.fly(path, scenario, seed=seed, overrides=overrides)
    fl = load_flight(path)
    sel = fl.time >= 5
    u = fl.channels[control][sel]
    rows = []
    for name in outputs:
        y = fl.channels[name][sel] / (G0 if fl.units[name] == "m s-2" else 1)
        f, pxy = signal.csd(u, y, fs=20, nperseg=256)
        _, pxx = signal.welch(u, fs=20, nperseg=256)
        _, coh = signal.coherence(u, y, fs=20, nperseg=256)
        band = (f >= 0.2) & (f <= 2.0)
        truth = frequency_response(f[band], inputs=(control,), outputs=(name,),
                                   params=src.P, axes=src.axes).of(name, control)
        ratio = (pxy / pxx)[band] / truth
        good = coh[band] >= 0.8
        db = np.abs(20 * np.log10(np.abs(ratio[good]))).max() if good.any() else np.nan
        deg = np.abs(np.degrees(np.angle(ratio[good]))).max() if good.any() else np.nan
        rows.append((name, 100 * good.mean(), db, deg))
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=2)
    ap.add_argument("--speed", type=float, default=7.8)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        for scenario in SWEEPS:
            for label, air in (("default air", {}), ("still air", STILL)):
                print(f"{scenario}, {label}, {args.speed} m/s")
                for seed in range(args.seeds):
                    rows = check(scenario, {**air, "airframe.speed": args.speed}, seed, tmp)
                    print(f"  seed {seed}: " + "; ".join(
                        f"{n} {share:.0f} % ({db:.1f} dB, {deg:.0f} deg)"
                        for n, share, db, deg in rows))


if __name__ == "__main__":
    main()
