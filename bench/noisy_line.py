"""An independent noisy serial line for the benchmarks: written apart from ledlsim.line
(no code shared), so a figure measured through it is not a figure the simulator's own
line was tuned to.

    unpaced simulated logger (SimLogger(baud=0)) <-pty-> NoisyLine <-pty-> ledl

The line reads what each end writes as fast as it comes, holds up to `depth` bytes per
direction (None: unbounded; the ptys on either side hold ~20 KiB more each), and
delivers them at `baud` bits/s, 8N1, on its own simulated clock (`speed` times real
time). On the way each bit flips with probability `ber` and each byte is lost with
probability `drop` (seeded numpy generators), per direction. With an unpaced logger
every stream is in the line's buffer at once: a new request waits behind what the
previous one left there, as on a serial server or a Bluetooth link.
"""
import os
import select
import threading
import time
import tty

import numpy as np

BITS_PER_BYTE = 10  # 8N1
SLICE_S = 0.002  # real seconds of line time moved per step (small bursts, no spinning)


class _Way:
    def __init__(self, src, dst, ber, drop, seed, depth):
        self.src, self.dst, self.depth = src, dst, depth
        self.ber, self.drop = ber, drop
        self.rng = np.random.default_rng(seed)
        self.queue = bytearray()  # read, not yet on the wire
        self.out = bytearray()  # delivered, not yet taken by dst
        self.owed = 0.0  # byte times accumulated while the wire was busy
        self.delivered = 0  # bytes put on the wire (before faults)
        self.flipped = self.dropped = 0
        self.last_at = None  # line clock of the last byte delivered

    def room(self):
        return (1 << 30) if self.depth is None else self.depth - len(self.queue)

    def corrupt(self, data):
        buf = np.frombuffer(bytes(data), np.uint8).copy()
        if self.ber:
            flips = self.rng.random(8 * len(buf)) < self.ber
            if flips.any():
                self.flipped += int(flips.sum())
                buf ^= np.packbits(flips, bitorder="little")
        if self.drop:
            keep = self.rng.random(len(buf)) >= self.drop
            self.dropped += int((~keep).sum())
            buf = buf[keep]
        return buf.tobytes()


class NoisyLine:
    """Pace and spoil bytes between the pty `far_path` (the simulator's host end) and
    a new pty whose slave path is `port` (what ledl opens)."""

    def __init__(self, far_path, baud=9600, speed=2.0, ber=0.0, drop=0.0,
                 ber_up=None, drop_up=None, seed=1, depth=None):
        self.speed, self.byte_s = speed, BITS_PER_BYTE / baud
        self.far = os.open(far_path, os.O_RDWR | os.O_NOCTTY | os.O_NONBLOCK)
        tty.setraw(self.far)
        self.master, slave = os.openpty()
        tty.setraw(self.master)
        tty.setraw(slave)
        self.port = os.ttyname(slave)
        self._slave = slave  # kept open: the host may close and reopen the port
        os.set_blocking(self.master, False)
        self.down = _Way(self.far, self.master, ber, drop, seed, depth)  # to the host
        self.up = _Way(self.master, self.far, ber if ber_up is None else ber_up,
                       drop if drop_up is None else drop_up, seed + 1, depth)
        self._stop = threading.Event()
        self._t0 = time.monotonic()
        self._thread = threading.Thread(target=self._run, daemon=True, name="noisy-line")

    def clock(self):
        """Simulated seconds since the line started."""
        return (time.monotonic() - self._t0) * self.speed

    def __enter__(self):
        self._thread.start()
        return self

    def __exit__(self, *exc):
        self._stop.set()
        self._thread.join(5)
        for fd in (self.far, self.master, self._slave):
            os.close(fd)

    def _run(self):
        last = self.clock()
        while not self._stop.is_set():
            poller = select.poll()
            for way in (self.down, self.up):
                if way.room() > 0:
                    poller.register(way.src, select.POLLIN)
            poller.poll(SLICE_S * 1000)
            now = self.clock()
            for way in (self.down, self.up):
                self._step(way, now - last, now)
            last = now

    def _step(self, way, dt, now):
        if way.room() > 0:
            try:
                way.queue += os.read(way.src, min(way.room(), 65536))
            except (BlockingIOError, OSError):
                pass
        if way.queue:
            way.owed += dt / self.byte_s
            n = min(int(way.owed), len(way.queue))
            if n:
                way.owed -= n
                way.out += way.corrupt(way.queue[:n])
                del way.queue[:n]
                way.delivered += n
                way.last_at = now
        else:
            way.owed = 0.0  # an idle wire banks no time
        while way.out:
            try:
                k = os.write(way.dst, way.out)
            except (BlockingIOError, OSError):
                break
            del way.out[:k]
