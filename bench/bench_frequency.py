"""Seconds for `ledl frequency` on a sweep (goal <= 10 s) and `ledl modes` on a five-minute
flight (goal <= 20 s), the whole command from the flight file on, and the agreement
figures docs/FREQUENCY.md quotes, over several seeds:

    .venv/bin/python bench/bench_frequency.py [--seeds 5] [--turbulence] [--only modes]
        [--seconds 300]

* sweeps: the card's rudder-sweeps (lateral mount) and elevator-sweeps (longitudinal)
  flights, calm air unless --turbulence; per response the share of 0.2-2 Hz with
  coherence >= 0.8 and the largest dB and degree errors there against the model's
  noise-free H(f); each primary fit's J; the rudder's authority bandwidth
* modes: powered-cruise (five minutes, the default air and its local gusts): the
  simulator's modes found within 3 % and 40 % (or 3 informative bounds), reported modes
  that are none of them, the pedalling harmonics; --seconds flies a longer cruise (does
  the recall grow with the record? docs/FREQUENCY.md "Measured")

Wall-clock is what the goals are about; process CPU time is printed beside it because on
this shared two-core machine the wall time of one run varies 2-4x with the load.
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

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "tests" / "analysis"))

import flightgen as fg  # noqa: E402
import freqtruth  # noqa: E402

CALM = {"atmosphere.sigma_uv": 0, "atmosphere.sigma_w": 0}
LEDL = str(Path(sys.executable).with_name("ledl"))
PRIMARY = {"yaw rate", "tail side bending", "pitch rate", "normal acceleration",
           "angle of attack", "tail-up bending"}


def timed(args):
    """(wall s, CPU s of the child) of one `ledl` run."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    r = subprocess.run([LEDL, *args], capture_output=True, text=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if r.returncode:
        raise SystemExit(f"ledl {' '.join(args)} failed: {r.stdout}{r.stderr}")
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def sweeps(d, seeds, overrides):
    times = []
    for scenario in ("rudder-sweeps", "elevator-sweeps"):
        for seed in seeds:
            frames, src = fg.simulate(scenario, seed=seed, overrides=overrides)
            path = fg.write_flight(d / f"{scenario}-{seed}.h5", frames, axes=src.axes)
            out = d / f"{scenario}-{seed}.json"
            wall, cpu = timed(["frequency", str(path), "--manoeuvre", "1", "--json", str(out)])
            times.append((wall, cpu))
            data = json.loads(out.read_text())
            fits = {f["output"]: f["cost_J"] for f in data["fits"]}
            cells = []
            for r in data["responses"]:
                f = np.array(r["frequency_hz"], float)
                H = 10 ** (np.array(r["magnitude_db"], float) / 20) * \
                    np.exp(1j * np.radians(np.array(r["phase_deg"], float)))
                t = freqtruth.response(src, r["input"], r["channel"], f)
                band = (f >= 0.2) & (f <= 2.0)
                ok = band & (np.array(r["coherence"], float) >= 0.8)
                db = np.abs(20 * np.log10(np.abs(H / t)))[ok]
                deg = np.abs(np.degrees(np.angle(H / t)))[ok]
                mark = "*" if r["output"] in PRIMARY else ""
                cells.append(f"{r['output']}{mark} {ok.sum() / band.sum():.2f} "
                             f"{db.max() if ok.any() else 0:.1f}dB/"
                             f"{deg.max() if ok.any() else 0:.0f}deg "
                             f"J {fits.get(r['output'], float('nan')):.0f}")
            bw = data["bandwidth"][0]["frequency_hz"] if data["bandwidth"] else None
            print(f"  {scenario} seed {seed}: {wall:.1f} s ({cpu:.1f} s CPU)"
                  + (f", bandwidth {bw:.2f} Hz" if bw else ""))
            print("    " + "; ".join(cells))
    w = [t[0] for t in times]
    print(f"  ledl frequency on one sweep: wall {np.median(w):.1f} s median, {max(w):.1f} s "
          f"max; CPU {np.median([t[1] for t in times]):.1f} s median (goal 10 s)")


def modes(d, seeds, seconds=None):
    times, found, wrong = [], [], []
    for seed in seeds:
        path, truth = freqtruth.cruise(d, seed, seconds)
        out = d / f"cruise-{seed}.json"
        wall, cpu = timed(["modes", str(path), "--json", str(out)])
        times.append((wall, cpu))
        data = json.loads(out.read_text())
        matched, false = freqtruth.score_modes(data["modes"], truth)
        found.append(len(matched))
        wrong.append(len(false))
        harm = [round(m["frequency_hz"], 2) for m in data["modes"] if m["kind"] == "harmonic"]
        print(f"  seed {seed}: {wall:.1f} s ({cpu:.1f} s CPU); matched {len(matched)} "
              f"{sorted(matched)}, not true {len(false)} "
              f"{[round(m['frequency_hz'], 2) for m in false]}, harmonics {harm}")
    w = [t[0] for t in times]
    goal = sum(f >= 4 and x <= 1 for f, x in zip(found, wrong))
    print(f"  ledl modes on {seconds or 300:.0f} s: wall {np.median(w):.1f} s median, "
          f"{max(w):.1f} s max; CPU {np.median([t[1] for t in times]):.1f} s median (goal 20 s "
          f"on 300 s); matched per seed {found}, not true per seed {wrong}; the issue's goal "
          f"(>= 4 matched, <= 1 not true) on {goal} of {len(found)} seeds")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", type=int, default=int(os.environ.get("BENCH_SEEDS", 5)),
                    help="seeds 0 .. N-1")
    ap.add_argument("--only", choices=("sweeps", "modes"), help="one of the two parts")
    ap.add_argument("--seconds", type=float, help="the cruise's length (default 300 s)")
    ap.add_argument("--turbulence", action="store_true",
                    help="sweeps in the default air instead of calm")
    a = ap.parse_args()
    seeds = range(a.seeds)
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        if a.only != "modes":
            print("sweeps (* primary outputs: share of 0.2-2 Hz reliable, worst error there, J)")
            sweeps(d, seeds, {} if a.turbulence else CALM)
        if a.only != "sweeps":
            print("modes (powered cruise, default air)")
            modes(d, seeds, a.seconds)


if __name__ == "__main__":
    main()
