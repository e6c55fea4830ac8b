"""The simulated ADC never runs dry on its own: flights recorded in real time have no
gap the flight did not cause, however late the simulator's feed or the firmware process
is scheduled (issue 17). Load is reproduced on purpose: the feed is held back, or the
firmware process is stopped (SIGSTOP), for longer than the FIFO and the frame queue
hold. A feed that really ends still gives an honest GAP."""
import os
import signal
import threading
import time

from faulthelpers import sim_time, wait_until
from ledl.link.client import Client
from ledl.errors import LinkError
from ledlsim import signals
from ledlsim.server import SimLogger

SPEED = 10  # frame queue: 40 frames = 2 s simulated = 0.2 s here


class HeldSource:
    """A signal source whose ticks can be held back (`hold()` / `release()`), as a
    feed thread that the machine does not schedule."""

    def __init__(self, source, limit=None):
        self.inner, self.n_channels = source, source.n_channels
        self.limit = limit  # ticks after which the source ends (None: never)
        self.given = 0
        self.open = threading.Event()
        self.open.set()
        self.waiting = threading.Event()

    def hold(self):
        self.open.clear()

    def release(self):
        self.open.set()

    def next_ticks(self, n):
        if not self.open.is_set():
            self.waiting.set()
            self.open.wait(60)
        if self.limit is not None:
            n = max(0, min(n, self.limit - self.given))
        self.given += n
        return self.inner.next_ticks(n)


def _lag(status):
    """Frames the logger's committed count trails its own clock by (20 frames/s)."""
    return status.uptime_ms // 50 - status.frames


def _record(sim, disturb):
    """Start a flight, `disturb()` it, then 6 s simulated with no host traffic at all:
    the logger must go on recording on its own (not only when a request wakes it).
    Stops; returns the final STATUS."""
    with Client.open(sim.port) as client:
        client.start()
        wait_until(lambda: client.status().frames >= 20, 30, "the first frames")
        lag0 = _lag(client.status())
        t_disturbed = sim_time(sim)
        disturb()
        t0, real0 = sim_time(sim), time.monotonic()
        # 6 s simulated, and 1 s real at least: time for a loaded machine to run it
        wait_until(lambda: sim_time(sim) > t0 + 6.0 and time.monotonic() > real0 + 1.0,
                   30, "6 s of simulated time")
        # a logger that slept from the disturbance until this request woke it would
        # trail by every frame since (20 a second); one that went on by itself trails
        # by its commit interval (10 frames) and what the machine's scheduling delays
        # (59 frames seen with 0.6 s real to catch up, under a CPU hog). The poll(-1)
        # sleeper of issue 17 trailed by 60 % of `slept` (153 of 262), so a third
        slept = (sim_time(sim) - t_disturbed) * 20
        assert slept >= 9 * 20  # the shortest disturbance (3 s) and the 6 s after it
        assert _lag(client.status()) - lag0 < slept / 3
        client.stop()
        return client.status()


def _memory_with_a_flight(tmp_path):
    memory = tmp_path / "memory.bin"
    with SimLogger(flights=[5], memory=memory, speed=SPEED, seed=1):
        pass
    return memory


def test_a_late_feed_costs_no_frames(tmp_path):
    """The feed stops for 3 s of simulated time (the FIFO holds 0.1 s, the board 0.6 s): the
    firmware waits for the data it is due, as the board's ADC would have had them."""
    source = HeldSource(signals.get_source("synthetic", 2))
    with SimLogger(memory=_memory_with_a_flight(tmp_path), speed=SPEED,
                   source=source) as sim:
        def stall():
            source.hold()
            wait_until(source.waiting.is_set, 30, "the feed to be held")
            t0 = sim_time(sim)
            wait_until(lambda: sim_time(sim) > t0 + 3.0, 30, "3 s of simulated time")
            source.release()

        status = _record(sim, stall)
        sim.check()
    assert status.dropped == 0
    assert status.frames >= 20 + 60  # the flight went on


def test_a_descheduled_firmware_catches_up_without_overflowing(tmp_path):
    """The firmware process is stopped for 6 s of simulated time: 120 frames fall due
    at once, three times what its frame queue holds; none is lost."""
    with SimLogger(memory=_memory_with_a_flight(tmp_path), speed=SPEED, seed=3) as sim:
        def freeze():
            pid = sim.logger.proc.pid
            os.kill(pid, signal.SIGSTOP)
            try:
                t0 = sim_time(sim)
                wait_until(lambda: sim_time(sim) > t0 + 6.0, 30, "6 s of simulated time")
            finally:
                os.kill(pid, signal.SIGCONT)

        status = _record(sim, freeze)
        sim.check()
    assert status.dropped == 0
    assert status.frames >= 20 + 60


def test_a_feed_that_ends_is_a_gap_and_the_logger_still_answers(tmp_path):
    """A source that runs out really is an ADC without data: frames are not sampled
    (counted, GAP events) once the feed has been silent for the board's patience."""
    source = HeldSource(signals.get_source("synthetic", 4), limit=200 * 3)
    with SimLogger(speed=SPEED, source=source) as sim:
        with Client.open(sim.port) as client:
            client.start()

            def not_sampled():
                try:  # the board waits LATE_MS for its feed before it calls it dry
                    return client.status().dropped > 0
                except LinkError:
                    return False

            wait_until(not_sampled, 60, "frames not sampled")
            status = client.status()
            assert status.recording
            client.stop()
            assert client.status().dropped >= status.dropped
        sim.check()
    assert status.frames >= 20  # what the feed gave was recorded
