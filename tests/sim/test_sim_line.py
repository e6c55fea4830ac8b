"""The paced line: speed, independence of directions, back-pressure, pass-through."""

import os
import threading
import time

import pytest

from ledlsim.line import (FIFO_SIZE, RECEIVER_BUFFER, BitErrors, Bursts, DropBytes,
                          InsertBytes, Silence, set_speed)

from simhelpers import read_exactly, wait_for


PTY_HOLDS = 32 * 1024  # Linux ptys hold ~20 KiB before a writer blocks


def _send_in_thread(fd, data):
    def run():
        view = memoryview(data)
        while view:
            n = os.write(fd, view)
            view = view[n:]
    t = threading.Thread(target=run, daemon=True)
    t.start()
    return t


def _prefill(fd, data):
    """Write `data` into a pty before the line starts: the line's source never runs
    dry, so every pause in its deliveries is the line's own."""
    writer = _send_in_thread(fd, data)
    writer.join(10)
    assert not writer.is_alive(), "the pty should hold the whole test message"


def _check_paced(direction, n, byte_s, stamps, t_before):
    """The line delivered n bytes at one per `byte_s`, from its own clock and counters:

    - never early: at each of the reader's reads, no more bytes than were due since
      the line could first have taken one (exact, whatever the machine's load);
    - not late beyond what the line thread lost: a line on time keeps its deadline
      schedule inside a run; a thread woken so late that its FIFO ran empty starts
      the next run late, and counts that (`lost_s`). So the first-to-last span is
      n byte times plus what was lost, within 3 % (sleep granularity)."""
    for t, count in stamps:
        assert count <= (t - t_before) / byte_s + 1e-9
    span = direction.last_out - direction.first_take
    assert span >= n * byte_s * (1 - 1e-9)
    assert span <= n * byte_s * 1.03 + direction.lost_s


@pytest.mark.parametrize("baud,speed", [(9600, 10.0), (9600, 1.0), (115200, 1.0)])
def test_pacing_matches_baud(ptys, baud, speed):
    byte_s = 10 / baud / speed
    n = int(0.5 / byte_s)  # half a second of line time
    data = os.urandom(n)
    _prefill(ptys.host_slave, data)
    t_before = time.monotonic()
    with ptys.line(baud=baud, speed=speed) as line:
        stamps = []
        got = read_exactly(ptys.logger_slave, n, stamps=stamps)
    assert got == data
    _check_paced(line.to_logger, n, byte_s, stamps, t_before)
    assert line.to_logger.bytes_out == n
    assert line.to_host.bytes_out == 0


def test_directions_are_independent(ptys):
    byte_s = 10 / 9600 / 10.0
    n = int(0.4 / byte_s)
    up, down = os.urandom(n), os.urandom(n)
    _prefill(ptys.host_slave, up)
    _prefill(ptys.logger_slave, down)
    t_before = time.monotonic()
    with ptys.line(baud=9600, speed=10.0) as line:
        stamps_up, stamps_down, got_down = [], [], []
        t = threading.Thread(target=lambda: got_down.append(
            read_exactly(ptys.host_slave, n, stamps=stamps_down)))
        t.start()
        got_up = read_exactly(ptys.logger_slave, n, stamps=stamps_up)
        t.join()
    assert got_up == up and got_down == [down]
    _check_paced(line.to_logger, n, byte_s, stamps_up, t_before)
    _check_paced(line.to_host, n, byte_s, stamps_down, t_before)
    # both ran at once: each took its own n byte times, not one after the other
    overlap = min(line.to_logger.last_out, line.to_host.last_out) - \
        max(line.to_logger.first_take, line.to_host.first_take)
    assert overlap > 0
    assert line.stats()["bytes_to_host"] == n
    assert line.stats()["sim_elapsed"] >= 0.4 * 0.97


def test_sim_elapsed_scales_with_speed(ptys):
    """The line's simulated clock is real time x speed: bracketed by real-time reads
    on either side of each reading of it, so a descheduled test cannot blur it."""
    def sample():
        a = time.monotonic()
        s = line.sim_elapsed()
        return a, s, time.monotonic()

    with ptys.line(baud=9600, speed=20.0) as line:
        a0, s0, b0 = sample()
        wait_for(lambda: time.monotonic() - b0 > 0.1)
        a1, s1, b1 = sample()
    assert 20.0 * (a1 - b0) <= s1 - s0 <= 20.0 * (b1 - a0)


@pytest.mark.parametrize("baud", [0, 9600])
def test_slow_reader_back_pressure(ptys, baud):
    """A reader that reads nothing holds the line's buffer to the board's FIFO size."""
    data = os.urandom(200_000)
    with ptys.line(baud=baud, speed=200.0) as line:
        d = line.to_logger
        writer = _send_in_thread(ptys.host_slave, data)
        last = [-1, time.monotonic()]

        def stalled():
            if d.bytes_in != last[0]:
                last[:] = [d.bytes_in, time.monotonic()]
            return time.monotonic() - last[1] > 0.3

        wait_for(stalled)
        assert writer.is_alive()  # the host's write is held back
        assert d.bytes_in - d.bytes_out <= FIFO_SIZE
        assert d.bytes_in <= FIFO_SIZE + PTY_HOLDS  # line FIFO + the logger's pty
        got = read_exactly(ptys.logger_slave, len(data), timeout=30)
    assert got == data


