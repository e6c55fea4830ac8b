"""`ledl modes`' recall against its settings: the simulator's powered cruise over seeds,
each variant of the modal settings (and of the module constants behind them) scored as
bench_frequency.py scores the command. What docs/FREQUENCY.md "Measured" says about the
settings comes from here:

    .venv/bin/python bench/modes_settings.py [--seeds 8] [--variant NAME ...]
        [--consensus NAME --consensus NAME ... [--need 2]]

--consensus: a mode reported only when `need` of the named variants' runs report it
(within 3 %), frequency and damping and bounds their means (a lead, not the method).
"""
import argparse
import sys
import tempfile
from contextlib import contextmanager
from dataclasses import replace
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "tests" / "analysis"))

import numpy as np  # noqa: E402

import freqtruth  # noqa: E402
from ledl.analysis.flightdata import load_flight  # noqa: E402
from ledl.analysis.frequency import evidence, harmonics, modes, output  # noqa: E402
from ledl.analysis.frequency.settings import MODAL  # noqa: E402

# name: (ModalSettings fields, {(module, constant): value})
VARIANTS = {
    "default": ({}, {}),
    "pedalling amplitude linear in the cadence": ({}, {(harmonics, "CADENCE_DEGREE"): 1}),
    "pedalling phase smoothed at 0.1 Hz": ({}, {(harmonics, "PHASE_SMOOTH_HZ"): 0.1}),
    "pedalling left in": ({}, {(harmonics, "remove"): lambda Y, rate, lines: Y}),
    "orders to 40": ({"orders": tuple(range(4, 41, 2))}, {}),
    "block rows 60 (120 wide)": ({"block_rows": 60}, {(modes, "MIN_TOEPLITZ"): 120}),
    "block rows 80 (160 wide)": ({"block_rows": 80}, {(modes, "MIN_TOEPLITZ"): 160}),
    "support 75 %": ({}, {(evidence, "MIN_SUPPORT"): 0.75}),
    "damping bound up to 100 %": ({}, {(evidence, "MAX_DAMPING_CV"): 1.0}),
}


@contextmanager
def patched(constants):
    old = {k: getattr(*k) for k in constants}
    try:
        for (mod, name), value in constants.items():
            setattr(mod, name, value)
        yield
    finally:
        for (mod, name), value in old.items():
            setattr(mod, name, value)


def run(fl, name):
    """The reported modes (JSON dicts, kind "mode") of one variant on one flight."""
    fields, constants = VARIANTS[name]
    with patched(constants):
        res = output.modes_dict("flight", modes.flight_modes(fl, None, replace(MODAL, **fields)))
    return [m for m in res["modes"] if m["kind"] == "mode"]


def consensus(runs, need):
    """Modes that at least `need` of the runs report within 3 % of each other (one from
    each run at most), with their mean frequency, damping and bounds."""
    tagged = sorted(((m["frequency_hz"], k, j) for k, r in enumerate(runs)
                     for j, m in enumerate(r)))
    used, out = set(), []
    for f, k, j in tagged:
        if (k, j) in used:
            continue
        group = [(k, j)]
        for k2, r in enumerate(runs):
            if k2 == k:
                continue
            near = [(abs(m["frequency_hz"] - f), j2) for j2, m in enumerate(r)
                    if (k2, j2) not in used and abs(m["frequency_hz"] / f - 1) < 0.03]
            if near:
                group.append((k2, min(near)[1]))
        if len(group) >= need:
            used.update(group)
            ms = [runs[a][b] for a, b in group]
            out.append({"kind": "mode", **{key: float(np.mean([m[key] for m in ms]))
                        for key in ("frequency_hz", "damping", "frequency_bound",
                                    "damping_bound")}})
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", type=int, default=8)
    ap.add_argument("--variant", action="append", choices=list(VARIANTS))
    ap.add_argument("--consensus", action="append", choices=list(VARIANTS))
    ap.add_argument("--need", type=int, default=2)
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        flights = []
        for seed in range(a.seeds):
            path, truth = freqtruth.cruise(Path(tmp), seed)
            flights.append((load_flight(path), truth))
        if a.consensus:
            found, wrong = [], []
            for fl, truth in flights:
                kept = consensus([run(fl, name) for name in a.consensus], a.need)
                matched, false = freqtruth.score_modes(kept, truth)
                found.append(len(matched))
                wrong.append(len(false))
            print(f"{a.need} of {a.consensus}: matched {found} (sum {sum(found)}), not true "
                  f"{wrong} (sum {sum(wrong)})")
            return
        for name in a.variant or VARIANTS:
            found, wrong = [], []
            for fl, truth in flights:
                matched, false = freqtruth.score_modes(run(fl, name), truth)
                found.append(len(matched))
                wrong.append(len(false))
            print(f"{name:34s} matched {found} (sum {sum(found)}), not true {wrong} "
                  f"(sum {sum(wrong)})", flush=True)

if __name__ == "__main__":
    main()
