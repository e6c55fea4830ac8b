"""A paced serial line between two pseudo-terminals.

A pty has no speed: it moves 200 kB in milliseconds whatever baud rate is set. The
simulator therefore puts a `Line` between two pty masters, the host side (the pty whose
slave the `ledl` command opens) and the logger side (the pty whose slave the firmware
opens), and moves bytes between them at `baud` bits/s, 8N1, i.e. 10 bit times per byte,
each direction independently, as on an RS-232 cable. Simulated time runs `speed` times
faster than real time, so the line runs at `baud * speed` real bits/s.

Each direction models a receiving UART FIFO of `FIFO_SIZE` (256) bytes, as on the board,
not the pty's kilobytes: the line reads from a master only as many bytes as its FIFO has
room for, so a reader that stops reading stops the writer after 256 bytes plus what the
ptys themselves hold.

Pacing follows a deadline schedule with no drift: while a direction is busy, byte n of
a run of back-to-back bytes is delivered at `t0 + (n + 1) * 10 / baud / speed` (monotonic
clock); a run starts when a byte arrives on an idle line. The thread sleeps in `poll`
until the next delivery is due (at least `MIN_SLEEP_S`, so that fast lines move bytes in
small bursts), never in a busy loop. `baud = 0` turns pacing off (pass-through).

Speeds: a pty has no speed, but it keeps the termios speed each side sets (pyserial's
`baudrate`, the firmware's `set_baud`). Given a tty fd of each pty (`host_tty`,
`logger_tty`), the line reads both every `SPEED_POLL_S` and paces each direction at its
sender's speed, from the next run of bytes on (bytes already in the FIFO go out at the
speed they were sent at, as in a UART). A receiver set to another speed than the
sender's gets garbage instead of the bytes (seeded random bytes), as a UART at the
wrong baud does (framing errors, wrong bits). `baud` is both ends' starting speed.

Unplugging (`unplug_host()` / `replug_host(fd)`): the host-side pty disappears, as a
USB-serial adapter's device node does; bytes the logger sends meanwhile are lost, and
the line moves bytes for the new pty once it is plugged in again.

A deep buffer (`Line(host_buffer=N)`, `ledl sim --buffer N`): a serial server, a
Bluetooth module or a radio modem between the logger and the PC takes the logger's
bytes as fast as its UART sends them and holds up to N of them ahead of the paced link.
The host-bound direction reads up to N bytes ahead (not 256) and paces them out; bytes
the host does not take hold the link (nothing is delivered until it reads), so what a
dead host left in the buffer drains at the line's speed when a new host opens the port.
`SimLogger(buffer=N)` runs the firmware's UART unpaced behind it: every stream fills
the buffer at once (the unpaced firmware writes a whole stream before its next command).

Faults: each direction has a list of `Fault` objects (ledlsim/faults.py); every
delivered chunk of bytes goes through them in order (`Fault.apply(data, t_sim) ->
bytes`), so a fault can flip bits, drop, insert or swallow bytes.
"""

import errno
import math
import os
import select
import termios
import threading
import time

import numpy as np

from ledlsim.faults import (  # noqa: F401  (re-exported: line.BitErrors etc.)
    BitErrors, Bursts, DropBytes, Fault, InsertBytes, Silence)
from ledlsim.ptys import SPEEDS, backlog, open_pty, set_speed  # noqa: F401  (re-exported)

FIFO_SIZE = 256
RECEIVER_BUFFER = 2048  # behind a deep buffer: bytes the PC leaves unread before the line
# waits (a pty shows at most 4095 waiting; beyond that they pile up unseen in the tty layer)
BITS_PER_BYTE = 10  # 8N1: start bit, 8 data bits, stop bit
MIN_SLEEP_S = 0.001
SPEED_POLL_S = 0.005  # how often the ends' termios speeds are read (real seconds)
_READ_ERRORS = (errno.EIO, errno.EAGAIN, errno.EWOULDBLOCK, errno.EINTR)


