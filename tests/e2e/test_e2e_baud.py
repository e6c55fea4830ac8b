"""Faster links: after connecting at 9600 the host negotiates up to --baud-max with
SET_BAUD, checks the new speed with a probe, and falls back to 9600 when it misbehaves.
The simulator's line follows the speed each end sets on its pty (termios)."""
from faulthelpers import When, bytes_to_host, check_against_memory, fetch, wait_until
from ledl.link.client import Client
from ledl.link.session import Session
from ledlsim.line import Fault
from ledlsim.server import SimLogger

# Negotiation races the logger's simulated clock against the host's real one: the
# logger drops a new speed that hears no good packet within 2 s simulated (PROTOCOL.md
# SET_BAUD probation), and the host needs a few real tens of ms per step (settle time,
# replies). At x25 the probation is 80 ms of real time, which a busy machine can take
# from the host alone; at x5 it is 400 ms.
SPEED = 5
FAST = 25  # where no probation is raced


class FailsAboveBaud(Fault):
    """A cable that cannot carry more than `limit` baud: garbage above it (once armed).
    The bytes' speed is the one they were sent at (the line's run), not what the logger
    is set to by the time they arrive: its OK of SET_BAUD, sent at 9600, gets through."""

    def __init__(self, direction, limit=9600, armed=True):
        self.direction, self.limit, self.armed = direction, limit, armed

    def apply(self, data, t_sim):
        if self.armed and self.direction.run_baud > self.limit:
            return bytes(b ^ 0x5A for b in data)
        return data


def _both_at(sim, baud):
    """Wait until both ends' speeds (as the line reads them, every 5 ms) are `baud`."""
    wait_until(lambda: sim.line.logger_baud == baud and sim.line.host_baud == baud, 30,
               f"both ends at {baud} baud")


def test_download_at_115200_then_the_logger_is_back_at_9600(tmp_path):
    with SimLogger(flights=[30], speed=SPEED, seed=1) as sim:
        report = fetch(sim, tmp_path, baud_max=115200)
        memory = sim.memory_path.read_bytes()
        _both_at(sim, 9600)
        with Client.open(sim.port) as client:  # the next host finds it at 9600
            assert client.ping(b"hello") == b"hello"
    check_against_memory(report, memory)
    assert report.complete and report.bauds == [9600, 115200]


def test_a_link_that_fails_at_speed_falls_back_to_9600(tmp_path):
    # the logger takes the probe (only its replies are garbled), keeps 115200 and is
    # found again at 9600 after its idle fallback, 60 s simulated: x25 keeps that short
    with SimLogger(flights=[30], speed=FAST, seed=2) as sim:
        sim.line.to_host.faults.insert(0, FailsAboveBaud(sim.line.to_host))
        report = fetch(sim, tmp_path, baud_max=115200)
        memory = sim.memory_path.read_bytes()
    check_against_memory(report, memory)
    # a faster speed was taken and given up
    assert report.complete and report.bauds[-1] == 9600 and max(report.bauds) > 9600


def test_a_faster_link_that_degrades_mid_download_falls_back(tmp_path):
    with SimLogger(flights=[60], speed=SPEED, seed=3) as sim:
        bad = FailsAboveBaud(sim.line.to_host, armed=False)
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
        for _attempt in range(5):  # a busy machine can make the probe miss probation
            client = Client.open(sim.port)
            session = Session(client, 115200)
            session.connect()  # then the host dies without SET_BAUD 9600
            client.close()
            if session.link.baud == 115200:  # its probe got through: the logger stays
                break
        assert session.link.baud == 115200
        wait_until(lambda: sim.line.logger_baud == 115200, 30, "the logger at 115200")
        report = fetch(sim, tmp_path, baud_max=115200)
        memory = sim.memory_path.read_bytes()
    check_against_memory(report, memory)
    # Found either by trying --baud-max or, when the host's tries at 9600 outlast the
    # logger's idle fallback (60 s simulated: 12 s here), at 9600 after it.
    assert report.complete and report.bauds[0] == 9600 and len(report.bauds) >= 2
