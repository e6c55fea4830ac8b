"""One reader of a logger's LIVE stream (docs/PROTOCOL.md "LIVE").

`LiveStream` owns the serial line while the stream runs: a single thread reads every
packet, files LIVE_FRAME packets into a `FrameBuffer` and hands replies to whoever sent
the command (`call`), so a live view can ask for STATUS, MARK, START or STOP without
losing frames and without a second reader on the port. The thread re-sends LIVE every
`keepalive_s` (the logger stops a stream it has not heard from for 5 s), which also
reads the battery. Nothing here draws or judges: monitor.py and preflight.py read
`buffer.snapshot()`.
"""
import threading
import time
from dataclasses import dataclass

import numpy as np

from .. import formats as f
from ..errors import LinkError, LedlError
from ..link.port import device_error

R = f.Reply


@dataclass
class Snapshot:
    """Frames received, oldest first (copies: safe to keep)."""

    values: np.ndarray  # (n, n_channels) int16 counts, as recorded
    index: np.ndarray  # (n,) int64 frame index, unwrapped within an epoch
    epoch: np.ndarray  # (n,) int32: +1 at every START/STOP (the counter restarts)
    recording: np.ndarray  # (n,) bool
    gaps: np.ndarray  # (n,) int64: the sampler's dropped-frame count, unwrapped
    t_host: np.ndarray  # (n,) float, time.monotonic() when the packet was complete
    decim: int  # frames of 20 per second between two on the stream's rate

    def __len__(self):
        return len(self.index)

    def tail(self, seconds):
        """The frames of the last `seconds` of host time."""
        if not len(self):
            return self
        keep = self.t_host >= self.t_host[-1] - seconds
        return Snapshot(self.values[keep], self.index[keep], self.epoch[keep],
                        self.recording[keep], self.gaps[keep], self.t_host[keep], self.decim)

    def since(self, t):
        keep = self.t_host >= t
        return Snapshot(self.values[keep], self.index[keep], self.epoch[keep],
                        self.recording[keep], self.gaps[keep], self.t_host[keep], self.decim)


class FrameBuffer:
    """The last `capacity` frames of the stream, filled by the reader thread."""

    def __init__(self, n_channels, capacity=20 * 600):
        self.n_channels = n_channels
        self.capacity = capacity
        self._lock = threading.Lock()
        self._values = np.zeros((capacity, n_channels), np.int16)
        self._index = np.zeros(capacity, np.int64)
        self._epoch = np.zeros(capacity, np.int32)
        self._rec = np.zeros(capacity, bool)
        self._gaps = np.zeros(capacity, np.int64)
        self._t = np.zeros(capacity, float)
        self.count = 0  # frames ever added
        self.decim = 1
        self._last = None  # (raw frame, recording, raw gaps) of the previous frame
        self._index_now = 0
        self._gaps_now = 0
        self._epoch_now = 0
        self.lost = 0  # frames on the rate that never arrived (line, or replaced)

    def add(self, frame_u16, recording, gaps7, values, t_host):
        with self._lock:
            step = (frame_u16 - self._last[0]) & 0xFFFF if self._last else 0
            if self._last is None or recording != self._last[1] or step >= 0x8000:
                # START, STOP, or a stream started again (it had timed out): the
                # counter began at 0 again
                if self._last is not None:
                    self._epoch_now += 1
                self._index_now = frame_u16
            else:
                if step > self.decim:
                    self.lost += step // self.decim - 1
                self._index_now += step
            if self._last is not None:
                self._gaps_now += (gaps7 - self._last[2]) & 0x7F
            self._last = (frame_u16, recording, gaps7)
            i = self.count % self.capacity
            self._values[i] = values
            self._index[i] = self._index_now
            self._epoch[i] = self._epoch_now
            self._rec[i] = recording
            self._gaps[i] = self._gaps_now
            self._t[i] = t_host
            self.count += 1

    def snapshot(self, last=None):
        with self._lock:
            n = min(self.count, self.capacity)
            if last is not None:
                n = min(n, last)
            end = self.count % self.capacity
            order = (np.arange(end - n, end) % self.capacity) if n else np.arange(0)
            return Snapshot(self._values[order].copy(), self._index[order].copy(),
                            self._epoch[order].copy(), self._rec[order].copy(),
                            self._gaps[order].copy(), self._t[order].copy(), self.decim)