def test_a_deep_buffer_takes_the_bytes_at_once_holds_for_its_reader_then_drains_paced(ptys):
    """A serial server's buffer between logger and PC: the logger's bytes go in as fast
    as they come; a PC that reads nothing holds them there (not in its own buffer); once
    it reads they come at the line's speed."""
    n, speed = 60_000, 50.0
    byte_s = 10 / 9600 / speed
    data = os.urandom(n)
    set_speed(ptys.host_slave, 9600)  # the PC's port at the line's speed
    with ptys.line(baud=9600, speed=speed, host_buffer=64 * 1024,
                   host_tty=ptys.host_slave) as line:
        d = line.to_host
        _send_in_thread(ptys.logger_slave, data)
        wait_for(lambda: d.bytes_in == n)
        assert d.bytes_out < n / 2  # taken long before the line could deliver it
        last = [-1, time.monotonic()]

        def stalled():
            if d.bytes_out != last[0]:
                last[:] = [d.bytes_out, time.monotonic()]
            return time.monotonic() - last[1] > 0.3

        wait_for(stalled)
        held = d.bytes_out
        assert held <= RECEIVER_BUFFER + 2 * FIFO_SIZE  # the rest waits in the buffer
        t_read = time.monotonic()
        got = read_exactly(ptys.host_slave, n, timeout=30)
        took = time.monotonic() - t_read
    assert got == data
    assert took >= (n - held - FIFO_SIZE) * byte_s  # never faster than the line


def test_baud_zero_is_pass_through(ptys):
    data = os.urandom(100_000)
    with ptys.line(baud=0) as line:
        t0 = time.monotonic()
        _send_in_thread(ptys.host_slave, data)
        got = read_exactly(ptys.logger_slave, len(data))
        dt = time.monotonic() - t0
    assert got == data
    assert dt < 100_000 / 960 / 10  # ten times faster than a 9600 line, even when busy
    assert line.to_logger.runs >= 1 and line.to_logger.lost_s == 0  # nothing scheduled
    assert line.to_logger.bytes_out == len(data)


def test_pty_is_raw(ptys):
    data = bytes(range(256)) * 4  # CR, LF, XON/XOFF, ^C, ^D all pass untouched
    with ptys.line(baud=0):
        _send_in_thread(ptys.host_slave, data)
        assert read_exactly(ptys.logger_slave, len(data)) == data


def test_host_reopening_port_keeps_the_line(ptys):
    with ptys.line(baud=0):
        for _ in range(3):
            fd = os.open(ptys.host_path, os.O_RDWR | os.O_NOCTTY)
            os.write(ptys.logger_slave, b"hello")
            assert read_exactly(fd, 5) == b"hello"
            os.close(fd)


# --- faults -----------------------------------------------------------------------


def test_bit_errors_rate_and_seed():
    data = bytes(100_000)
    a = BitErrors(1e-3, seed=1)
    out = b"".join(a.apply(data[i:i + 256], 0.0) for i in range(0, len(data), 256))
    flipped = sum(bin(b).count("1") for b in out)
    assert flipped == a.flipped
    assert flipped == pytest.approx(800, rel=0.15)
    b = BitErrors(1e-3, seed=1)
    assert b.apply(data, 0.0) == out  # same seed, same errors, whatever the chunking


def test_drop_and_insert():
    data = os.urandom(20_000)
    drop = DropBytes(0.01, seed=2)
    out = drop.apply(data, 0.0)
    assert len(out) == len(data) - drop.dropped
    assert drop.dropped == pytest.approx(200, rel=0.3)
    ins = InsertBytes(0.01, seed=3)
    out = ins.apply(data, 0.0)
    assert len(out) == len(data) + ins.inserted
    assert ins.inserted == pytest.approx(200, rel=0.3)
    bursts = Bursts(0.001, length=8, seed=4)
    out = bursts.apply(data, 0.0)
    assert len(out) == len(data) and bursts.bursts > 0 and out != data


def test_silence_window():
    s = Silence([(1.0, 0.5)])
    assert s.apply(b"ab", 0.9) == b"ab"
    assert s.apply(b"ab", 1.2) == b""
    assert s.apply(b"ab", 1.6) == b"ab"
    s.open(2.0)  # a disconnect
    assert s.apply(b"ab", 100.0) == b""
    s.close(100.0)
    assert s.apply(b"ab", 100.1) == b"ab" and s.swallowed == 4


def test_line_with_faults_and_silence(ptys):
    with ptys.line(baud=0, faults_to_logger=[BitErrors(0.01, seed=5)]) as line:
        os.write(ptys.host_slave, bytes(1000))
        got = read_exactly(ptys.logger_slave, 1000)
        assert got != bytes(1000)  # errors to the logger
        os.write(ptys.logger_slave, bytes(1000))
        assert read_exactly(ptys.host_slave, 1000) == bytes(1000)  # none to the host
        line.silence()
        os.write(ptys.logger_slave, b"lost")
        wait_for(lambda: line.to_host.silence.swallowed == 4)
        line.reconnect()
        os.write(ptys.logger_slave, b"back")
        assert read_exactly(ptys.host_slave, 4) == b"back"
