"""`ledl sim` as a process and SimLogger as an API, against a stand-in firmware
(tests/sim/fake_main_unix.py, run by the real MicroPython unix port) that echoes."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import serial

from ledlsim.server import SimLogger, main
from simhelpers import wait_for

FAKE = Path(__file__).with_name("fake_main_unix.py")


def _start_server(*args):
    cmd = [sys.executable, "-m", "ledlsim.server", "--firmware", str(FAKE), *args]
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _echo(port, data, baud=9600, timeout=5):
    with serial.serial_for_url(port, baudrate=baud, timeout=timeout) as s:
        s.reset_input_buffer()
        s.write(data)
        return s.read(len(data))


def _memory_ticks(path):
    m = Path(path).read_bytes()
    return m[0], int.from_bytes(m[8:12], "little")


def test_server_prints_port_serves_and_stops_on_sigterm(tmp_path):
    memory = tmp_path / "memory.bin"
    proc = _start_server("--flight", "1.5", "--memory", str(memory), "--speed", "10")
    try:
        port = proc.stdout.readline().strip()
        assert port.startswith("/dev/pts/")
        assert _echo(port, b"\xeb\x90 ping \r\n\x13\x11") == b"\xeb\x90 ping \r\n\x13\x11"
        proc.send_signal(signal.SIGTERM)
        out, err = proc.communicate(timeout=20)
    finally:
        proc.kill()
    assert proc.returncode == 0, err
    assert out == ""  # nothing but the port on stdout
    assert _memory_ticks(memory) == (1, 300)  # one boot, 1.5 s of 200 Hz ticks recorded


def test_server_sigint_and_link(tmp_path):
    link = tmp_path / "ttyLEDL"
    proc = _start_server("--link", str(link), "--baud", "0")
    try:
        port = proc.stdout.readline().strip()
        assert os.path.realpath(link) == port
        assert _echo(str(link), b"via the link") == b"via the link"
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=20)
    finally:
        proc.kill()
    assert proc.returncode == 0, err
    assert not link.exists()


def test_server_reports_a_firmware_that_fails(tmp_path):
    proc = _start_server("--firmware-arg=--fail")
    out, err = proc.communicate(timeout=20)
    assert proc.returncode == 1 and out == ""
    assert "exit code 2" in err and "asked to fail" in err


def test_server_notices_the_firmware_dying(tmp_path):
    proc = _start_server("--firmware-arg=--die-after-ready")
    out, err = proc.communicate(timeout=20)
    assert proc.returncode == 1 and out.startswith("/dev/pts/")
    assert "exit code 3" in err


def test_scenario_list(capsys):
    assert main(["--scenario", "list"]) == 0
    assert capsys.readouterr().out.splitlines()[:2] == ["synthetic", "synthetic-glide"]


def test_unknown_scenario(capsys):
    assert main(["--scenario", "nope", "--firmware", str(FAKE)]) == 1
    assert "unknown scenario 'nope'" in capsys.readouterr().err


def test_simlogger_api_and_power_cycle(tmp_path):
    memory = tmp_path / "m.bin"
    with SimLogger(flights=[0.5], memory=memory, speed=20, firmware=FAKE) as sim:
        assert _echo(sim.port, b"before") == b"before"
        # the line counts a byte just after the host may have read it
        wait_for(lambda: sim.line.stats()["bytes_to_host"] >= 6)
        stats = sim.line.stats()
        assert stats["bytes_to_logger"] == 6 and stats["bytes_to_host"] == 6
        assert stats["sim_elapsed"] > 0
        sim.power_cycle()
        assert sim.logger.boots == 2
        assert "--flight" not in sim.logger.command(first_boot=False)
        assert _echo(sim.port, b"after") == b"after"
        assert sim.memory_path == memory
    assert _memory_ticks(memory) == (2, 0)  # booted twice; the second boot recorded nothing
    assert sim.returncode in (0, -signal.SIGTERM)


def test_simlogger_default_memory_is_temporary():
    with SimLogger(baud=0, firmware=FAKE) as sim:
        path = sim.memory_path
        assert path.exists()
    assert not path.exists()


def test_missing_firmware_is_reported(tmp_path):
    with pytest.raises(FileNotFoundError):
        SimLogger(firmware=tmp_path / "nothing.py").start()


def test_fault_options_reach_the_line(tmp_path):
    from ledlsim.server import build_parser, faults_from_args
    from ledlsim.line import BitErrors, DropBytes, Silence

    args = build_parser().parse_args(["--ber", "1e-4", "--drop-to-host", "0.01",
                                      "--silence", "2.5:300"])
    to_host = faults_from_args(args, "to_host")
    to_logger = faults_from_args(args, "to_logger")
    assert [type(f) for f in to_host] == [BitErrors, DropBytes, Silence]
    assert [type(f) for f in to_logger] == [BitErrors, Silence]
    assert to_host[-1].windows == [(2.5, 0.3)]
    with SimLogger(baud=0, firmware=FAKE, faults_to_host=[BitErrors(0.05, seed=1)]) as sim:
        echoed = _echo(sim.port, bytes(500))
    assert len(echoed) == 500 and echoed != bytes(500)


def test_server_signals_power_cycle_and_disconnect(tmp_path):
    memory = tmp_path / "memory.bin"
    proc = _start_server("--memory", str(memory), "--baud", "0")
    try:
        port = proc.stdout.readline().strip()
        with serial.serial_for_url(port, baudrate=9600, timeout=0.3) as s:
            proc.send_signal(signal.SIGUSR2)  # cable out
            deadline = time.monotonic() + 10
            while s.write(b"x") and s.read(1):  # wait until the echo stops
                assert time.monotonic() < deadline
            proc.send_signal(signal.SIGUSR2)  # cable in
            proc.send_signal(signal.SIGUSR1)  # and a power cycle
            wait_for(lambda: _memory_ticks(memory)[0] == 2)  # booted again
            wait_for(lambda: _echo(port, b"back", timeout=0.3) == b"back")  # and serving
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=20)
    finally:
        proc.kill()
    assert proc.returncode == 0, err
    assert "disconnected" in err and "reconnected" in err and "power cycle" in err
