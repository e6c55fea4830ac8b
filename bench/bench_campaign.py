"""The campaign on 150 flights (issue 24 goals): catalogue rebuild <= 10 s, `ledl find`
<= 0.5 s, `ledl campaign` <= 10 s, the catalogue's update after one download <= 1 s.

    .venv/bin/python bench/bench_campaign.py [--flights 150] [--seconds 300] [--repeat 3]

The folder: synthetic 5-minute flights made with the host's own writer
(tests/campaign/campaignfiles.py: noise, a 2 Hz pedalling line on the powered ones, the
airspeed calibrated, a manoeuvre table of 5 and a lag-model estimate each), at the three
speeds of the seed's matrix. Timed as a user runs them: whole `ledl` processes (wall,
with their CPU), and the update a download's hook makes in its own process (after one
new flight and a grown one), both whole and as the function alone.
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
sys.path.insert(0, str(REPO / "tests" / "campaign"))

import campaignfiles as cf  # noqa: E402
from ledl.campaign import catalogue  # noqa: E402

GOALS = {"rebuild": 10.0, "find": 0.5, "campaign": 10.0, "update": 1.0}


def _child_cpu():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def ledl(*args):
    """(wall s, CPU s) of one `ledl` process."""
    script = Path(sys.executable).with_name("ledl")
    c0, t0 = _child_cpu(), time.perf_counter()
    subprocess.run([str(script), *map(str, args)], check=True, stdout=subprocess.DEVNULL,
                   stderr=subprocess.DEVNULL)
    return time.perf_counter() - t0, _child_cpu() - c0


def one_download(root, n, seconds, k):
    """What a download does to the folder: the last flight grew, a new one came."""
    folder = root / "7"
    cf.write_synthetic(folder / f"flight-{n:03d}.h5", n, seconds=seconds + 10 * k,
                       powered=n % 2 == 0)
    cf.write_synthetic(folder / f"flight-{n + 1 + k:03d}.h5", n + 1 + k, seconds=seconds)


def _best(runs):
    wall = [w for w, _ in runs]
    cpu = [c for _, c in runs]
    return f"{min(wall):.2f}-{max(wall):.2f} s wall ({min(cpu):.2f}-{max(cpu):.2f} s CPU)"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--flights", type=int, default=150)
    ap.add_argument("--seconds", type=float, default=300.0)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        t0 = time.perf_counter()
        cf.campaign_folder(root, args.flights, seconds=args.seconds)
        size = sum(p.stat().st_size for p in root.rglob("*.h5")) / 1e6
        print(f"{args.flights} flights of {args.seconds:.0f} s ({size:.0f} MB) made in "
              f"{time.perf_counter() - t0:.0f} s; load average {os.getloadavg()[0]:.1f}")
        results = {}
        results["rebuild"] = [ledl("catalog", root, "--rebuild") for _ in range(args.repeat)]
        results["find"] = [ledl("find", root, "--type", "rudder_doublet", "--verdict",
                                "estimation", "--speed", "6.2:7.2", "--json")
                           for _ in range(args.repeat)]
        results["campaign"] = [ledl("campaign", root) for _ in range(args.repeat)]
        whole, alone = [], []
        for k in range(args.repeat):
            one_download(root, args.flights, args.seconds, 2 * k)
            whole.append(ledl("catalog", root))
            one_download(root, args.flights, args.seconds, 2 * k + 1)
            c0, t0 = time.process_time(), time.perf_counter()
            report = catalogue.update(root)       # imports warm after the first: as in
            alone.append((time.perf_counter() - t0, time.process_time() - c0))  # download
            assert report.read == 2, report.summary()
        results["update"] = alone[1:] or alone
        for name, runs in results.items():
            print(f"{name:<9} {_best(runs)}   goal <= {GOALS[name]:g} s")
        print(f"{'update':<9} as its own `ledl catalog` process: {_best(whole)}")
        worst = {n: min(w for w, _ in r) for n, r in results.items()}
        missed = [n for n, w in worst.items() if w > GOALS[n]]
        if missed:
            print(f"over the goal (best run): {', '.join(missed)} (load average "
                  f"{os.getloadavg()[0]:.1f})")


if __name__ == "__main__":
    main()
