"""The simulator with the real firmware (firmware/main_unix.py on the unix port).

Packets are built here from docs/PROTOCOL.md with struct and zlib, so that these tests
depend on the firmware and the simulator only, not on the host tools."""

import signal
import struct
import subprocess
import sys
import time
import zlib

import pytest
import serial

from ledlsim.logger_proc import FIRMWARE_MAIN
from ledlsim.server import SimLogger
from simhelpers import wait_for

pytestmark = pytest.mark.skipif(not FIRMWARE_MAIN.exists(), reason="no firmware/main_unix.py")

MEMORY_SIZE = 512 * 1024


def command(port, ptype, payload=b"", seq=1, timeout=5.0):
    """Send one command; return (type, payload) of the reply (bounded wait)."""
    body = struct.pack("<BBH", ptype, seq, len(payload)) + payload
    port.write(b"\xeb\x90" + body + struct.pack("<I", zlib.crc32(body)))
    deadline = time.monotonic() + timeout
    buf = b""
    while time.monotonic() < deadline:
        buf += port.read(max(1, port.in_waiting))
        i = buf.find(b"\xeb\x90")
        if i >= 0 and len(buf) >= i + 6:
            rtype, rseq, n = struct.unpack_from("<BBH", buf, i + 2)
            if len(buf) >= i + 10 + n:
                body = buf[i + 2:i + 6 + n]
                assert struct.unpack_from("<I", buf, i + 6 + n)[0] == zlib.crc32(body)
                assert rseq == seq
                return rtype, body[4:]
    raise AssertionError("no reply within the timeout")


def flights(port):
    rtype, payload = command(port, 0x03)
    assert rtype == 0x83
    count, = struct.unpack_from("<H", payload)
    return [struct.unpack_from("<HBBIIHHI", payload, 2 + 20 * i) for i in range(count)]


def test_recorded_flight_is_listed_and_survives_a_power_cycle(tmp_path):
    memory = tmp_path / "memory.bin"
    with SimLogger(flights=[5, 3], memory=memory, speed=20, start_time=1765600000) as sim:
        with serial.serial_for_url(sim.port, baudrate=9600, timeout=0.05) as port:
            assert command(port, 0x0F, b"ping") == (0x8F, b"ping")
            before = flights(port)
            assert [f[-1] for f in before] == [100, 60]  # 5 s and 3 s at 20 Hz
            assert all(f[1] & 0b10 for f in before)  # both ended cleanly
            sim.power_cycle()
            assert command(port, 0x0F, b"again", seq=2) == (0x8F, b"again")
            assert flights(port) == before
        stats = sim.line.stats()
    assert stats["bytes_to_host"] > 2 * 20 and stats["bytes_to_logger"] > 2 * 14
    assert memory.stat().st_size == MEMORY_SIZE


def test_line_paces_the_firmware_replies(tmp_path):
    """A 64-byte PING and its PONG: 148 bytes on the wire, 154 ms at 9600 baud, never
    less (an unpaced line answers in a millisecond). How much more is the logger's
    turnaround and the machine's load: bench/bench_line.py measures it."""
    with SimLogger(speed=1.0) as sim:
        with serial.serial_for_url(sim.port, baudrate=9600, timeout=0.01) as port:
            command(port, 0x0F, b"warm-up")
            # the line counts a byte just after the host may have read it
            wait_for(lambda: sim.line.stats()["bytes_to_host"] >= 10 + 7)
            before = sim.line.stats()
            t0 = time.monotonic()
            assert command(port, 0x0F, bytes(64), seq=2) == (0x8F, bytes(64))
            dt = time.monotonic() - t0
            wait_for(lambda: sim.line.stats()["bytes_to_host"] - before["bytes_to_host"] >= 74)
            after = sim.line.stats()
    assert dt > 148 * 10 / 9600 * 0.999
    # the PONG's 74 bytes took their wire time on the line's own clock
    assert after["bytes_to_host"] - before["bytes_to_host"] == 74
    assert after["last_to_host"] - after["last_to_logger"] >= 74 * 10 / 9600 * 0.999


def test_server_with_firmware_exits_zero_on_sigterm(tmp_path):
    memory = tmp_path / "memory.bin"
    proc = subprocess.Popen(
        [sys.executable, "-m", "ledlsim.server", "--flight", "2", "--memory", str(memory),
         "--speed", "10", "--logger-id", "1234"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        port_path = proc.stdout.readline().strip()
        with serial.serial_for_url(port_path, baudrate=9600, timeout=0.05) as port:
            rtype, identity = command(port, 0x01)
            assert rtype == 0x81
            assert struct.unpack_from("<I", identity)[0] == 1234
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=20)
    finally:
        proc.kill()
    assert proc.returncode == 0, err
    assert memory.stat().st_size == MEMORY_SIZE


def test_flight_model_scenario_with_truth(tmp_path):
    from ledlsim import signals

    if "rudder-doublet" not in signals.scenario_names():
        pytest.skip("no flight model yet")
    truth = tmp_path / "truth.h5"
    with SimLogger(flights=[5], speed=20, scenario="rudder-doublet", seed=3, truth=truth) as sim:
        with serial.serial_for_url(sim.port, baudrate=9600, timeout=0.05) as port:
            assert [f[-1] for f in flights(port)] == [100]
        fed = sim.logger.feeder.ticks_written
    assert truth.stat().st_size > 0 and fed >= 1000


def test_truth_needs_a_scenario_that_writes_one(tmp_path):
    with pytest.raises(ValueError, match="truth"):
        SimLogger(truth=tmp_path / "t.h5")
