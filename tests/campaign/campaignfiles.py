"""Cheap flight files for the campaign's tests and benchmark, made with the host's own
writer (store.hdf5.write_flight) from synthetic counts: no flight model, ~20 ms a flight.

Each flight: noise on every channel, a 2 Hz pedalling line on every analogue channel
when powered, the airspeed in m/s (a calibrated channel with its counts twin, as
store.hdf5 writes one), a manoeuvre table (analysis.manoeuvres.table) and, on request,
an estimate/<model> group (analysis.estimate.results.write_hdf5) with given values.
"""
import sys
from pathlib import Path

import h5py
import numpy as np

sys.path.insert(0, str(Path(__file__).parents[1] / "analysis"))

from dayflights import header  # noqa: E402  (the default channel table's header)
from ledl.analysis.estimate.results import write_hdf5  # noqa: E402
from ledl.analysis.manoeuvres.find import Manoeuvre  # noqa: E402
from ledl.analysis.manoeuvres.table import write_manoeuvre_table  # noqa: E402
from ledl.store.decode import Flight  # noqa: E402
from ledl.store.hdf5 import write_flight  # noqa: E402

RATE = 20
AIRSPEED = 13                     # channel index
COUNTS_PER_MS = 248.2             # 0.2 V per m/s at 3.3 V / 4096 counts
AIRSPEED_OFFSET = 124.1
PEDAL_HZ = 2.0
START = 1765612800.0
# (type, start s, length s, inputs) of a short card; verdicts given per flight
CARD = (("rudder_doublet", 20.0, 5.0, "rudder"), ("elevator_doublet", 45.0, 1.0, "elevator"),
        ("aileron_doublet", 70.0, 8.0, "aileron"), ("rudder_sweep", 100.0, 40.0, "rudder"),
        ("rudder_doublet", 160.0, 5.0, "rudder"))


def synthetic_counts(seconds, speed, powered, seed):
    rng = np.random.default_rng(seed)
    n = int(seconds * RATE)
    t = np.arange(n) / RATE
    x = 2048 + rng.normal(0, 3, (n, 16))
    if powered:
        phase = rng.uniform(0, 2 * np.pi, 16)
        line = 40 * np.sin(2 * np.pi * PEDAL_HZ * t[:, None] + phase)
        x[:, :14] += line[:, :14]
    x[:, AIRSPEED] = AIRSPEED_OFFSET + COUNTS_PER_MS * (speed + rng.normal(0, 0.05, n))
    return np.clip(np.round(x), 0, 4095).astype(np.int16)


def calibrate_airspeed(path):
    """The airspeed channel in m/s with its counts twin (as store.hdf5 writes a
    calibrated channel)."""
    with h5py.File(path, "r+") as h5:
        counts = h5["airspeed"][...]
        attrs = dict(h5["airspeed"].attrs)
        del h5["airspeed"]
        h5["airspeed_counts"] = counts
        d = h5.create_dataset("airspeed", data=(counts - AIRSPEED_OFFSET) / COUNTS_PER_MS)
        for k, v in attrs.items():
            if k not in ("units", "_FillValue", "actual_range", "DIMENSION_LIST",
                         "calibration"):
                d.attrs[k] = v
        d.attrs["units"] = "m/s"
        d.attrs["calibration"] = "synthetic linear (test)"
        d.dims[0].attach_scale(h5["time"])
        h5["airspeed_counts"].dims[0].attach_scale(h5["time"])


def estimate_data(values, speed, model="lag", manoeuvres=((20.0, 35.0),)):
    """A `ledl estimate` result (results.to_dict's shape, the parts the campaign reads):
    values {name: (estimate, bound)}; bound None: fixed; estimate None: not identified."""
    params = {}
    for name, (v, b) in values.items():
        params[name] = dict(estimate=v, cr_bound=b, cr_bound_plain=b, fixed=b is None,
                            identified=v is not None, prior=0.0, units="per degree")
    return {"model": model, "converged": True, "parameters": params,
            "manoeuvres": [dict(label=f"m{i + 1}", start=a, end=b, speed=speed)
                           for i, (a, b) in enumerate(manoeuvres)]}


def write_synthetic(path, number, speed=7.8, powered=False, verdicts=None, seconds=200.0,
                    notes="", seed=0, logger_id=7, estimates=None, card=CARD):
    """A flight file at path; verdicts: one per CARD item (default all estimation);
    estimates: {model: estimate_data(...)}. Returns path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    head = header(start_time=START + 900.0 * number)
    head.update(flight=number, logger_id=logger_id, notes=notes)
    samples = synthetic_counts(seconds, speed, powered, seed + 1000 * number)
    fl = Flight(number=number, header=head, channels=head["channels"], rate_hz=RATE,
                start_frame=0, samples=samples, gaps=[], marks=[], ended=True, seqs=[1, 2])
    write_flight(path, fl, logger_id, force=True, source_digest=f"synthetic {number}")
    calibrate_airspeed(path)
    verdicts = verdicts or ["estimation"] * len(card)
    ms = [Manoeuvre(start, start + length, kind, inputs=(inp,), verdict=v,
                    reasons=() if v == "estimation" else (f"synthetic {v}",))
          for (kind, start, length, inp), v in zip(card, verdicts) if start + length < seconds]
    write_manoeuvre_table(path, ms)
    if estimates:
        write_hdf5(path, estimates)
    return path


def campaign_folder(root, n, logger_id=7, seed=0, with_estimates=True, seconds=200.0):
    """n flights in root/<logger-id>/: speeds 6.7/7.8/8.9 in turn, every other one
    powered, a few verdicts refly or qualitative; estimates of Cn_beta and Cy_beta with
    honest bounds around a truth (Cn_beta 0.0002, Cy_beta -0.004)."""
    rng = np.random.default_rng(seed)
    paths = []
    for k in range(1, n + 1):
        speed = (6.7, 7.8, 8.9)[k % 3]
        powered = k % 2 == 0
        verdicts = ["estimation"] * len(CARD)
        if k % 5 == 0:
            verdicts[0] = "refly"
        if k % 7 == 0:
            verdicts[2] = "qualitative"
        est = None
        if with_estimates:
            bn, by = 2e-5 * (1 + 0.5 * (k % 3)), 3e-4
            est = {"lag": estimate_data({"Cn_beta": (0.0002 + rng.normal(0, bn), bn),
                                         "Cy_beta": (-0.004 + rng.normal(0, by), by),
                                         "Cl_p": (-0.79, None)}, speed)}
        paths.append(write_synthetic(Path(root) / str(logger_id) / f"flight-{k:03d}.h5", k,
                                     speed, powered, verdicts, seconds, seed=seed,
                                     logger_id=logger_id,
                                     notes="towed glide" if not powered else "",
                                     estimates=est))
    return paths
