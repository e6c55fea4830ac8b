"""Faster links: after connecting at 9600 the host negotiates up to --baud-max with
SET_BAUD, checks the new speed with a probe, and falls back to 9600 when it misbehaves.
The simulator's line follows the speed each end sets on its pty (termios)."""
from faulthelpers import SPEED, When, bytes_to_host, check_against_memory, fetch
from ledl.link.client import Client
from ledl.link.session import Session
from ledlsim.line import Fault
from ledlsim.server import SimLogger


class FailsAboveBaud(Fault):
    """A cable that cannot carry more than `limit` baud: garbage above it (once armed)."""

    def __init__(self, line, limit=9600, armed=True):
        self.line, self.limit, self.armed = line, limit, armed

    def apply(self, data, t_sim):
        if self.armed and self.line.logger_baud > self.limit:
            return bytes(b ^ 0x5A for b in data)
        return data


def test_download_at_115200_then_the_logger_is_back_at_9600(tmp_path):
    with SimLogger(flights=[30], speed=SPEED, seed=1) as sim:
        report = fetch(sim, tmp_path, baud_max=115200)
        memory = sim.memory_path.read_bytes()
        assert sim.line.logger_baud == 9600 and sim.line.host_baud == 9600
        with Client.open(sim.port) as client:  # the next host finds it at 9600
            assert client.ping(b"hello") == b"hello"
    check_against_memory(report, memory)
    assert report.complete and report.bauds == [9600, 115200]


def test_a_link_that_fails_at_speed_falls_back_to_9600(tmp_path):
    with SimLogger(flights=[30], speed=SPEED, seed=2) as sim:
        sim.line.to_host.faults.insert(0, FailsAboveBaud(sim.line))
        report = fetch(sim, tmp_path, baud_max=115200)
        memory = sim.memory_path.read_bytes()
    check_against_memory(report, memory)
    # a faster speed was taken and given up (which one depends on timing under load: a
    # SET_BAUD whose reply is late is simply not taken)
    assert report.complete and report.bauds[-1] == 9600 and max(report.bauds) > 9600


def test_a_faster_link_that_degrades_mid_download_falls_back(tmp_path):
    with SimLogger(flights=[60], speed=SPEED, seed=3) as sim:
        bad = FailsAboveBaud(sim.line, armed=False)
        sim.line.to_host.faults.insert(0, bad)
        arm = When(lambda: bytes_to_host(sim) >= 15000, lambda: setattr(bad, "armed", True))
        arm.start()
        report = fetch(sim, tmp_path, baud_max=115200)
        arm.join_checked()
        memory = sim.memory_path.read_bytes()
    check_against_memory(report, memory)
    assert report.complete and report.bauds == [9600, 115200, 9600], report.bauds


def test_a_logger_left_at_speed_by_a_killed_host_is_found(tmp_path):
    with SimLogger(flights=[9], speed=SPEED, seed=4) as sim:
        client = Client.open(sim.port)
        Session(client, 115200).connect()  # then the host dies without SET_BAUD 9600
        client.close()
        assert sim.line.logger_baud == 115200
        report = fetch(sim, tmp_path, baud_max=115200)
        memory = sim.memory_path.read_bytes()
    check_against_memory(report, memory)
    # Found either by trying --baud-max or, when the host's tries at 9600 outlast the
    # logger's idle fallback (60 s simulated: about a second here), at 9600 after it.
    assert report.complete and report.bauds[0] == 9600 and len(report.bauds) >= 2
