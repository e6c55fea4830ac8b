"""Flight files for the analysis tests, made without a serial line: the flight model's
counts through the logger's filter (tests/e2e/reference.py, checked bit for bit against
the firmware there) into the host's own HDF5 writer. Optionally "calibrated" the way the
calibration issue's interface says (float64 engineering units, `<name>_counts` twin), so
the analysis is tested on both kinds of file. The truth is for checking only."""
import sys
from pathlib import Path

import h5py
import numpy as np

sys.path.insert(0, str(Path(__file__).parents[1] / "e2e"))

from reference import reference_samples  # noqa: E402

from ledl import formats as f  # noqa: E402
from ledl.store.decode import Flight, Gap, Mark, LOST  # noqa: E402
from ledl.store.hdf5 import write_flight  # noqa: E402
from ledlmodel import Params, calibration, scenario_source  # noqa: E402
from ledlmodel.scenarios import plan  # noqa: E402

CHANNELS = [("rwing", None), ("lwing", None), ("tail_up", None), ("tail_side", None),
            ("gyro1", "z"), ("gyro2", "x"), ("accel1", "y"), ("accel2", "z"),
            ("elevator", None), ("rudder", None), ("aileron", None), ("alpha", None),
            ("beta", None), ("airspeed", None), ("vref", None), ("spare", None)]
UDUNITS = {"deg": "degree", "deg/s": "degree/s", "g": "m s-2", "N m": "N m", "m/s": "m/s",
           "V": "V"}
G = 9.80665
_CACHE = {}


def model_counts(scenario="day", seed=0, seconds=None):
    """(counts at 20 Hz int16 (n, 16), truth dict) of a flight-model flight."""
    key = (scenario, seed, seconds)
    if key not in _CACHE:
        src = scenario_source(scenario, seed=seed, seconds=seconds)
        n = int(round(src.seconds * src.tick_hz))
        ticks = src.next_ticks(n)
        samples = reference_samples(ticks)
        starts = [(t0, m.name, m.length) for t0, m in plan(scenario).items
                  if t0 < src.seconds]
        _CACHE[key] = (samples, dict(manoeuvres=starts, marks=[t / 200 for t in src.event_marks]))
    samples, truth = _CACHE[key]
    return samples.copy(), truth


def channels(axes=None):
    """CHANNELS with the inertial sensors' axes of a mount ({channel: axis}, e.g. a
    source's .axes; None: the default table's)."""
    return [(n, (axes or {}).get(n, a)) for n, a in CHANNELS]


def header(n_channels=16, start_time=1765600000.0, axes=None):
    return {"format": 1, "fw": "0.1.0", "logger_id": 7, "flight": 1, "rate_hz": 20,
            "oversample": 10, "adc_bits": 12,
            "filter": {"type": "single-pole IIR", "alpha": [37, 256], "cutoff_hz": 4.979,
                       "delay_s": 0.0296},
            "start_time": start_time, "ring": True, "commit_frames": 10, "notes": "",
            "channels": [{"name": n, "input": i, "axis": a, "desc": n}
                         for i, (n, a) in enumerate(channels(axes)[:n_channels])]}


def write(path, samples, marks=(), gaps=(), calibrated=False, number=1, axes=None,
          start_time=1765600000.0):
    """An HDF5 flight file from 20 Hz counts. marks: times (s); gaps: (start_s, frames);
    axes: the gyro and accelerometer mount ({channel: axis}; None: the default table's)."""
    samples = np.array(samples, np.int16)
    for start_s, frames in gaps:
        i = int(round(start_s * 20))
        samples[i:i + frames] = f.FILL_VALUE
    head = header(start_time=start_time, axes=axes)
    fl = Flight(number=number, header=head, channels=head["channels"], rate_hz=20,
                start_frame=0, samples=samples,
                gaps=[Gap(int(round(s * 20)), n, LOST) for s, n in gaps],
                marks=[Mark(int(round(t * 20)), 1, k + 1) for k, t in enumerate(marks)],
                ended=True, seqs=[1, 2])
    fl.header["flight"] = number
    write_flight(path, fl, 7, force=True)
    if calibrated:
        calibrate_in_place(path)
    return path


def calibrate_in_place(path):
    """What the calibration issue's writer is agreed to produce (COMMON.md interface)."""
    cal = calibration()
    with h5py.File(path, "r+") as h5:
        for name, _axis in CHANNELS:
            c = cal[name]
            d = h5[name]
            counts = d[...]
            attrs = dict(d.attrs)
            del h5[name]
            h5[name + "_counts"] = counts
            value = (counts - c["offset_counts"]) / c["counts_per_unit"]
            value[counts == f.FILL_VALUE] = np.nan
            units = UDUNITS[c["units"]]
            if c["units"] == "g":
                value = value * G
            new = h5.create_dataset(name, data=value)
            for k, v in attrs.items():
                if k not in ("units", "_FillValue", "actual_range", "DIMENSION_LIST"):
                    new.attrs[k] = v
            new.attrs["units"] = units
            new.attrs["calibration"] = "flight model nominal"
            new.attrs["calibration_coefficients"] = [c["offset_counts"], c["counts_per_unit"]]
            new.dims[0].attach_scale(h5["time"])
            h5[name + "_counts"].dims[0].attach_scale(h5["time"])
            h5[name + "_counts"].attrs["units"] = "count"


def fly(path, scenario="day", seed=0, overrides=None, axes=None, calibrated=True,
        seconds=None, number=1, start_time=1765600000.0):
    """A flight file of any scenario with --param overrides ({name: value}) and a mount
    (None: the scenario's own), marks at the manoeuvre starts; returns (path, source),
    the source holding the truth (source.truth(), source.P, source.axes)."""
    P = Params().with_flat(overrides or {})
    src = scenario_source(scenario, seed=seed, seconds=seconds, axes=axes, params=P)
    samples = reference_samples(src.next_ticks(int(round(src.seconds * src.tick_hz))))
    write(path, samples, marks=[t / src.tick_hz for t in src.event_marks],
          calibrated=calibrated, number=number, axes=src.axes, start_time=start_time)
    return path, src


def day_flight(path, seed=0, calibrated=False, with_marks=True):
    samples, truth = model_counts("day", seed)
    return write(path, samples, marks=truth["marks"] if with_marks else (),
                 calibrated=calibrated), truth


def day_seconds():
    return plan("day").seconds


def truth_manoeuvres(truth_path, seconds=None):
    """[(start s, type)] the truth file says were flown (names as the host's types)."""
    with h5py.File(truth_path, "r") as t:
        times = t["events/time"][:]
        names = [n.decode() if isinstance(n, bytes) else str(n) for n in t["events/name"][:]]
    return [(float(s), n.replace("-", "_")) for s, n in zip(times, names)
            if seconds is None or s < seconds]