class Direction:
    """One direction of the line: reads `src`, paces, applies faults, writes `dst`.

    `fifo` holds scheduled bytes not yet delivered; `pending` holds delivered bytes the
    destination has not taken yet. Together they never exceed `capacity` (FIFO_SIZE, or
    a deep buffer's size); with a deep buffer a destination that stops taking bytes
    holds the line (`held_up`) instead of letting the buffer drain into `pending`.
    """

    def __init__(self, name, src, dst, byte_s, faults=(), capacity=FIFO_SIZE):
        self.name, self.src, self.dst = name, src, dst
        self.capacity = capacity
        self.was_held = False
        self.receiver_backlog = lambda: 0  # bytes the receiver has not read (Line sets it)
        self.byte_s = byte_s  # real seconds per byte; 0: no pacing
        self.next_byte_s = byte_s  # the sender's speed now: applies from the next run
        self.sender_baud = self.receiver_baud = self.run_baud = 0  # 0: not followed
        self.held = 0  # bytes sent before the sender's last speed change, not yet taken
        self.held_byte_s, self.held_baud = byte_s, 0  # the speed they were sent at
        self.garbage = np.random.default_rng(0x5EED)
        self.garbled_bytes = 0
        self.silence = Silence()  # Line.silence() and Line.reconnect() drive it
        self.faults = list(faults) + [self.silence]
        self.fifo = bytearray()
        self.pending = bytearray()
        self.run_t0 = 0.0  # start of the current run of back-to-back bytes
        self.run_n = 0  # bytes of the current run delivered so far
        self.bytes_in = 0  # read from src
        self.bytes_out = 0  # written to dst (after faults)
        self.last_out = None  # monotonic time the last byte was written to dst
        self.first_take = None  # monotonic time the first byte was read from src
        self.runs = 0  # runs of back-to-back bytes started
        self.lost_s = 0.0  # schedule lost to a late line thread (see deliver)
        self.enabled = True  # False: the receiver is powered off; bytes vanish

    def room(self):
        return self.capacity - len(self.fifo) - len(self.pending)

    @property
    def held_up(self):
        """A deep buffer's receiver has stopped taking bytes (its OS buffer is full, or
        the pty is): the line waits for it."""
        if self.capacity <= FIFO_SIZE:
            return False
        return len(self.pending) >= FIFO_SIZE or self.receiver_backlog() >= RECEIVER_BUFFER

    def take(self, data, now):
        """Bytes read from src at `now` join the schedule (call `deliver(now)` first, so
        that everything left in the FIFO is still due in the future)."""
        if self.first_take is None:
            self.first_take = now
        if not self.fifo:
            self.run_t0, self.run_n = now, 0  # the line was idle: a new run
            self.runs += 1
            if self.held:  # sent before the sender changed speed: at the old speed
                self.byte_s, self.run_baud = self.held_byte_s, self.held_baud
            else:
                self.byte_s, self.run_baud = self.next_byte_s, self.sender_baud
        self.held = max(0, self.held - len(data))
        self.fifo += data
        self.bytes_in += len(data)

    def sender_speed(self, baud, byte_s, waiting):
        """The sender now runs at `baud`; the `waiting` bytes it had already written
        (in the pty when the change was seen) still go out at the old speed."""
        if baud == self.sender_baud:
            return
        if waiting and not self.held:
            self.held_byte_s, self.held_baud = self.next_byte_s, self.sender_baud
        self.held = waiting
        self.next_byte_s, self.sender_baud = byte_s, baud

    def _due(self, n):
        """Delivery time of byte n of the current run (0-based)."""
        return self.run_t0 + (n + 1) * self.byte_s

    def deliver(self, now, t_sim):
        """Move the bytes due by `now` through the faults into `pending`."""
        if not self.fifo:
            return
        if self.held_up:
            self.was_held = True
            return
        if self.was_held:  # the receiver takes bytes again: a new run from now
            self.was_held = False
            self.run_t0, self.run_n = now, 0
        if self.byte_s:
            n = min(len(self.fifo), int((now - self.run_t0) / self.byte_s) - self.run_n)
            if n <= 0:
                return
        else:
            n = len(self.fifo)
        late = max(0.0, now - self._due(self.run_n + n - 1)) if self.byte_s else 0.0
        chunk = bytes(self.fifo[:n])
        del self.fifo[:n]
        self.run_n += n
        if not self.fifo:
            # the run ends, `late` after its last byte was due: time the line thread lost
            # (a busy machine), as the next run starts from when bytes are next taken.
            # A line on time loses nothing inside a run (its deadlines do not drift).
            self.lost_s += late
        if self.run_baud != self.receiver_baud:  # the receiver is at another speed
            chunk = self.garbage.integers(0, 256, len(chunk), dtype=np.uint8).tobytes()
            self.garbled_bytes += len(chunk)
        for fault in self.faults:
            chunk = fault.apply(chunk, t_sim)
        if self.enabled and self.dst is not None:
            self.pending += chunk

    def next_due(self):
        """Monotonic time the next byte is due, or None when nothing is scheduled."""
        if not self.fifo or self.held_up:
            return None  # nothing due (a held line waits for its receiver: POLLOUT)
        return self._due(self.run_n) if self.byte_s else 0.0

    def flush(self):
        """Write pending bytes to dst as far as it takes them."""
        while self.pending and self.dst is not None:
            try:
                n = os.write(self.dst, self.pending)
            except BlockingIOError:
                return
            except OSError as e:
                if e.errno in _READ_ERRORS:
                    return
                raise
            del self.pending[:n]
            self.bytes_out += n
            self.last_out = time.monotonic()


