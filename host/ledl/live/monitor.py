"""`ledl monitor`: a terminal live view of every channel (rich), fed by a LiveStream.

The screen (`View.render`) is a pure function of the frames received, the logger's
last STATUS and a message line: per channel its name, the newest value (engineering
units where the logger folder's calibration covers it, else counts), min and max since
the monitor started, a sparkline of the last seconds and a health colour (checks.py
on the last 5 s: red FAIL, yellow SUSPECT, green GOOD); then the logger's status
(recording, memory free in minutes, battery, clock) and the keys. `run` redraws at
`fps` (10) and turns keys into commands sent through the stream: m mark, s start or
stop recording, q quit. Nothing here opens or reads the port.
"""
import os
import select
import sys
import threading
import time

import numpy as np
from rich.console import Group
from rich.table import Table
from rich.text import Text

from .. import formats as f
from ..errors import LedlError
from . import checks as ck
from .preflight import Spec, frames_per_page_estimate

BARS = "▁▂▃▄▅▆▇█"
COLOURS = {ck.Flag.GOOD: "green", ck.Flag.SUSPECT: "yellow", ck.Flag.FAIL: "bold red",
           ck.Flag.NOT_EVALUATED: "dim"}
HEALTH_S = 5.0
SPARK_S = 10.0


def sparkline(x, width):
    """`width` characters of block bars for the values x (scaled to their own range)."""
    x = np.asarray(x, float)
    x = x[np.isfinite(x)]
    if not len(x) or width <= 0:
        return " " * max(width, 0)
    if len(x) > width:  # the mean of each of `width` bins
        edges = np.linspace(0, len(x), width + 1).astype(int)
        x = np.array([x[a:b].mean() for a, b in zip(edges[:-1], edges[1:])])
    lo, hi = x.min(), x.max()
    if hi - lo < 1e-9:
        idx = np.full(len(x), 0)
    else:
        idx = np.clip(((x - lo) / (hi - lo) * (len(BARS) - 1)).round().astype(int), 0,
                      len(BARS) - 1)
    return "".join(BARS[i] for i in idx).rjust(width)


# what the health column judges: at rest (on the ground, not recording) the preflight's
# rest checks; while recording the aircraft may fly, and a flying aircraft's sensors move
# (turbulence, manoeuvres), so the rest noise check would call most channels FAIL
REST, FLIGHT = "rest", "flight"
CHECKS_TEXT = {REST: "health: rest checks (noise, flat, sat.)",
               FLIGHT: "health: in flight (saturation, flat)"}


def health(x, name, spec, fs, mode=REST):
    """The channel's flag over its last frames (counts), by the checks of `mode`."""
    if len(x) < fs:
        return ck.Flag.NOT_EVALUATED
    res = [ck.saturated(x, fs)]
    if mode == REST:
        res.append(ck.noise(x, spec.noise_overrides.get(name, spec.noise_counts)))
    if name == spec.vref_channel:
        res.append(ck.within_tolerance(x, spec.vref_nominal, spec.vref_tolerance))
    else:
        res.append(ck.flat_line(x, fs, suspect_s=2.5, fail_s=4.0))
    return ck.worst(res)


def _fmt(v, calibrated):
    if not np.isfinite(v):
        return "–"
    return f"{v:.4g}" if calibrated else f"{v:.0f}"


