"""What a person at the terminal sees (issue 25): `ledl info FLIGHT.h5` describes the
flight (it refused before), numpy and matplotlib warnings stay off the terminal, a bug
is one line, and `ledl monitor` on a flying aircraft judges it by in-flight checks
(the at-rest noise check called most channels FAIL)."""
import io
import logging
import warnings

import h5py
import numpy as np
from rich.console import Console

from safetyfiles import LOGGER_ID, converted, run
from ledl.errors import Exit
from ledl.live import monitor, units
from ledl.live.stream import FrameBuffer


def test_info_describes_a_flight_file(tmp_path):
    dump, flights = converted(tmp_path / str(LOGGER_ID))
    with h5py.File(flights[0], "a") as h5:
        h5.create_group("estimate").create_group("lag")
    r = run("info", flights[0])
    assert r.exit_code == 0, r.output
    assert f"logger {LOGGER_ID}, flight 1" in r.output and "400 frames at 20 Hz" in r.output
    rudder = next(ln.split() for ln in r.output.splitlines() if ln.split()[:1] == ["rudder"])
    assert rudder[1] == "degree"
    assert "3 of 16 channels in engineering units" in r.output
    assert "added by other commands: estimate/lag" in r.output


def test_warnings_stay_off_the_terminal(tmp_path, monkeypatch, caplog):
    from ledl.store import info

    dump, flights = converted(tmp_path / str(LOGGER_ID))
    real = info.flight_text

    def noisy(fl):
        np.nanmean(np.full(3, np.nan))  # RuntimeWarning: Mean of empty slice
        warnings.warn("a matplotlib-style UserWarning", stacklevel=2)
        logging.getLogger("matplotlib.font_manager").warning("findfont: no such font")
        return real(fl)

    monkeypatch.setattr(info, "flight_text", noisy)
    monkeypatch.delenv("PYTHONWARNINGS", raising=False)
    with warnings.catch_warnings(record=True) as shown:  # what would reach stderr
        warnings.simplefilter("always")
        r = run("info", flights[0])
    assert r.exit_code == 0 and not shown, [str(w.message) for w in shown]
    assert not [rec for rec in caplog.records if rec.name.startswith("matplotlib")]


def test_a_bug_is_one_line_with_the_way_to_its_traceback(tmp_path, monkeypatch):
    from ledl.store import info

    dump, flights = converted(tmp_path / str(LOGGER_ID))
    monkeypatch.setattr(info, "flight_text", lambda fl: 1 / 0)
    r = run("info", flights[0])
    assert r.exit_code == Exit.ERROR and isinstance(r.exception, SystemExit)
    assert r.output.count("\n") == 1 and "Traceback" not in r.output
    assert "internal error: ZeroDivisionError" in r.output and "LEDL_DEBUG=1" in r.output


NAMES = ["rudder", "gyro1", "accel2", "vref"]


def _flying(n=200):
    """Frames of an aircraft in turbulent air: every sensor moving, tens of counts."""
    rng = np.random.default_rng(3)
    buf = FrameBuffer(len(NAMES))
    walk = np.cumsum(rng.normal(0, 12, (n, 3)), axis=0)
    for k in range(n):
        v = [2048 + walk[k, 0], 2048 + walk[k, 1] + rng.normal(0, 15), 2900 + walk[k, 2],
             3103]
        buf.add(k & 0xFFFF, False, 0, np.rint(v).astype(np.int16), 100.0 + k / 20)
    return buf


def _rows(view, mode):
    console = Console(file=io.StringIO(), width=80, height=24, force_terminal=False)
    console.print(view.render(_flying().snapshot(), "", "", 80, mode))
    text = console.file.getvalue()
    return text, {ln.split()[0]: ln.split()[-1] for ln in text.splitlines()
                  if ln.split()[:1] and ln.split()[0] in NAMES}


def test_monitor_in_flight_judges_by_in_flight_checks():
    view = monitor.View(NAMES, units.Counts(NAMES))
    text, rest = _rows(view, monitor.REST)
    assert "rest checks" in text and sum(v == "FAIL" for v in rest.values()) >= 2
    text, flight = _rows(view, monitor.FLIGHT)
    assert "in flight (saturation, flat)" in text
    assert all(v == "ok" for v in flight.values()), flight
