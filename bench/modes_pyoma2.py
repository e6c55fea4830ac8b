"""pyOMA2's SSI-cov with its own automatic clustering (--quick: one of its set-ups, default
Reynders': hierarchical, then k-means on the cluster sizes) on the channels `ledl modes`
identifies from (the same high-pass and pedalling removal, each channel group apart and
all six at once), scored against the simulator's modes as the bench scores ours
(docs/FREQUENCY.md "Measured"). Needs the dev extra (pyoma-2):

    .venv/bin/python bench/modes_pyoma2.py [--seeds 5] [--quick Reynders]
"""
import argparse
import logging
import sys
import tempfile
import warnings
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "tests" / "analysis"))

import freqtruth  # noqa: E402
from ledl.analysis.flightdata import load_flight  # noqa: E402
from ledl.analysis.frequency import modes  # noqa: E402
from ledl.analysis.frequency.settings import MODAL  # noqa: E402


def pyoma_modes(Z, rate, quick="Reynders"):
    """[(freq, damping)] of pyOMA2's SSI-cov and one of its automatic clusterings on Z."""
    from pyoma2.algorithms import SSI
    from pyoma2.algorithms.data.run_params import Clustering
    from pyoma2.setup import SingleSetup

    i = max(MODAL.block_rows, -(-modes.MIN_TOEPLITZ // Z.shape[1]))   # as ours
    setup = SingleSetup(Z, fs=rate)
    alg = SSI(name="cov", method="cov", br=i, ordmax=min(80, (i - 2) * Z.shape[1]))
    setup.add_algorithms(alg)
    setup.run_by_name("cov")
    alg.add_clustering(Clustering(name="m", quick=quick, freqlim=MODAL.band_hz))
    try:
        alg.run_clustering("m")
    except Exception as e:      # its clustering fails on some sets (no poles left ...)
        print(f"  pyOMA2's {quick} clustering failed: {type(e).__name__}: {e}"[:160])
        return []
    res = alg.result.clustering_results["m"]
    return [(float(f), float(z)) for f, z in zip(np.atleast_1d(res.Fn), np.atleast_1d(res.Xi))
            if 0 < z <= MODAL.max_damping]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--quick", default="Reynders", help="pyOMA2's clustering set-up")
    a = ap.parse_args()
    logging.getLogger("pyoma2").setLevel(logging.ERROR)
    warnings.simplefilter("ignore")
    with tempfile.TemporaryDirectory() as tmp:
        for seed in range(a.seeds):
            path, truth = freqtruth.cruise(Path(tmp), seed)
            fl = load_flight(path)
            pedal = modes._pedal_channels(fl)
            lines, channels, grouped = modes.group_records(
                fl, pedal, modes._stretch(fl, pedal, None), MODAL)
            Y = np.column_stack(list(channels.values()))
            sets = {"all six": Y / Y.std(axis=0)}
            sets.update({g.name: Z / Z.std(axis=0) for g, Z in grouped})
            found = {k: pyoma_modes(Z, fl.rate_hz, a.quick) for k, Z in sets.items()}
            groups = [m for k, ms in found.items() if k != "all six" for m in ms]
            for label, ms in (("all six", found["all six"]), ("groups", groups)):
                rows = [{"kind": "mode", "frequency_hz": f, "damping": z,
                         "damping_bound": None, "frequency_bound": None} for f, z in ms]
                matched, false = freqtruth.score_modes(rows, truth)
                harm = [round(f, 2) for f, z in ms for h in lines
                        if abs(f / h.freq_hz - 1) < 0.05 and z < 0.06]
                print(f"seed {seed} pyOMA2 {label}: {len(ms)} modes, matched {len(matched)} "
                      f"{sorted(matched)}, not true {len(false)}, lightly damped at the "
                      f"pedalling lines {harm}", flush=True)


if __name__ == "__main__":
    main()