class View:
    """What the screen shows; keeps min/max since start across snapshots."""

    def __init__(self, names, units, spec=None, fs=20.0):
        self.names = list(names)
        self.units = units
        self.spec = spec or Spec()
        self.fs = fs
        self.lo = np.full(len(names), np.inf)
        self.hi = np.full(len(names), -np.inf)
        self._seen_t = -np.inf
        self._vref = self.names.index("vref") if "vref" in self.names else None

    def _eng(self, snap):
        """(n, channels) values in each channel's units."""
        vals = snap.values.astype(float)
        vref = vals[:, self._vref] if self._vref is not None else None
        return np.column_stack([self.units.convert(n, vals[:, i], vref)
                                for i, n in enumerate(self.names)]) if len(vals) else vals

    def update(self, snap):
        new = snap.since(np.nextafter(self._seen_t, np.inf))
        if len(new):
            eng = self._eng(new)
            with np.errstate(invalid="ignore"):
                self.lo = np.fmin(self.lo, np.nanmin(eng, axis=0))
                self.hi = np.fmax(self.hi, np.nanmax(eng, axis=0))
            self._seen_t = new.t_host[-1]

    def render(self, snap, status_text, message, width=80, mode=REST):
        """The screen; mode: REST or FLIGHT, which checks the health column shows."""
        self.update(snap)
        recent = snap.tail(SPARK_S)
        eng = self._eng(recent)
        spark_w = max(8, width - 56)
        table = Table(box=None, padding=(0, 1), pad_edge=False, show_edge=False,
                      header_style="bold")
        for col, kw in (("channel", dict(width=9, no_wrap=True)),
                        ("value", dict(width=8, justify="right")),
                        ("unit", dict(width=8, no_wrap=True, overflow="crop")),
                        ("min", dict(width=7, justify="right")),
                        ("max", dict(width=7, justify="right")),
                        (f"last {SPARK_S:.0f} s", dict(width=spark_w, no_wrap=True)),
                        ("rest" if mode == REST else "air", dict(width=4))):
            table.add_column(col, **kw)
        counts_recent = snap.tail(HEALTH_S).values
        for i, name in enumerate(self.names):
            cal = self.units.calibrated(name)
            flag = health(counts_recent[:, i].astype(float), name, self.spec, self.fs, mode) \
                if len(counts_recent) else ck.Flag.NOT_EVALUATED
            colour = COLOURS[flag]
            value = eng[-1, i] if len(eng) else np.nan
            table.add_row(Text(name, style=colour), _fmt(value, cal),
                          self.units.units[name],
                          _fmt(self.lo[i], cal) if np.isfinite(self.lo[i]) else "–",
                          _fmt(self.hi[i], cal) if np.isfinite(self.hi[i]) else "–",
                          Text(sparkline(eng[:, i] if len(eng) else [], spark_w),
                               style=colour),
                          Text({ck.Flag.GOOD: "ok", ck.Flag.SUSPECT: "??",
                                ck.Flag.FAIL: "FAIL"}.get(flag, "··"), style=colour))
        keys = Text(f"m mark  s start/stop recording  q quit | {CHECKS_TEXT[mode]}"[:width],
                    style="dim", no_wrap=True, overflow="crop")
        return Group(table, Text(status_text[:width], no_wrap=True, overflow="crop"),
                     Text(message[:width], style="bold", no_wrap=True, overflow="crop"),
                     keys)


def status_line(status, battery_mv, flights, config, n_channels, live_fps, lost):
    """One line: recording, memory free in minutes, battery, clock, link."""
    if status is None:
        return "waiting for the logger's status…"
    rec = f"REC flight {status.flight}" if status.recording else "idle"
    per_page, _how = frames_per_page_estimate(flights or [], config, n_channels)
    minutes = status.pages_free * per_page / f.LIVE_FRAME_RATE / 60
    bat = f"bat {battery_mv / 1000:.2f} V" if battery_mv else "bat –"
    if status.clock_set:
        clock = time.strftime("%H:%M:%S UTC", time.gmtime(status.clock_ms / 1000))
    else:
        clock = "clock NOT SET"
    return (f"{rec} | {minutes:.0f} min free | {bat} | {clock} | "
            f"{live_fps:.1f} fr/s, lost {lost}")


