"""The monitor's screen as a pure function of frames (ledl.live.monitor.View): every
channel with its units, min/max since start, sparkline, health; engineering units
through the units adapter when a calibration covers a channel."""
import io
from types import SimpleNamespace

import numpy as np
from rich.console import Console

from ledl.live import monitor, units
from ledl.live.stream import FrameBuffer

NAMES = ["rudder", "gyro1", "vref", "spare"]


def _buffer(n=200, stuck=None):
    rng = np.random.default_rng(1)
    buf = FrameBuffer(len(NAMES))
    for k in range(n):
        v = [2048 + 900 * np.sin(k / 20), 2048 + rng.normal(0, 1), 3103, 12 + rng.normal(0, 1)]
        if stuck is not None:
            v[stuck] = 2000
        buf.add(k & 0xFFFF, False, 0, np.rint(v).astype(np.int16), 100.0 + k / 20)
    return buf


def _text(renderable):
    console = Console(file=io.StringIO(), width=80, height=24, force_terminal=False)
    console.print(renderable)
    return console.file.getvalue()


def test_every_channel_with_units_min_max_and_health_in_80_columns():
    view = monitor.View(NAMES, units.Counts(NAMES))
    text = _text(view.render(_buffer().snapshot(), "idle | 26 min free", "hello", 80))
    lines = text.splitlines()
    assert all(len(line) <= 80 for line in lines)
    rows = {line.split()[0]: line.split() for line in lines if line.split()[:1] and
            line.split()[0] in NAMES}
    assert set(rows) == set(NAMES)
    assert all(r[2] == "count" for r in rows.values())
    assert int(rows["rudder"][3]) < 1200 and int(rows["rudder"][4]) > 2900  # min, max
    assert rows["rudder"][-1] == "ok"
    assert "idle | 26 min free" in text and "q quit" in text
    assert len(lines) <= 24


def test_a_stuck_channel_shows_fail():
    view = monitor.View(NAMES, units.Counts(NAMES))
    text = _text(view.render(_buffer(stuck=1).snapshot(), "", "", 80))
    row = next(line for line in text.splitlines() if line.startswith("gyro1"))
    assert row.split()[-1] == "FAIL"


def test_engineering_units_where_a_calibration_covers_the_channel():
    entry = SimpleNamespace(units="degree", ratiometric=False)
    fake = SimpleNamespace(channels={"rudder": SimpleNamespace(entry=entry)},
                           needs_reference=lambda name: False,
                           convert=lambda name, counts, vref: (np.asarray(counts) - 2048) / 30)
    conv = units.Calibrated(NAMES, fake, "calibration.toml")
    view = monitor.View(NAMES, conv)
    text = _text(view.render(_buffer().snapshot(), "", "", 80))
    rows = {line.split()[0]: line.split() for line in text.splitlines() if line.split()[:1]
            and line.split()[0] in NAMES}
    assert rows["rudder"][2] == "degree" and rows["gyro1"][2] == "count"
    assert -31 < float(rows["rudder"][3]) < -29 and 29 < float(rows["rudder"][4]) < 31


def test_units_without_a_calibration_file_are_counts(tmp_path):
    conv = units.load(tmp_path, 1, NAMES)
    assert isinstance(conv, units.Counts) and set(conv.units.values()) == {"count"}
    assert units.load(None, 1, NAMES).units["rudder"] == "count"


def test_sparkline_and_status_line():
    assert monitor.sparkline([0, 1, 2, 3, 4, 5, 6, 7], 8) == "▁▂▃▄▅▆▇█"
    assert monitor.sparkline([5, 5, 5], 4) == " ▁▁▁"
    assert monitor.sparkline([], 3) == "   "
    status = SimpleNamespace(recording=True, flight=3, pages_free=100, clock_set=True,
                             clock_ms=1765600000000)
    line = monitor.status_line(status, 3900, [], {"encoding": "plain"}, 16, 19.9, 2)
    assert line.startswith("REC flight 3 | 5 min free | bat 3.90 V | ")
    assert "19.9 fr/s, lost 2" in line
    assert "clock NOT SET" in monitor.status_line(
        SimpleNamespace(recording=False, flight=0, pages_free=255, clock_set=False,
                        clock_ms=0), 0, [], {}, 16, 0, 0)


def test_frame_buffer_unwraps_and_starts_an_epoch_when_the_counter_restarts():
    buf = FrameBuffer(1)
    v = np.zeros(1, np.int16)
    t = 0.0
    for frame in [65534, 65535, 0, 1, 3]:  # wraps; one frame lost
        t += 0.05
        buf.add(frame, False, 0, v, t)
    for frame in [0, 1, 2]:  # the stream timed out and was started again
        t += 0.05
        buf.add(frame, False, 0, v, t)
    buf.add(0, True, 2, v, t + 0.05)  # START: frames of the flight
    snap = buf.snapshot()
    assert list(snap.index) == [65534, 65535, 65536, 65537, 65539, 0, 1, 2, 0]
    assert list(snap.epoch) == [0, 0, 0, 0, 0, 1, 1, 1, 2]
    assert buf.lost == 1 and snap.gaps[-1] == 2


def test_units_from_the_logger_folders_calibration_file(tmp_path):
    folder = tmp_path / "1279590401"
    folder.mkdir()
    (folder / "calibration.toml").write_text('''logger_id = 1279590401
reference_channel = "vref"

[[channels.rudder]]
date = 2026-12-15T09:12:00Z
units = "degree"
conversion = "linear"
coefficients = [-68.27, 0.0333]
valid_range = [-30.0, 30.0]
''')
    conv = units.load(folder, 1279590401, NAMES)
    assert conv.units == {"rudder": "degree", "gyro1": "count", "vref": "count",
                          "spare": "count"}
    got = conv.convert("rudder", np.array([2048.0, 2948.0]))
    assert np.allclose(got, [-68.27 + 0.0333 * 2048, -68.27 + 0.0333 * 2948])
    from ledl.errors import LedlError
    with __import__("pytest").raises(LedlError):
        units.load(folder, 42, NAMES)  # another logger's file