class LiveStream:
    """The LIVE stream of one logger over one `Link`. Use as a context manager.

    `call(cmd, payload, expect)` sends any other command and returns its reply packet
    (raising DeviceError on ERROR, LinkError when none comes); `battery_mv` is the last
    value the logger reported (0: not measured); `error` the exception that stopped the
    reader, if any; `live_bytes` the bytes of LIVE_FRAME packets received.
    """

    def __init__(self, link, n_channels, rate=20, keepalive_s=0.5, capacity=20 * 600):
        if rate not in f.LIVE_RATES:
            raise LedlError(f"live rate must be one of {', '.join(map(str, f.LIVE_RATES))}")
        self.link = link
        self.n_channels = n_channels
        self.rate = rate
        self.keepalive_s = keepalive_s
        self.buffer = FrameBuffer(n_channels, capacity)
        self.buffer.decim = f.LIVE_FRAME_RATE // rate
        self.battery_mv = 0
        self.error = None
        self.live_bytes = 0
        self.last_reply_at = self.started_at = None
        self._speed, self._speed_at = 1.0, 0.0  # the logger's clock rate, as frames show
        self.packets = 0
        self._send_lock = threading.Lock()
        self._cond = threading.Condition()
        self._replies = {}  # seq -> (packet, arrival time)
        self._live_seqs = {}  # seq of each LIVE sent -> when
        self._stop = threading.Event()
        self._thread = None
        self._last_live = 0.0
        self._frame_size = f.live_payload_size(n_channels)

    # --- life cycle --------------------------------------------------------------
    def start(self):
        self._thread = threading.Thread(target=self._run, name="ledl-live", daemon=True)
        self._thread.start()
        ok = f.LiveOk.parse(self.call(f.Cmd.LIVE, f.LiveArgs.build(dict(rate=self.rate)),
                                      retries=2).payload)
        if ok.n_channels != self.n_channels:
            raise LinkError(f"logger streams {ok.n_channels} channels, "
                            f"its configuration has {self.n_channels}")
        self.battery_mv = ok.battery_mv
        self.started_at = self.last_reply_at  # when the LIVE OK arrived (monotonic)
        return self

    def close(self):
        """Stop the stream on the logger (LIVE 0, best effort) and the reader."""
        if self._thread is None:
            return
        if self.error is None:
            try:
                self.call(f.Cmd.LIVE, f.LiveArgs.build(dict(rate=0)), retries=1)
            except LedlError:
                pass  # the logger stops by itself 5 s after the host goes quiet
        self._stop.set()
        self._thread.join(timeout=2)
        self._thread = None

    def __enter__(self):
        return self.start()

    def __exit__(self, *exc):
        self.close()

    def check(self):
        if self.error is not None:
            raise self.error

    # --- commands ----------------------------------------------------------------
    def _send(self, ptype, payload):
        """Send; returns (seq, when). Replies are filed by seq with their arrival time,
        so one that beats this function's return is not missed."""
        with self._send_lock:
            t = time.monotonic()
            seq = self.link.send(ptype, payload)
            if ptype == f.Cmd.LIVE:
                with self._cond:
                    self._live_seqs[seq] = t
            return seq, t

    def call(self, ptype, payload=b"", expect=(R.OK,), reply_size=64, retries=0):
        """Send a command, wait for its reply (frames keep flowing meanwhile)."""
        self.check()
        frame_wait = f.live_packet_size(self.n_channels)  # one frame may be on the wire
        timeout = self.link.reply_timeout(len(payload), reply_size + frame_wait)
        for _attempt in range(retries + 1):
            seq, sent = self._send(ptype, payload)
            deadline = time.monotonic() + timeout
            with self._cond:
                while self.error is None:
                    packet, t = self._replies.pop(seq, (None, 0.0))
                    if packet is not None and t >= sent:
                        self.last_reply_at = t
                        break
                    packet = None
                    left = deadline - time.monotonic()
                    if left <= 0:
                        break
                    self._cond.wait(left)
            self.check()
            if packet is None:
                continue
            if packet.type == R.ERROR:
                raise device_error(packet, ptype)
            if packet.type in expect:
                return packet
        raise LinkError(f"{f.type_name(ptype)}: no reply after {retries + 1} attempt(s)")

    def status(self):
        return f.Status.parse(self.call(f.Cmd.STATUS, expect=(R.STATUS,), retries=2).payload)

    # --- the reader ----------------------------------------------------------------
    def _run(self):
        try:
            while not self._stop.is_set():
                now = time.monotonic()
                if self._last_live and now - self._last_live > self._keepalive_every():
                    self._keepalive()
                packet = self.link.receive(time.monotonic() + 0.05)
                if packet is not None:
                    self._dispatch(packet, time.monotonic())
        except Exception as exc:  # PortGone and friends: the consumer re-raises it
            self.error = exc if isinstance(exc, LedlError) else LinkError(str(exc))
            with self._cond:
                self._cond.notify_all()

    def _keepalive_every(self):
        """`keepalive_s`, shorter when the logger's clock runs faster than the host's
        (a simulator at --speed X: its 5 s timeout is 5/X s here), as the frames show."""
        now = time.monotonic()
        if now - self._speed_at > 0.5:
            snap = self.buffer.snapshot(last=200)
            same = snap.epoch == snap.epoch[-1] if len(snap) else snap.epoch
            idx, t = snap.index[same], snap.t_host[same]
            speed = 1.0
            if len(idx) >= 10 and t[-1] - t[0] > 0.1:
                speed = (idx[-1] - idx[0]) / (t[-1] - t[0]) / f.LIVE_FRAME_RATE
                self._speed_at = now  # a real estimate: again in 0.5 s
            else:
                speed = max(self._speed, 1.0)
            self._speed = min(max(speed, 1.0), 100.0)
        return self.keepalive_s / self._speed

    def _keepalive(self):
        self._last_live = time.monotonic()
        self._send(f.Cmd.LIVE, f.LiveArgs.build(dict(rate=self.rate)))

    def _dispatch(self, packet, t):
        if packet.type == R.LIVE_FRAME:
            if len(packet.payload) != self._frame_size:
                return  # a stream of another shape (a configuration changed)
            fr = f.LiveFrame.parse(packet.payload)
            values = f.unpack12(fr.packed, self.n_channels)
            self.buffer.add(fr.frame, fr.info.recording, fr.info.gaps, values, t)
            self.live_bytes += len(packet.payload) + f.PACKET_OVERHEAD
            self.packets += 1
            return
        with self._cond:
            if self._live_seqs.pop(packet.seq, None) is not None:
                self._last_live = t
                if packet.type == R.OK and len(packet.payload) == f.LiveOk.sizeof():
                    self.battery_mv = f.LiveOk.parse(packet.payload).battery_mv
            self._replies[packet.seq] = (packet, t)
            if len(self._replies) > 64:  # replies nobody waited for (keepalives)
                for seq in sorted(self._replies, key=lambda k: self._replies[k][1])[:32]:
                    del self._replies[seq]
            self._cond.notify_all()


def open_stream(link, rate=20):
    """Read the logger's identity and configuration, then start its LIVE stream.
    Returns (stream, identity, config); the caller closes the stream."""
    from ..link.client import Client

    client = Client(link)
    identity = client.identify()
    config = client.get_config()
    n = len(config.get("channels", []))
    if n != identity.n_channels:
        raise LinkError(f"configuration names {n} channels, the logger reports "
                        f"{identity.n_channels}")
    return LiveStream(link, n, rate).start(), identity, config