class _Keys:
    """Single key presses from a terminal (cbreak), or nothing when stdin is not one."""

    def __init__(self, stream=None):
        self.stream = stream or sys.stdin
        self.fd = None
        self._old = None

    def __enter__(self):
        try:
            import termios
            import tty

            fd = self.stream.fileno()
            if os.isatty(fd):
                self._old = termios.tcgetattr(fd)
                tty.setcbreak(fd)
                self.fd = fd
        except (OSError, ValueError, ImportError):
            self.fd = None
        return self

    def __exit__(self, *exc):
        if self._old is not None:
            import termios

            termios.tcsetattr(self.fd, termios.TCSADRAIN, self._old)

    def read(self, timeout):
        if self.fd is None:
            time.sleep(timeout)
            return ""
        ready, _, _ = select.select([self.fd], [], [], max(0.0, timeout))
        return os.read(self.fd, 16).decode("utf-8", "replace") if ready else ""


class _Poller(threading.Thread):
    """STATUS (and, after a start or stop, the flight list) every `period` seconds,
    through the stream, so that the screen never waits for the line."""

    def __init__(self, stream, period=1.0):
        super().__init__(name="ledl-status", daemon=True)
        self.stream = stream
        self.period = period
        self.status = None
        self.flights = None
        self.error = ""
        self.want_flights = True
        self.stop = threading.Event()

    def run(self):
        while not self.stop.is_set():
            try:
                self.status = self.stream.status()
                if self.want_flights:
                    reply = self.stream.call(f.Cmd.LIST_FLIGHTS, expect=(f.Reply.FLIGHTS,),
                                             reply_size=2 + 20 * 128, retries=1)
                    self.flights = f.Flights.parse(reply.payload)
                    self.want_flights = False
                self.error = ""
            except LedlError as exc:
                self.error = str(exc)
            self.stop.wait(self.period)


def run(stream, identity, config, units, console, fps=10.0, keys_in=None):
    """The live view until q (or Ctrl-C); returns None."""
    from rich.live import Live

    names = [c["name"] for c in config["channels"]]
    view = View(names, units)
    poller = _Poller(stream)
    poller.start()
    message = f"logger {identity.logger_id:#010x}, units: {units.source}"
    busy = threading.Lock()

    def act(what):
        nonlocal message
        if not busy.acquire(blocking=False):
            return
        try:
            if what == "m":
                ok = f.MarkOk.parse(stream.call(f.Cmd.MARK).payload)
                message = f"mark {ok.mark} at frame {ok.frame}"
            else:
                rec = poller.status is not None and poller.status.recording
                if rec:
                    ok = f.StopOk.parse(stream.call(f.Cmd.STOP).payload)
                    message = f"stopped flight {ok.flight}: {ok.frames} frames"
                else:
                    ok = f.StartOk.parse(stream.call(f.Cmd.START).payload)
                    message = f"recording flight {ok.flight}"
                poller.want_flights = True
        except LedlError as exc:
            message = str(exc)
        finally:
            busy.release()

    period = 1.0 / fps
    try:
        with _Keys(keys_in) as keys, Live(console=console, screen=True, auto_refresh=False,
                                          transient=True) as live:
            while True:
                t0 = time.monotonic()
                stream.check()
                snap = stream.buffer.snapshot(last=int(SPARK_S * 20 * 1.5))
                # frames that arrived in the last 2 s of this clock (they come in bursts,
                # so the span between the first and last arrival would overstate the rate)
                fps_now = len(snap.since(time.monotonic() - 2.0)) / 2.0
                line = status_line(poller.status, stream.battery_mv, poller.flights, config,
                                   len(names), fps_now, stream.buffer.lost)
                if poller.error:
                    line = f"status: {poller.error}"
                flying = poller.status is not None and poller.status.recording
                live.update(view.render(snap, line, message, console.width,
                                        FLIGHT if flying else REST), refresh=True)
                key = keys.read(period - (time.monotonic() - t0))
                for k in key.lower():
                    if k == "q":
                        return
                    if k in "ms":
                        threading.Thread(target=act, args=(k,), daemon=True).start()
    finally:
        poller.stop.set()
