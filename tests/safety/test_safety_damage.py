"""Damaged flight files and bad arguments, for every command that reads files (issue
25), the way tests/e2e/test_e2e_damage.py does it for dumps: hypothesis draws a damage
(NaN or backwards time, no frames, a string or 2-D channel, a channel without units,
odd rate, marks, gaps and manoeuvre tables, a garbled header, truncation, flipped
bytes, an empty file, no time at all) and a command; every run ends in a documented
exit status with at most one error line, never a traceback, a hang or 'internal
error', and never changes its input."""
import os
import shutil

import h5py
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from safetyfiles import LOGGER_ID, NAMES, clean, converted, digest, one_line, run
from ledl.analysis.flightdata import load_flight
from ledl.errors import BusyError, Exit, FormatError

SETTINGS = dict(deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.function_scoped_fixture,
                                       HealthCheck.too_slow])
_DIMS = ("DIMENSION_LIST", "REFERENCE_LIST", "CLASS", "NAME")


class Base(tuple):
    """(bytes of a converted, calibrated flight file, its dump), shown short."""

    def __repr__(self):
        return f"Base({len(self[0])} bytes, {self[1].name})"


@pytest.fixture(scope="module")
def base(tmp_path_factory):
    dump, flights = converted(tmp_path_factory.mktemp("day") / str(LOGGER_ID))
    return Base((flights[0].read_bytes(), dump))


def _put(h5, name, data):
    if name in h5:
        _replace(h5, name, data)
    else:
        h5[name] = data


def _replace(h5, name, data):
    attrs = {k: v for k, v in h5[name].attrs.items() if k not in _DIMS}
    del h5[name]
    d = h5.create_dataset(name, data=data)
    for k, v in attrs.items():
        d.attrs[k] = v


def _empty(h5):
    n = len(h5["time"])
    for name in [k for k in h5 if getattr(h5[k], "shape", None) == (n,)]:
        _replace(h5, name, np.zeros(0, h5[name].dtype))


def _h5_damage(h5, kind, data):
    n = len(h5["time"])
    channel = data.draw(st.sampled_from(NAMES))
    if kind == "time not finite":
        h5["time"][data.draw(st.integers(0, n - 1))] = data.draw(
            st.sampled_from([np.nan, np.inf, -np.inf]))
    elif kind == "time backwards":
        i = data.draw(st.integers(1, n - 1))
        h5["time"][i] = h5["time"][i - 1] - data.draw(st.floats(0, 5))
    elif kind == "no frames":
        _empty(h5)
    elif kind == "string channel":
        _replace(h5, channel, np.array(["x"] * n, dtype=object).astype(h5py.string_dtype()))
    elif kind == "2-D channel":
        _replace(h5, channel, np.zeros((n, 2)))
    elif kind == "no units":
        for name in data.draw(st.sets(st.sampled_from(NAMES), min_size=1)):
            h5[name].attrs.pop("units", None)
    elif kind == "odd rate":
        h5.attrs["rate_hz"] = data.draw(st.sampled_from([0.0, -20.0, np.nan, np.inf, 1e-9,
                                                         1e9, "fast"]))
    elif kind == "odd marks":
        _put(h5, "mark_time", np.array(data.draw(st.lists(
            st.sampled_from([np.nan, np.inf, -1e9, 1e12, 3.0]), min_size=0, max_size=4)),
            float))
    elif kind == "odd gaps":
        k = data.draw(st.integers(1, 3))
        _put(h5, "gap_frames", np.array(data.draw(st.lists(
            st.integers(-10**6, 10**9), min_size=k, max_size=k))))
        _put(h5, "gap_start_time", np.array(data.draw(st.lists(
            st.sampled_from([np.nan, -5.0, 1.0, 1e12]), min_size=1, max_size=4)), float))
    elif kind == "odd manoeuvres":
        rows = data.draw(st.lists(st.tuples(st.sampled_from([np.nan, -3.0, 2.0, 15.0, 1e9]),
                                            st.sampled_from([np.nan, 1.0, 8.0, 1e9])),
                                  min_size=1, max_size=3))
        _put(h5, "manoeuvre_start_time", np.array([a for a, _b in rows], float))
        _put(h5, "manoeuvre_end_time", np.array([b for _a, b in rows], float))
        _put(h5, "manoeuvre_type", np.arange(len(rows)))  # numbers where names belong
    elif kind == "garbled header":
        h5.attrs["header_json"] = data.draw(st.sampled_from(["{{{", "[]", "null", "7"]))
        h5.attrs["start_time_unix"] = data.draw(st.sampled_from([np.nan, 1e30, -1e30]))
    elif kind == "odd values":
        channel = data.draw(st.sampled_from(["rudder", "beta", "gyro1"]))  # calibrated
        i = data.draw(st.integers(0, n - 1))
        h5[channel][i:i + 50] = data.draw(st.sampled_from([np.nan, np.inf, -1e300]))
        h5[channel].attrs["_FillValue"] = data.draw(st.sampled_from(["x", np.nan, 1e300]))
    elif kind == "no time":
        del h5["time"]


