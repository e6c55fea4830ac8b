# The LIVE frame stream (docs/PROTOCOL.md, "LIVE"): the newest frame every `decim`
# frames, packed 12 bits a sample, pushed to the host for pre-flight checks.
#
# The main loop offers frames (`offer`, from Logger.drain, after the recorder has taken
# them); the server sends the oldest one waiting whenever the UART is free (`build`).
# Up to DEPTH frames wait (a main loop that was late, a reply on the wire); when a
# frame is offered with DEPTH waiting, the oldest is dropped (counted in `skipped`):
# the stream never holds up the recorder, and the host sees the skip as a jump in the
# frame counter. Everything is preallocated; nothing here touches memory.
from micropython import const
from ledlfw import protocol

R_LIVE_FRAME = const(0x8A)
FRAME_RATE = const(20)
RATES = (1, 2, 4, 5, 10, 20)  # frames per second the host may ask for
TIMEOUT_MS = const(5000)  # no good packet from the host this long: the stream stops
LINE_SHARE_PCT = const(80)  # a rate whose packets need more of the line is refused
INFO_RECORDING = const(0x80)
DEPTH = const(8)  # frames that may wait to be sent (0.4 s of a late main loop)


def payload_size(n_channels):
    """frame u16, info u8, then the samples packed 12 bits each (two in three bytes)."""
    return 3 + (3 * n_channels + 1) // 2


def packet_size(n_channels):
    return protocol.OVERHEAD + payload_size(n_channels)


def fits_line(rate, n_channels, baud):
    """True when `rate` packets a second leave the line share for commands (8N1)."""
    return rate * packet_size(n_channels) * 10 * 100 <= baud * LINE_SHARE_PCT


def arm(current, seq, rate, n_channels, baud, now_ms):
    """(the Live for a LIVE command asking for `rate` > 0, None) or (None, why not).
    A stream already running keeps its waiting frames and takes the new rate and seq."""
    if rate not in RATES:
        return None, "rate must be 1, 2, 4, 5, 10 or 20"
    if not fits_line(rate, n_channels, baud):
        return None, "rate too high for the line"
    s = current
    if s is None or s.n != n_channels:
        s = Live(seq, rate, n_channels)
    else:
        s.seq, s.rate, s.decim = seq, rate, FRAME_RATE // rate
    s.heard_ms = now_ms
    return s, None


class Live:
    def __init__(self, seq, rate, n_channels):
        self.seq = seq  # the LIVE command's seq, echoed by every frame packet
        self.rate = rate
        self.decim = FRAME_RATE // rate
        self.n = n_channels
        self.size = payload_size(n_channels)
        self.waiting = bytearray(self.size * DEPTH)  # payloads of the frames waiting
        self.head = 0  # next slot to fill
        self.count = 0  # frames waiting
        self.buf = bytearray(protocol.OVERHEAD + self.size)
        self.pending = False
        self.heard_ms = 0  # when the last good packet from the host arrived
        self.sent = 0
        self.skipped = 0  # frames replaced before they could be sent

    def offer(self, frame, samples, base, recording, gaps):
        """Take frame `frame` (samples[base:base+n]) if its index is on the rate."""
        if frame % self.decim:
            return
        if self.count == DEPTH:
            self.skipped += 1  # the oldest waiting frame goes
        else:
            self.count += 1
        p = self.waiting
        j = self.head * self.size
        self.head = (self.head + 1) % DEPTH
        p[j] = frame & 0xFF
        p[j + 1] = (frame >> 8) & 0xFF
        p[j + 2] = (INFO_RECORDING if recording else 0) | (gaps & 0x7F)
        n = self.n
        j += 3
        i = 0
        while i + 1 < n:
            a = samples[base + i] & 0xFFF
            b = samples[base + i + 1] & 0xFFF
            p[j] = a & 0xFF
            p[j + 1] = (a >> 8) | ((b & 0x0F) << 4)
            p[j + 2] = b >> 4
            j += 3
            i += 2
        if i < n:
            a = samples[base + i] & 0xFFF
            p[j] = a & 0xFF
            p[j + 1] = a >> 8
        self.pending = True

    def build(self):
        """Frame the oldest waiting frame into `buf`; returns the packet's length."""
        at = (self.head - self.count) % DEPTH * self.size
        self.buf[protocol.HEAD:protocol.HEAD + self.size] = \
            memoryview(self.waiting)[at:at + self.size]
        self.count -= 1
        self.pending = self.count > 0
        self.sent += 1
        return protocol.finish_packet(self.buf, R_LIVE_FRAME, self.seq, self.size)
