"""Packets over a serial line (docs/PROTOCOL.md "Packets" and "Timing").

`Receiver` is the resynchronising byte scanner, free of I/O so it can be tested on
any byte sequence. `Link` puts it on a pyserial port opened only through
`serial.serial_for_url`, so a device path, a pty, socket://, rfc2217:// and spy://
all work unchanged. `Link.command` is the one function that frames, times out,
retries and turns ERROR replies into DeviceError; client.py builds on it.
"""
import dataclasses
import time

from . import formats as f
from .errors import DeviceError, LinkError

POLL_S = 0.05  # longest a single port read blocks; every wait is bounded by a deadline
_HEADER = f.PACKET_HEADER_SIZE


@dataclasses.dataclass(frozen=True)
class Packet:
    type: int
    seq: int
    payload: bytes

    @property
    def name(self):
        return f.type_name(self.type)

    def __str__(self):
        return f"{self.name} seq={self.seq} len={len(self.payload)}"


def encode_packet(ptype, seq, payload=b""):
    if len(payload) > f.MAX_PAYLOAD:
        raise ValueError(f"payload of {len(payload)} bytes exceeds {f.MAX_PAYLOAD}")
    body = f.PacketHeader.build(dict(type=ptype, seq=seq, length=len(payload)))[2:] + payload
    return f.SYNC + body + f.crc32(body).to_bytes(4, "little")


class Receiver:
    """Finds packets in a byte stream, resynchronising after garbage or loss.

    On a bad length or CRC only the first sync byte is dropped and the scan goes on
    from the next byte, so a good packet hidden inside a broken one is still found.
    """

    def __init__(self):
        self.buffer = bytearray()
        self.discarded = 0  # bytes thrown away while hunting for packets
        self.bad_packets = 0  # candidate packets rejected (bad length or CRC)

    def feed(self, data):
        self.buffer += data

    @property
    def partial(self):
        """True when the buffer holds the start of a packet still incomplete."""
        return bool(self.buffer)

    def missing(self):
        """How many more bytes the packet at the front needs (at least 1)."""
        buf = self.buffer
        if len(buf) < _HEADER or buf[:2] != f.SYNC:
            return max(1, _HEADER - len(buf))
        length = int.from_bytes(buf[4:6], "little")
        return max(1, _HEADER + length + 4 - len(buf))

    def drop_first(self):
        """Give up on the packet at the front (the line went silent inside it)."""
        if self.buffer:
            del self.buffer[:1]
            self.discarded += 1

    def next_packet(self):
        """The next complete good packet in the buffer, or None (needs more bytes)."""
        buf = self.buffer
        while True:
            start = buf.find(f.SYNC)
            if start < 0:
                keep = 1 if buf[-1:] == f.SYNC[:1] else 0  # maybe half a sync word
                self._discard(len(buf) - keep)
                return None
            self._discard(start)
            if len(buf) < _HEADER:
                return None
            length = int.from_bytes(buf[4:6], "little")
            if length > f.MAX_PAYLOAD:
                self._reject()
                continue
            end = _HEADER + length
            if len(buf) < end + 4:
                return None
            if f.crc32(memoryview(buf)[2:end]) != int.from_bytes(buf[end : end + 4], "little"):
                self._reject()
                continue
            packet = Packet(buf[2], buf[3], bytes(buf[_HEADER:end]))
            del buf[: end + 4]
            return packet

    def _discard(self, n):
        if n:
            del self.buffer[:n]
            self.discarded += n

    def _reject(self):
        self.bad_packets += 1
        self._discard(1)