H5_KINDS = ("time not finite", "time backwards", "no frames", "string channel",
            "2-D channel", "no units", "odd rate", "odd marks", "odd gaps", "odd manoeuvres",
            "garbled header", "odd values", "no time")
BYTE_KINDS = ("truncated", "flipped bytes", "empty file")


def damaged(path, blob, kind, data):
    """Write the base flight to `path` with one damage of `kind`."""
    path.write_bytes(blob)
    if kind in H5_KINDS:
        with h5py.File(path, "r+") as h5:
            _h5_damage(h5, kind, data)
        return path
    out = bytearray(blob)
    if kind == "truncated":
        del out[data.draw(st.integers(0, len(out) - 1)):]
    elif kind == "flipped bytes":
        for pos in data.draw(st.lists(st.integers(0, len(out) - 1), min_size=1, max_size=20)):
            out[pos] ^= data.draw(st.integers(1, 255))
    else:
        out = bytearray()
    path.write_bytes(bytes(out))
    return path


@settings(max_examples=60, **SETTINGS)
@given(kind=st.sampled_from(H5_KINDS + BYTE_KINDS), data=st.data())
def test_the_flight_reader_reads_or_refuses_in_one_line(base, tmp_path, kind, data):
    path = damaged(tmp_path / "flight-001.h5", base[0], kind, data)
    try:
        fl = load_flight(path)
    except (FormatError, BusyError) as exc:
        assert "\n" not in str(exc) and str(path) in str(exc)
        return
    assert len(fl.time) and np.all(np.isfinite(fl.time)) and np.all(np.diff(fl.time) > 0)
    assert np.isfinite(fl.rate_hz) and fl.rate_hz > 0
    assert all(v.shape == fl.time.shape and v.dtype == float for v in fl.channels.values())
    assert fl.gaps.ndim == 2 and np.all(np.isfinite(fl.gaps))
    assert np.all(np.isfinite(fl.marks))
    assert all(isinstance(u, str) and u for u in fl.units.values())


COMMANDS = {
    "info": lambda p, o: ["info", p],
    "export": lambda p, o: ["export", p, "--csv", "-o", o / "x.csv"],
    "estimate": lambda p, o: ["estimate", p, "--no-save"],
    "frequency": lambda p, o: ["frequency", p, "--json", o / "f.json"],
    "modes": lambda p, o: ["modes", p, "--window", "0:150", "--json", o / "m.json"],
    "modes --no-spectral-fit": lambda p, o: ["modes", p, "--window", "0:150",
                                             "--no-spectral-fit", "--json", o / "m.json"],
    "calibrate": lambda p, o: ["calibrate", p, "--channel", "rudder", "--points", "-10,0,10",
                               "--units", "deg", "-o", o / "cal.toml"],
}


@settings(max_examples=48, **SETTINGS)
@given(kind=st.sampled_from(H5_KINDS + BYTE_KINDS), command=st.sampled_from(sorted(COMMANDS)),
       data=st.data())
def test_every_command_on_a_damaged_flight_is_one_line(base, tmp_path, kind, command, data):
    path = damaged(tmp_path / "flight-001.h5", base[0], kind, data)
    before = digest(path)
    clean(run(*COMMANDS[command](path, tmp_path), seconds=120))
    assert digest(path) == before


def test_a_folder_report_says_which_flight_it_skipped(base, tmp_path):
    folder = tmp_path / "day"
    folder.mkdir()
    good = folder / "flight-001.h5"
    good.write_bytes(base[0])
    with h5py.File(good, "r+") as h5:  # readable, however odd
        for name in ("rudder", "beta"):
            h5[name].attrs.pop("units", None)
        h5.attrs["start_time_unix"] = np.nan
        h5.attrs["lost_frames"] = "many"
        h5.attrs["header_json"] = "{{{"
    bad = folder / "flight-002.h5"
    bad.write_bytes(base[0])
    with h5py.File(bad, "r+") as h5:
        h5["time"][7] = np.nan
    r = run("report", folder, "--out", tmp_path / "r", seconds=300)
    line = one_line(r, {Exit.DATA_LOST})
    assert "without 1 damaged flight" in line
    assert "warning: flight skipped: " in r.output and "flight-002.h5: time is nan at frame 7" \
        in r.output
    assert (tmp_path / "r" / "flight-001.html").exists()
    assert "Not reported" in (tmp_path / "r" / "index.html").read_text()


