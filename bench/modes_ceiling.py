"""What the stabilisation diagrams of `ledl modes` hold, against the simulator's modes:
per seed, the true modes that some cluster of some channel group (kept by the bootstrap
or rejected by it) matches within 3 % in frequency and 40 % in damping. An oracle's
pick: the truth chooses among the clusters, so this is a ceiling for any acceptance rule
on these clusters, not a result (docs/FREQUENCY.md "Measured"):

    .venv/bin/python bench/modes_ceiling.py [--seeds 5]
"""
import argparse
import sys
import tempfile
from pathlib import Path


HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "tests" / "analysis"))

import freqtruth  # noqa: E402
from ledl.analysis.flightdata import load_flight  # noqa: E402
from ledl.analysis.frequency import modes  # noqa: E402
from ledl.analysis.frequency.settings import MODAL  # noqa: E402


def clusters_of(fl, s=MODAL):
    """(group, kept?, freq, damping) of every cluster of every group, as flight_modes
    forms them (the whole flight)."""
    pedal = modes._pedal_channels(fl)
    *_, grouped = modes.group_records(fl, pedal, modes._stretch(fl, pedal, None), s)
    out = []
    for group, Z in grouped:
        res = modes.identify_group(Z, fl.rate_hz, s)
        out += [(group.name, True, m.freq_hz, m.damping) for m in res.modes]
        out += [(group.name, False, c.freq_hz, c.damping) for c in res.rejected]
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", type=int, default=5)
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        for seed in range(a.seeds):
            path, truth = freqtruth.cruise(Path(tmp), seed)
            found = clusters_of(load_flight(path))
            hit = {kept: sorted({n for n, f0, z0 in truth for g, k, f, z in found
                                 if (k or not kept) and abs(f / f0 - 1) <= 0.03
                                 and abs(z / z0 - 1) <= 0.4}) for kept in (True, False)}
            print(f"seed {seed}: {len(found)} clusters; true modes some kept cluster "
                  f"matches {hit[True]}, some cluster at all {hit[False]}")


if __name__ == "__main__":
    main()
