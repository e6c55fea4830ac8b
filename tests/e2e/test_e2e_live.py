"""LIVE end to end: the real firmware behind the paced 9600-baud line (ledlsim).

- recording with LIVE on loses no frame: the downloaded flight equals the counts the
  simulator fed the ADC through the documented filter (tests/e2e/reference.py), and
  every LIVE frame taken while recording is the recorded frame;
- `ledl preflight` says GO for a healthy simulated logger and NO-GO, naming the channel
  and the check, for each injected sensor fault (the checks over many seeds and noise
  levels are tests/host/test_host_live_checks.py, on arrays);
- `ledl monitor` in a pseudo-terminal shows every channel with its units and quits on q.
"""
import os
import pty
import re
import select
import signal
import struct
import sys
import time

import h5py
import numpy as np
import pytest
from click.testing import CliRunner

from ledl import formats as f
from ledl.cli import cli
from ledl.link.port import Link
from ledl.live.stream import open_stream
from ledlsim.ground import CHANNEL_NAMES, GroundSource
from ledlsim.sensorfaults import FaultySource, parse
from ledlsim.server import SimLogger
from faulthelpers import wait_until
from reference import reference_samples

SPEED = 4
START = 1765600000.0


class Recording:
    """A signal source that keeps every tick it hands out (the truth of a served run)."""

    def __init__(self, source):
        self.source = source
        self.n_channels, self.tick_hz = source.n_channels, source.tick_hz
        self.ticks = []

    def next_ticks(self, n):
        out = self.source.next_ticks(n)
        self.ticks.append(out.copy())
        return out

    def all(self):
        return np.concatenate(self.ticks)


def _wait(cond, timeout, what):
    # a LIVE snapshot copies the whole buffer: poll it at 20 Hz, not 500
    wait_until(cond, timeout, what, every=0.05)


def test_recording_with_live_on_loses_no_frame(tmp_path):
    src = Recording(GroundSource(seed=3, crew=True))
    with SimLogger(speed=SPEED, source=src, start_time=START) as sim:
        link = Link.open(sim.port)
        stream, _ident, _cfg = open_stream(link, rate=20)
        try:
            _wait(lambda: len(stream.buffer.snapshot()) > 20, 30, "idle frames")
            t_start = time.monotonic()
            flight = f.StartOk.parse(stream.call(f.Cmd.START).payload).flight
            _wait(lambda: stream.buffer.snapshot().since(t_start).recording.sum() >= 400, 60,
                  "400 frames while recording")
            ok = f.StopOk.parse(stream.call(f.Cmd.STOP).payload)
            assert ok.flight == flight and ok.frames >= 400
            _wait(lambda: not stream.buffer.snapshot(last=1).recording[-1], 10,
                  "idle frames again")
            snap = stream.buffer.snapshot()
        finally:
            stream.close()
            link.close()
        r = CliRunner().invoke(cli, ["download", "--no-report",
                                     "--port", sim.port, "--out", str(tmp_path)])
        assert r.exit_code == 0, r.output
    counts = src.all()
    h5 = next(tmp_path.glob(f"*/flight-{flight:03d}.h5"))
    with h5py.File(h5) as h:
        got = np.stack([h[name][:] for name in CHANNEL_NAMES], axis=1)
        assert "gap_start_frame" not in h or len(h["gap_start_frame"]) == 0
    assert len(got) == ok.frames
    # frame 0 is the first sample the flight read: find it among the ticks handed out
    starts = np.flatnonzero((counts == got[0]).all(axis=1))
    matches = [s for s in starts if len(counts) >= s + 10 * (len(got) - 1) + 1 and
               np.array_equal(reference_samples(counts[s:s + 10 * len(got)])[:len(got)], got)]
    assert matches, "the downloaded flight is not the filtered ADC input"
    # LIVE sent the very frames that were recorded
    rec = snap.recording & (snap.epoch == snap.epoch[snap.recording][0])
    idx = snap.index[rec]
    assert len(idx) > 300
    assert np.array_equal(snap.values[rec], got[idx])
    assert (snap.gaps[rec] == snap.gaps[rec][0]).all()  # the sampler dropped nothing


def _preflight(tmp_path, source, *extra, battery_mv=None):
    fw = ("--battery-mv", str(battery_mv)) if battery_mv else ()
    with SimLogger(speed=SPEED, source=source, extra_args=fw) as sim:
        out = tmp_path / "pf.json"
        # the guided checks end when the crew's movement is seen (a 27 s cycle at x4,
        # under 7 s real); the timeout is real time, and a loaded machine feeds the
        # simulated crew slower than x4 (an aileron not seen in 30 s under a CPU hog)
        r = CliRunner().invoke(cli, ["preflight", "--port", sim.port, "--json", str(out),
                                     "--control-timeout", "120", *extra])
    return r, out


def test_preflight_says_go_for_a_healthy_logger(tmp_path):
    # other seeds and noise levels: tests/host/test_host_live_checks.py, over arrays
    r, out = _preflight(tmp_path, GroundSource(seed=0, crew=True))
    assert r.exit_code == 0, r.output
    assert r.output.rstrip().splitlines()[-1] == "GO"
    record = __import__("json").loads(out.read_text())
    assert record["verdict"] == "GO" and record["id"].startswith("PF-")
    assert out.with_suffix(".txt").read_text().rstrip().endswith("verdict: GO")
    names = {i["name"] for i in record["items"] if i["kind"] == "channel"}
    assert names == set(CHANNEL_NAMES)
    assert {i["name"] for i in record["items"] if i["kind"] == "control"} == \
        {"rudder", "elevator", "aileron"}


