"""Calibration files are read strictly (issue 25): a misspelt channel, two entries of
one channel with one date, an empty file were accepted without a word before, and
flights were written in counts or with the wrong entry. Now one line, refused, and
nothing converted; and no damaged calibration text is half-applied."""
import os

from hypothesis import HealthCheck, given, settings, strategies as st
import h5py
import pytest

from safetyfiles import CALIBRATION, LOGGER_ID, NAMES, START, one_line, run, write_dump
from ledl.analysis.calibration import convert as calconv, file as calfile
from ledl.errors import CalibrationError, Exit

DUPLICATE = CALIBRATION + """
[[channels.rudder]]
date = 2025-01-01
units = "degree"
coefficients = [-29.0, 0.0146]
"""
BROKEN = {
    "misspelt channel": (CALIBRATION.replace("channels.rudder", "channels.ruder"),
                         "misspelt 'rudder'?"),
    "duplicate entry": (DUPLICATE, "has the date of channels.rudder[0]"),
    "empty file": ("", "no calibration in it"),
    "comments only": ("# nothing yet\n\n", "no calibration in it"),
}


@pytest.mark.parametrize("case", sorted(BROKEN))
def test_a_broken_calibration_file_is_refused_and_nothing_converted(tmp_path, case):
    text, why = BROKEN[case]
    dump = write_dump(tmp_path / f"logger-{LOGGER_ID}.dump")
    (tmp_path / "calibration.toml").write_text(text)
    line = one_line(run("convert", dump), {Exit.ERROR})
    assert why in line and "calibration.toml" in line
    assert not list(tmp_path.glob("flight-*.h5"))


def test_a_fifo_is_no_calibration_file(tmp_path):
    dump = write_dump(tmp_path / f"logger-{LOGGER_ID}.dump")
    os.mkfifo(tmp_path / "cal.toml")
    line = one_line(run("convert", dump, "--calibration", tmp_path / "cal.toml"),
                    {Exit.USAGE})
    assert "FIFO" in line


def _mutations():
    lines = CALIBRATION.splitlines()
    pos = st.integers(0, len(lines) - 1)
    return st.one_of(
        st.tuples(st.just("drop"), pos),
        st.tuples(st.just("repeat"), pos),
        st.tuples(st.just("cut"), st.integers(0, len(CALIBRATION))),
        st.tuples(st.just("char"), st.integers(0, len(CALIBRATION) - 1),
                  st.sampled_from(list("=[]\"#0.-x\n ,"))),
        st.tuples(st.just("rename"), st.sampled_from(("rudder", "beta", "gyro1")),
                  st.text("abcdefghijklmnopqrstuvwxyz_", min_size=1, max_size=8)))


def mutate(m):
    lines = CALIBRATION.splitlines(keepends=True)
    kind = m[0]
    if kind == "drop":
        return "".join(lines[:m[1]] + lines[m[1] + 1:])
    if kind == "repeat":
        return "".join(lines[:m[1] + 1] + lines[m[1]:])
    if kind == "cut":
        return CALIBRATION[:m[1]]
    if kind == "char":
        return CALIBRATION[:m[1]] + m[2] + CALIBRATION[m[1] + 1:]
    return CALIBRATION.replace(f"channels.{m[1]}]", f"channels.{m[2]}]")


@settings(max_examples=150, deadline=None, derandomize=True)
@given(m=_mutations())
def test_a_damaged_calibration_text_is_refused_or_applied_whole(m):
    text = mutate(m)
    try:
        cal = calfile.parse(text, "cal.toml")
        if not cal.entries:
            raise CalibrationError("empty")  # what read() says of it
        calfile.check_channels(cal, list(NAMES), "cal.toml", 1)
    except CalibrationError as exc:
        assert "\n" not in str(exc)
        return
    applied = calconv.for_flight(cal, START, "cal.toml", list(NAMES))
    assert set(applied.channels) == set(cal.entries)  # no entry silently left out
    for name, entries in cal.entries.items():
        assert len({e.date for e in entries}) == len(entries)


@settings(max_examples=6, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(m=_mutations())
def test_convert_with_a_damaged_calibration_is_one_line_or_calibrated(tmp_path_factory, m):
    folder = tmp_path_factory.mktemp("cal")
    dump = write_dump(folder / f"logger-{LOGGER_ID}.dump")
    (folder / "calibration.toml").write_text(mutate(m))
    r = run("convert", dump)
    if r.exit_code:
        one_line(r, {Exit.ERROR})
        assert not list(folder.glob("flight-*.h5"))
        return
    cal = calfile.read(folder / "calibration.toml")
    with h5py.File(folder / "flight-001.h5", "r") as h5:
        for name in cal.entries:
            assert h5[name].attrs["units"] != "count", name