# --- the line -------------------------------------------------------------------------


class Line:
    """Moves bytes between `host_fd` and `logger_fd` (pty masters) in a thread.

    `to_logger` and `to_host` are the two `Direction`s (byte counts, faults).
    `sim_elapsed()` is simulated seconds since `start()`.
    """

    def __init__(self, host_fd, logger_fd, baud=9600, speed=1.0,
                 faults_to_logger=(), faults_to_host=(), host_tty=None, logger_tty=None,
                 host_buffer=0):
        if baud < 0 or speed <= 0:
            raise ValueError("baud must be >= 0 and speed > 0")
        self.baud, self.speed = baud, speed
        self.host_tty, self.logger_tty = host_tty, logger_tty
        self.host_baud = self.logger_baud = baud  # each end's speed (termios)
        self._speeds_at = 0.0
        self._requests = []  # host-side fd swaps, done by the line's thread
        self.unplugged = False
        byte_s = self._byte_s(baud)
        for fd in (host_fd, logger_fd):
            os.set_blocking(fd, False)
        self.to_logger = Direction("to_logger", host_fd, logger_fd, byte_s, faults_to_logger)
        self.to_host = Direction("to_host", logger_fd, host_fd, byte_s, faults_to_host,
                                 max(FIFO_SIZE, host_buffer))
        for d in self.directions:
            d.sender_baud = d.receiver_baud = d.run_baud = baud
        self.to_host.receiver_backlog = lambda: backlog(self.host_tty)
        self._wake_r, self._wake_w = os.pipe()
        self._stop = threading.Event()
        self._thread = None
        self.t_start = None
        self.error = None  # an unexpected exception that ended the thread

    @property
    def directions(self):
        return (self.to_logger, self.to_host)

    def _byte_s(self, baud):
        return BITS_PER_BYTE / baud / self.speed if baud else 0.0

    def _read_speeds(self, now):
        """Follow the termios speed each end has set (see the module docstring)."""
        if not self.baud or now - self._speeds_at < SPEED_POLL_S:
            return
        self._speeds_at = now
        for name, fd in (("host_baud", self.host_tty), ("logger_baud", self.logger_tty)):
            if fd is None:
                continue
            try:
                code = termios.tcgetattr(fd)[5]
            except (termios.error, OSError):
                continue
            if code in SPEEDS:
                setattr(self, name, SPEEDS[code])
        for d, sender, receiver in ((self.to_logger, self.host_baud, self.logger_baud),
                                    (self.to_host, self.logger_baud, self.host_baud)):
            d.sender_speed(sender, self._byte_s(sender), backlog(d.src))
            d.receiver_baud = receiver

    # --- unplugging the host side (a USB-serial adapter pulled out) -----------------------
    def unplug_host(self):
        """Stop using the host pty; returns once the line's thread has let go of it."""
        self._swap(None, None)
        self.unplugged = True

    def replug_host(self, fd, tty_fd=None):
        """Carry the host side on a new pty master `fd` (its tty fd: `tty_fd`)."""
        os.set_blocking(fd, False)
        self._swap(fd, tty_fd)
        self.unplugged = False

    def _swap(self, fd, tty_fd):
        done = threading.Event()
        self._requests.append((fd, tty_fd, done))
        os.write(self._wake_w, b"s")
        if self._thread is None or not self._thread.is_alive():
            self._apply_requests()
        done.wait(5)

    def _apply_requests(self):
        while self._requests:
            fd, tty_fd, done = self._requests.pop(0)
            self.to_logger.src = self.to_host.dst = fd
            self.host_tty = tty_fd
            self.to_host.pending.clear()  # the adapter is gone, and its buffer with it
            if fd is None:
                self.to_logger.fifo.clear()
            done.set()

    def sim_elapsed(self):
        """Simulated seconds since the line started."""
        if self.t_start is None:
            return 0.0
        return (time.monotonic() - self.t_start) * self.speed

    def _sim_at(self, t):
        return None if t is None or self.t_start is None else (t - self.t_start) * self.speed

    def stats(self):
        """Byte counts; simulated seconds since start, and at the last byte each way."""
        return {"bytes_to_logger": self.to_logger.bytes_out,
                "bytes_to_host": self.to_host.bytes_out,
                "sim_elapsed": self.sim_elapsed(),
                "last_to_host": self._sim_at(self.to_host.last_out),
                "last_to_logger": self._sim_at(self.to_logger.last_out)}

    def silence(self, duration=None):
        """Silence both directions from now for `duration` simulated seconds
        (None: until `reconnect()`), as a pulled cable."""
        t_sim = self.sim_elapsed()
        for d in self.directions:
            d.silence.open(t_sim, duration)

    def reconnect(self):
        t_sim = self.sim_elapsed()
        for d in self.directions:
            d.silence.close(t_sim)

    def start(self):
        self.t_start = time.monotonic()
        self._thread = threading.Thread(target=self._run, name="ledlsim-line", daemon=True)
        self._thread.start()
        return self

    def stop(self):
        self._stop.set()
        os.write(self._wake_w, b"x")
        if self._thread is not None:
            self._thread.join(timeout=5)
        os.close(self._wake_r)
        os.close(self._wake_w)

    def __enter__(self):
        return self.start()

    def __exit__(self, *exc):
        self.stop()

    def _run(self):
        try:
            while not self._stop.is_set():
                self._step()
        except Exception as e:  # reported by the owner; the line is dead
            self.error = e

    def _step(self):
        self._apply_requests()
        poller = select.poll()
        poller.register(self._wake_r, select.POLLIN)
        masks = {}
        for d in self.directions:
            if d.room() > 0 and d.src is not None:
                masks[d.src] = masks.get(d.src, 0) | select.POLLIN
            if d.pending and d.dst is not None:
                masks[d.dst] = masks.get(d.dst, 0) | select.POLLOUT
        for fd, mask in masks.items():
            poller.register(fd, mask)
        timeout = self._timeout()
        events = poller.poll(None if timeout is None else math.ceil(timeout * 1000))
        now = time.monotonic()
        t_sim = (now - self.t_start) * self.speed
        self._read_speeds(now)
        ready = {fd: ev for fd, ev in events}
        if self._wake_r in ready:
            os.read(self._wake_r, 64)
        for d in self.directions:
            d.deliver(now, t_sim)
            if ready.get(d.src, 0) & (select.POLLIN | select.POLLHUP) and d.room() > 0:
                data = self._read(d.src, d.room())
                if data:
                    d.take(data, now)
                    d.deliver(now, t_sim)  # pass-through delivers at once
            d.flush()
        if any(ready.get(d.src, 0) & select.POLLHUP and not ready[d.src] & select.POLLIN
               for d in self.directions):
            time.sleep(0.01)  # a master whose slave is closed: no spinning while it is

    def _timeout(self):
        """Seconds until the next delivery is due (None: wait for input only)."""
        dues = [d.next_due() for d in self.directions]
        dues = [t for t in dues if t is not None]
        if any(d.pending for d in self.directions):
            dues.append(time.monotonic() + 0.05)  # retry a blocked destination
        if self.baud and (self.host_tty is not None or self.logger_tty is not None):
            dues.append(time.monotonic() + SPEED_POLL_S)  # keep following the speeds
        if not dues:
            return None
        return max(MIN_SLEEP_S, min(dues) - time.monotonic())

    @staticmethod
    def _read(fd, n):
        try:
            return os.read(fd, n)
        except OSError as e:
            if e.errno in _READ_ERRORS:  # EIO: no slave open on this pty just now
                return b""
            raise
