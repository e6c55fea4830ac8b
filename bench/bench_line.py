"""Line and logger timing (issue 17): what the tests cannot assert on a shared machine.

The tests prove the line's pacing from its own clock and counters (never early; late
only by what its thread lost), and that a PING is paced (never faster than its wire
time). How close to the wire rate a real run comes, and how fast the firmware turns a
request round, depend on the machine's load: measured and reported here, not asserted.

- pacing: bytes per real second through a bare line (9600 x1, 9600 x10, 115200 x1)
  against baud/10 x speed, and the time the line thread lost (`lost_s`);
- PING turnaround: a 64-byte PING and its PONG through the real firmware at 9600 x1
  (148 bytes on the wire = 154 ms); the rest is the logger's turnaround.

    .venv/bin/python bench/bench_line.py [--pings 20]
"""
import argparse
import os
import select
import statistics
import time

from ledl.link.client import Client
from ledlsim.line import Line, open_pty
from ledlsim.server import SimLogger

WIRE_S = 148 * 10 / 9600


def pacing(baud, speed, seconds=1.0):
    hm, hs, _ = open_pty()
    lm, ls, _ = open_pty()
    try:
        n = min(int(seconds * baud / 10 * speed), 16 * 1024)  # what a pty holds
        data = os.urandom(n)
        os.write(hs, data)
        got, poller = 0, select.poll()
        poller.register(ls, select.POLLIN)
        with Line(hm, lm, baud=baud, speed=speed) as line:
            t0 = time.monotonic()
            while got < n and time.monotonic() - t0 < 30:
                if poller.poll(100):
                    got += len(os.read(ls, n))
            t1 = time.monotonic()
        d = line.to_logger
        return got / (t1 - t0), baud / 10 * speed, d.lost_s
    finally:
        for fd in (hm, hs, lm, ls):
            os.close(fd)


def ping_turnaround(count):
    times = []
    with SimLogger(speed=1.0) as sim:
        with Client.open(sim.port) as client:
            client.ping(b"warm-up")
            for _ in range(count):
                t0 = time.monotonic()
                client.ping(bytes(64))
                times.append(time.monotonic() - t0 - WIRE_S)
    return times


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pings", type=int, default=20)
    args = ap.parse_args()
    for baud, speed in ((9600, 1.0), (9600, 10.0), (115200, 1.0)):
        rate, want, lost = pacing(baud, speed)
        print(f"pacing {baud} x{speed:g}: {rate:.0f} B/s of {want:.0f} "
              f"({rate / want:.4f}), line thread lost {lost * 1000:.1f} ms")
    t = ping_turnaround(args.pings)
    print(f"PING 64 at 9600 x1: turnaround beyond the 154 ms wire time "
          f"median {statistics.median(t) * 1000:.1f} ms, max {max(t) * 1000:.1f} ms "
          f"({len(t)} pings)")


if __name__ == "__main__":
    main()