class Link:
    """One serial line to one logger."""

    def __init__(self, port, trace=None):
        self.port = port
        self.port.timeout = POLL_S
        self.baud = port.baudrate or 9600
        self.trace = trace  # callable(direction "send"/"recv", Packet) or None
        self.rx = Receiver()
        self._seq = 0
        self._last_rx = time.monotonic()

    @classmethod
    def open(cls, url, baud=9600, trace=None):
        import serial

        try:
            port = serial.serial_for_url(url, baudrate=baud, timeout=POLL_S)
        except (serial.SerialException, ValueError, OSError) as exc:
            raise LinkError(f"cannot open {url}: {exc}") from None
        return cls(port, trace)

    def close(self):
        self.port.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # --- timing (PROTOCOL.md "Timing") --------------------------------------------
    @property
    def byte_time(self):
        return 10.0 / self.baud

    def reply_timeout(self, request_len, reply_len):
        wire = request_len + reply_len + 2 * f.PACKET_OVERHEAD
        return wire * self.byte_time + 0.25

    def gap_timeout(self, chunk=f.PAGE_SIZE):
        """Silence allowed between stream packets, or between bytes of one packet."""
        chunk = chunk or f.PAGE_SIZE
        packet = chunk + f.PAGE_DATA_OVERHEAD + f.PACKET_OVERHEAD
        return max(0.1, 64 * self.byte_time) + packet * self.byte_time

    # --- packets -------------------------------------------------------------------
    def send(self, ptype, payload=b""):
        """Send one packet with a fresh seq; returns the seq."""
        self._seq = (self._seq + 1) % 256
        packet = Packet(ptype, self._seq, bytes(payload))
        try:
            self.port.write(encode_packet(ptype, self._seq, packet.payload))
            self.port.flush()
        except Exception as exc:  # pyserial raises SerialException or OSError
            raise LinkError(f"write failed: {exc}") from None
        if self.trace:
            self.trace("send", packet)
        return self._seq

    def receive(self, deadline, idle=None):
        """The next good packet, or None.

        None once time.monotonic() passes `deadline`, or, with `idle`, once the line
        has carried no byte at all for `idle` seconds (counted from this call at the
        earliest). Streams wait on silence, not on good packets: after a corrupted
        packet the next good one is two packet-times away, and when a new read
        replaces a stream the packet already on the wire must drain first.
        """
        silence = self.gap_timeout()
        called = time.monotonic()
        while True:
            packet = self.rx.next_packet()
            if packet is not None:
                if self.trace:
                    self.trace("recv", packet)
                return packet
            now = time.monotonic()
            if self.rx.partial and now - self._last_rx > silence:
                self.rx.drop_first()  # a packet that never completes
                continue
            if now >= deadline:
                return None
            if idle is not None and now - max(self._last_rx, called) > idle:
                return self._flush()
            self._read(self.rx.missing())

    def _flush(self):
        """The line is silent: what is buffered will not grow; salvage any packet in it."""
        while self.rx.partial:
            self.rx.drop_first()
            packet = self.rx.next_packet()
            if packet is not None:
                if self.trace:
                    self.trace("recv", packet)
                return packet
        return None

    def _read(self, wanted):
        try:
            data = self.port.read(max(wanted, self.port.in_waiting))
        except Exception as exc:  # SerialException / OSError (e.g. EIO on a closed pty)
            raise LinkError(f"read failed: {exc}") from None
        if data:
            self._last_rx = time.monotonic()
            self.rx.feed(data)

    def command(self, ptype, payload=b"", expect=(f.Reply.OK,), reply_size=64, retries=2):
        """Send a command and return its reply packet.

        payload: bytes, or a callable building them per attempt (e.g. SET_CLOCK).
        expect: reply types accepted. Replies to other seqs (stale stream packets) are
        skipped. ERROR raises DeviceError; silence after `retries` resends, LinkError.
        """
        for _attempt in range(retries + 1):
            body = payload() if callable(payload) else payload
            seq = self.send(ptype, body)
            deadline = time.monotonic() + self.reply_timeout(len(body), reply_size)
            while (packet := self.receive(deadline)) is not None:
                if packet.seq != seq:
                    continue
                if packet.type == f.Reply.ERROR:
                    raise device_error(packet, ptype)
                if packet.type in expect:
                    return packet
        raise LinkError(f"{f.type_name(ptype)}: no reply after {retries + 1} attempt(s)")


def device_error(packet, ptype):
    try:
        err = f.Error.parse(packet.payload)
    except Exception:  # a malformed ERROR is still a refusal
        return DeviceError(-1, packet.payload.hex(), ptype)
    return DeviceError(err.code, err.message, ptype)


class TraceLog:
    """A trace callable writing one line per packet to a text file object."""

    def __init__(self, stream, show_bytes=16):
        self.stream = stream
        self.show_bytes = show_bytes
        self.t0 = time.monotonic()

    def __call__(self, direction, packet):
        arrow = "->" if direction == "send" else "<-"
        head = packet.payload[: self.show_bytes].hex(" ")
        more = " …" if len(packet.payload) > self.show_bytes else ""
        self.stream.write(f"{time.monotonic() - self.t0:9.3f} {arrow} {packet} {head}{more}\n")