def _bad_paths(tmp_path, base):
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    empty = tmp_path / "empty.h5"
    empty.write_bytes(b"")
    flight = tmp_path / "flight-001.h5"
    flight.write_bytes(base[0])
    dump = shutil.copy(base[1], tmp_path / f"logger-{LOGGER_ID}.dump")
    return {"fifo": fifo, "device": "/dev/zero", "folder": tmp_path, "missing":
            tmp_path / "nothing", "empty": empty, "flight": flight, "dump": dump}


FILE_COMMANDS = {
    "convert": lambda p: ["convert", p, "--force"],
    "verify": lambda p: ["verify", p],
    "info": lambda p: ["info", p],
    "export": lambda p: ["export", p, "--csv", "--force"],
    "report": lambda p: ["report", p],
    "estimate": lambda p: ["estimate", p, "--no-save"],
    "calibrate": lambda p: ["calibrate", p, "--channel", "rudder", "--points", "1,2"],
    "codec": lambda p: ["codec", p],
    "convert --calibration": lambda p: ["convert", "DUMP", "--calibration", p],
    "estimate --priors": lambda p: ["estimate", "FLIGHT", "--priors", p, "--no-save"],
    "estimate --json": lambda p: ["estimate", "FLIGHT", "--no-save", "--json", p],
    "export -o": lambda p: ["export", "FLIGHT", "--csv", "-o", p, "--force"],
    "frequency": lambda p: ["frequency", p],
    "modes": lambda p: ["modes", p, "--window", "0:150"],
    "frequency --json": lambda p: ["frequency", "FLIGHT", "--json", p, "--manoeuvre", "1"],
    "modes --plot": lambda p: ["modes", "FLIGHT", "--window", "0:150", "--plot", p],
}
WRITERS = ("estimate --json", "export -o", "frequency --json", "modes --plot")
# what must not be written over, by the kind of path given as an output
PRECIOUS = ("flight", "dump")


@settings(max_examples=52, **SETTINGS)
@given(command=st.sampled_from(sorted(FILE_COMMANDS)),
       which=st.sampled_from(["fifo", "device", "folder", "missing", "empty", "flight",
                              "dump"]))
def test_bad_paths_for_every_command_are_one_line_and_never_hang(base, tmp_path_factory,
                                                                 command, which):
    tmp_path = tmp_path_factory.mktemp("paths")
    paths = _bad_paths(tmp_path, base)
    given_path = paths[which]
    if which == "flight" and command in ("report", "modes"):
        return  # a good flight: the report is drawn (slow); the folder test has one
    args = [paths["dump"] if a == "DUMP" else paths["flight"] if a == "FLIGHT" else a
            for a in FILE_COMMANDS[command](given_path)]
    sums = {k: digest(v) for k, v in paths.items() if k in ("flight", "dump", "empty")}
    r = clean(run(*args, seconds=60))
    if which in PRECIOUS and command in WRITERS:
        assert r.exit_code != 0
    assert {k: digest(paths[k]) for k in sums} == sums or command == "convert" \
        and which == "dump"  # convert's own output beside its dump


BAD_NUMBERS = ["nan", "inf", "-inf", "-1", "0", "1e308", "x", ""]
NUMBER_OPTIONS = {
    "codec --block": lambda v, f: ["codec", "NPY", "--block", v],
    "calibrate --points": lambda v, f: ["calibrate", f, "--channel", "rudder", "--points",
                                        f"{v},0,10", "--units", "deg", "-o", "OUT"],
    "calibrate --tolerance": lambda v, f: ["calibrate", f, "--channel", "rudder", "--points",
                                           "-10,0,10", "--units", "deg", "--tolerance", v,
                                           "-o", "OUT"],
    "calibrate --marks": lambda v, f: ["calibrate", f, "--channel", "rudder", "--points",
                                       "-10,0,10", "--units", "deg", "--marks", f"{v},1,2",
                                       "-o", "OUT"],
}


@settings(max_examples=25, **SETTINGS)
@given(option=st.sampled_from(sorted(NUMBER_OPTIONS)), value=st.sampled_from(BAD_NUMBERS))
def test_bad_numbers_are_one_line(base, tmp_path_factory, option, value):
    tmp_path = tmp_path_factory.mktemp("numbers")
    flight = tmp_path / "flight-001.h5"
    flight.write_bytes(base[0])
    npy = tmp_path / "x.npy"
    np.save(npy, np.zeros((2, 50), np.int16))
    args = [npy if a == "NPY" else tmp_path / "cal.toml" if a == "OUT" else a
            for a in NUMBER_OPTIONS[option](value, flight)]
    clean(run(*args, seconds=120))