def _failing(output):
    """{channel: its NO-GO lines} after the verdict."""
    lines = output.splitlines()
    out = {}
    for line in lines[lines.index("NO-GO") + 1:]:
        out.setdefault(line.split(":")[0], []).append(line)
    return out


# Rest-window faults, one logger each (the guided control checks skipped: they are
# what the next test is for); a stuck control that never moves is the crew-less test's.
REST_FAULTS = [("gyro1:stuck", "flat_line"), ("accel1:floating", "noise"),
               ("tail_up:saturated", "saturated"), ("rwing:noisy", "noise"),
               ("vref:drift", "drift"), ("vref:stuck", "flat_line")]


@pytest.mark.parametrize("fault,check", REST_FAULTS)
def test_preflight_catches_each_sensor_fault(tmp_path, fault, check):
    channel = fault.split(":")[0]
    src = FaultySource(GroundSource(seed=4, crew=True), [parse(fault, CHANNEL_NAMES)], seed=4)
    r, _out = _preflight(tmp_path, src, "--skip-controls")
    assert r.exit_code == 9, r.output
    failing = _failing(r.output)
    assert any(f"{check}:" in line for line in failing.get(channel, ())), r.output
    assert set(failing) == {channel}, r.output  # only the faulty channel fails


def test_preflight_catches_faults_on_the_controls_in_one_run(tmp_path):
    # two faulty controls on one logger, with the crew moving all three: the reversed
    # rudder fails its guided check, the drifting elevator its rest check, nothing else
    faults = [parse(t, CHANNEL_NAMES) for t in ("rudder:reversed", "elevator:drift")]
    src = FaultySource(GroundSource(seed=4, crew=True), faults, seed=4)
    r, _out = _preflight(tmp_path, src)
    assert r.exit_code == 9, r.output
    failing = _failing(r.output)
    assert set(failing) == {"rudder", "elevator"}, r.output
    assert any(line.startswith("rudder: sign:") for line in failing["rudder"]), r.output
    assert any("drift:" in line for line in failing["elevator"]), r.output


def test_preflight_without_the_crew_fails_the_controls_by_name(tmp_path):
    r, _out = _preflight(tmp_path, GroundSource(seed=5, crew=False), "--control-timeout", "3")
    assert r.exit_code == 9, r.output
    failing = _failing(r.output)
    for control in ("rudder", "elevator", "aileron"):
        assert any(line.startswith(f"{control}: moves:") for line in failing.get(control, ())), \
            r.output
    # and GO with --skip-controls: test_preflight_reads_the_battery[3950-0]


def _screen_text(data):
    text = data.decode("utf-8", "replace")
    return re.sub(r"\x1b\[[0-9;?]*[A-Za-z]|\x1b[()][A-Z0-9]|\x1b[=>78]", "", text)


def test_monitor_shows_every_channel_with_units_in_80x24(tmp_path):
    import fcntl
    import termios

    with SimLogger(speed=1, source=GroundSource(seed=6, crew=True)) as sim:
        pid, fd = pty.fork()
        if pid == 0:  # the child: ledl monitor on the pty
            ledl = os.path.join(os.path.dirname(sys.executable), "ledl")
            os.execv(ledl, [ledl, "monitor", "--port", sim.port])
        fcntl.ioctl(fd, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 80, 0, 0))
        os.kill(pid, signal.SIGWINCH)
        seen = b""
        deadline = time.monotonic() + 30
        want = list(CHANNEL_NAMES) + ["count", "min free", "q quit"]
        try:
            while time.monotonic() < deadline:
                if select.select([fd], [], [], 0.2)[0]:
                    try:
                        seen += os.read(fd, 65536)
                    except OSError:
                        break
                text = _screen_text(seen[-20000:])
                if all(w in text for w in want) and re.search(r"\d+\.\d fr/s", text):
                    break
            text = _screen_text(seen[-20000:])
            missing = [w for w in want if w not in text]
            assert not missing, (missing, text[-3000:])
            rows = [line for line in text.splitlines() if line.split()[:1] and
                    line.split()[0] in CHANNEL_NAMES and "count" in line]
            assert {r.split()[0] for r in rows} == set(CHANNEL_NAMES)
            os.write(fd, b"q")
            deadline = time.monotonic() + 10
            status = None
            while time.monotonic() < deadline:
                done, status = os.waitpid(pid, os.WNOHANG)
                if done:
                    break
                if select.select([fd], [], [], 0.1)[0]:
                    try:
                        os.read(fd, 65536)
                    except OSError:
                        pass
            assert done and os.waitstatus_to_exitcode(status) == 0
        finally:
            try:
                os.kill(pid, signal.SIGKILL)
                os.waitpid(pid, 0)
            except (ProcessLookupError, ChildProcessError):
                pass
            os.close(fd)


@pytest.mark.parametrize("mv,code", [(3300, 9), (3950, 0)])
def test_preflight_reads_the_battery(tmp_path, mv, code):
    r, out = _preflight(tmp_path, GroundSource(seed=7, crew=False), "--skip-controls",
                        battery_mv=mv)
    assert r.exit_code == code, r.output
    record = __import__("json").loads(out.read_text())
    (bat,) = [i for i in record["items"] if i["name"] == "battery"]
    assert bat["flag"] == ("FAIL" if code else "GOOD")
    assert bat["results"][0]["value"] == mv
    if code:
        assert "battery: battery: 3.30 V" in r.output
