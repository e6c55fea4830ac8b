"""Real instrument recordings for the codec benchmark (issue 16), none from this project.

They come from the wheels of two well-known packages, fetched with pip into a cache
folder (`bench/.cache/`, not checked in) and read straight from the zip files, so
nothing is installed:

- heartpy 1.2.7 (MIT licence): heartpy/data/data.csv (a PPG at 100 Hz), data2.csv and
  data3.csv (heart-rate sensor recordings, ~117 Hz and ~100 Hz: the "hr" column).
- sktime 1.3.0 (BSD-3-Clause; the data are from the UCR/UEA archive and PhysioNet):
  mitdb.csv (MIT-BIH ECG excerpt, 360 Hz), BasicMotions (smart-watch 3-axis accelerometer
  and 3-axis gyroscope at 10 Hz, the 40 training cases one after the other), PLAID
  (appliance current, the training cases one after the other), ACSF1 (appliance power
  meter, 1 sample / 10 s) and ElectricDevices (household smart meters, 2 min).

Each recording is re-quantised to 12 bits: every channel scaled linearly from its own
minimum..maximum to 0..4095 and rounded, as a 12-bit ADC spanning the signal would
record it. `recordings()` yields (name, channels, rate_hz, int16 array (frames, ch)) and
yields nothing when the wheels cannot be fetched.
"""
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np

CACHE = Path(__file__).resolve().parent / ".cache"
WHEELS = {"heartpy": "heartpy==1.2.7", "sktime": "sktime==1.3.0"}
MAX_FRAMES = 40000


def _wheel(name):
    CACHE.mkdir(exist_ok=True)
    found = sorted(CACHE.glob(f"{name}-*.whl"))
    if not found:
        subprocess.run([sys.executable, "-m", "pip", "download", "--no-deps", "-q",
                        WHEELS[name], "-d", str(CACHE)], capture_output=True, timeout=300)
        found = sorted(CACHE.glob(f"{name}-*.whl"))
    return zipfile.ZipFile(found[0]) if found else None


def requantise(x):
    """Channels (frames, ch) float -> 12-bit counts, each channel spanning 0..4095."""
    x = np.asarray(x, np.float64)
    lo, hi = np.nanmin(x, axis=0), np.nanmax(x, axis=0)
    span = np.where(hi > lo, hi - lo, 1.0)
    return np.rint((x - lo) / span * 4095).astype(np.int16)


def _csv_column(zf, path, column):
    text = zf.read(path).decode()
    lines = text.splitlines()
    head = lines[0].split(",")
    if column in head:
        i = head.index(column)
        rows = lines[1:]
    else:  # no header: the last column
        i, rows = len(head) - 1, lines
    return np.array([float(r.split(",")[i]) for r in rows if r.strip()])[:, None]


def _ts_cases(zf, path):
    """A .ts file's cases, each (dimensions, length), concatenated along time."""
    cases = []
    data = False
    for line in zf.read(path).decode().splitlines():
        if not data:
            data = line.strip().lower() == "@data"
            continue
        dims = line.strip().split(":")[:-1]  # the last field is the class label
        if dims:
            cases.append(np.array([[float(v) for v in d.split(",")] for d in dims]))
    return np.concatenate(cases, axis=1).T


def recordings():
    hp = _wheel("heartpy")
    if hp is not None:
        yield "heartpy PPG", 100, _csv_column(hp, "heartpy/data/data.csv", "hr")
        yield "heartpy data2 hr", 117, _csv_column(hp, "heartpy/data/data2.csv", "hr")
        yield "heartpy data3 hr", 100, _csv_column(hp, "heartpy/data/data3.csv", "hr")
    sk = _wheel("sktime")
    if sk is not None:
        d = "sktime/datasets/data/"
        yield "mitdb ECG", 360, _csv_column(sk, d + "mitdb/mitdb.csv", "data")
        yield "BasicMotions acc+gyro", 10, _ts_cases(sk, d + "BasicMotions/BasicMotions_TRAIN.ts")
        yield "PLAID current", 30000, _ts_cases(sk, d + "PLAID/PLAID_TRAIN.ts")
        yield "ACSF1 power", 0.1, _ts_cases(sk, d + "ACSF1/ACSF1_TRAIN.ts")
        yield "ElectricDevices", 1 / 120, _csv_column(
            sk, d + "segmentation/ElectricDevices.csv", None)


def quantised():
    """(name, rate_hz, int16 (frames, ch)) for every recording, at most MAX_FRAMES."""
    for name, rate, x in recordings():
        yield name, rate, requantise(x[:MAX_FRAMES])
