"""LIVE benchmark (issue 15): latency from an ADC sample to the screen at 9600 baud, and
the share of the line the stream uses.

A step of 1000 counts goes into the `spare` input every ~2 s (at a random tick phase)
of a logger at rest (ledlsim.ground). The firmware samples tick j of its idle sampling
at `begin + 5 ms * j`, `begin` being when LIVE started it: the LIVE OK (14 bytes) leaves
right then, so `begin` = the OK's arrival - its 14.6 ms on the wire (± the 5 ms timer
phase and the main loop's 5 ms idle). For each step, latency = arrival of the first
frame past half the step - the step's tick time: the logger's filter (5 Hz pole) and
20 Hz decimation, its queue, 37 bytes on the line, the host's reader. Screen latency adds
the monitor's redraw wait (uniform over its 0.1 s period: mean 50 ms) and one render of
the 16-channel view (measured here, rich to an 80x24 buffer).

Line share = bytes to the host / (elapsed simulated time x 960 B/s), whole stream
(frames, the keepalive LIVEs' OKs, one STATUS a second as the monitor polls), and of
LIVE_FRAME packets alone. Real time (speed 1): the latency is wall-clock.

    .venv/bin/python bench/bench_live.py [--seconds 40]
"""
import argparse
import io
import time

import numpy as np

from ledl import formats as f
from ledl.link.port import Link
from ledl.live.stream import open_stream
from ledlsim.ground import GroundSource
from ledlsim.server import SimLogger

SPARE = 15
STEP = 1000


class StepSource:
    """Ground at rest, with steps on `spare`; remembers the tick of every step."""

    def __init__(self, seed=0):
        self.inner = GroundSource(seed, crew=False)
        self.n_channels, self.tick_hz = 16, 200
        self.rng = np.random.default_rng(seed)
        self.tick = 0
        self.steps = []  # (tick, +1/-1)
        self._next = 400
        self._level = 0

    def next_ticks(self, n):
        out = self.inner.next_ticks(n).copy()
        for i in range(n):
            t = self.tick + i
            if t == self._next:
                self._level = STEP - self._level
                self.steps.append((t, 1 if self._level else -1))
                self._next = t + 400 + int(self.rng.integers(0, 10))
            out[i, SPARE] = min(4095, out[i, SPARE] + self._level)
        self.tick += n
        return out


def render_ms(config, snap, repeats=20):
    from rich.console import Console

    from ledl.live.monitor import View
    from ledl.live.units import Counts

    names = [c["name"] for c in config["channels"]]
    view = View(names, Counts(names))
    console = Console(file=io.StringIO(), width=80, height=24, force_terminal=True)
    t = time.perf_counter()
    for _ in range(repeats):
        console.print(view.render(snap, "status line", "message", 80))
    return (time.perf_counter() - t) / repeats * 1000


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seconds", type=float, default=40.0)
    args = ap.parse_args()
    src = StepSource()
    with SimLogger(speed=1.0, source=src) as sim:
        link = Link.open(sim.port)
        t_send = time.monotonic()
        stream, _ident, config = open_stream(link, rate=20)
        # open_stream returns once the LIVE OK is in; its arrival is the last reply
        t_ok = stream.started_at
        begin = t_ok - 14 * 10 / 9600
        before = sim.line.stats()
        live0 = stream.live_bytes
        t_end = time.monotonic() + args.seconds
        while time.monotonic() < t_end:
            stream.status()  # as the monitor polls
            time.sleep(1.0)
        after = sim.line.stats()
        live1 = stream.live_bytes
        snap = stream.buffer.snapshot()
        stream.close()
        link.close()
    elapsed = after["sim_elapsed"] - before["sim_elapsed"]
    share = (after["bytes_to_host"] - before["bytes_to_host"]) / (elapsed * 960)
    live_share = (live1 - live0) / (elapsed * 960)
    first_epoch = snap.epoch == snap.epoch[0]
    idx, vals, t_rx = snap.index[first_epoch], snap.values[first_epoch, SPARE], \
        snap.t_host[first_epoch]
    base = np.median(vals[:20])
    lat = []
    for tick, sign in src.steps:
        after_step = idx * 10 >= tick
        if not after_step.any():
            continue
        half = base + STEP / 2
        crossed = np.flatnonzero(after_step & ((vals > half) if sign > 0 else (vals < half)))
        if len(crossed):
            lat.append(t_rx[crossed[0]] - (begin + tick * 0.005))
    frame_lat = t_rx - (begin + idx * 10 * 0.005)
    lat = np.array(lat)
    r_ms = render_ms(config, snap)
    lost = 1 - len(idx) / (idx[-1] - idx[0] + 1)
    print(f"LIVE 20 frames/s, 16 channels, {f.live_packet_size(16)} B a frame, 9600 baud, "
          f"{elapsed:.0f} s, {len(lat)} steps; setup {t_ok - t_send:.2f} s")
    print(f"line share, whole stream (frames + keepalive + STATUS 1/s): {share:.3f}")
    print(f"line share, LIVE_FRAME packets alone: {live_share:.3f} "
          f"(nominal {20 * f.live_packet_size(16) / 960:.3f})")
    print(f"frames not received: {100 * lost:.1f} %")
    print(f"frame emitted -> at the host: median {1000 * np.median(frame_lat):.0f} ms, "
          f"95 % {1000 * np.percentile(frame_lat, 95):.0f} ms")
    print(f"ADC step -> at the host (filter to 50 %, decimation, queue, line): median "
          f"{1000 * np.median(lat):.0f} ms, 95 % {1000 * np.percentile(lat, 95):.0f} ms, "
          f"max {1000 * lat.max():.0f} ms")
    print(f"render of the 16-channel view: {r_ms:.1f} ms")
    screen = np.median(lat) + 0.05 + r_ms / 1000
    print(f"ADC step -> on screen (+ mean redraw wait 50 ms + render): median "
          f"{1000 * screen:.0f} ms, worst {1000 * (lat.max() + 0.1 + r_ms / 1000):.0f} ms")


if __name__ == "__main__":
    main()
