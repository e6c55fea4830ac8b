"""Packet framing (docs/PROTOCOL.md "Packets"): building packets and the resynchronising
receiver, free of I/O so it can be tested on any byte sequence (the firmware's
protocol.py is the other side). `link.port` puts it on a serial line.
"""
import dataclasses
import zlib

from .. import formats as f

_HEADER = f.PACKET_HEADER_SIZE
_POLY = 0xEDB88320  # CRC-32 (zlib), reflected


class _Syndromes:
    """Single-bit error correction with the packet CRC-32.

    CRC-32 is linear: flipping bit i of a message changes its CRC by a syndrome that
    depends only on i and the length, and for messages this short (< 91607 bits) every
    single-bit error has its own syndrome and no double error looks like one (Hamming
    distance 4). A packet with one flipped bit is therefore repaired, not re-read; with
    more the syndrome matches nothing (or, rarely, points at a wrong bit, which the page
    commit CRC then catches). Tables are built once per length (~3 ms).
    """

    def __init__(self):
        self._tables = {}

    def table(self, n):
        table = self._tables.get(n)
        if table is None:
            zero = zlib.crc32(bytes(n))
            last = bytearray(n)
            last[-1] = 0x80
            s = zlib.crc32(last) ^ zero  # the last bit processed (bit 7 of the last byte)
            table = {}
            for pos in range(8 * n - 1, -1, -1):
                table[s] = pos
                s = (s >> 1) ^ (_POLY if s & 1 else 0)  # one bit earlier
            for bit in range(32):  # a flipped bit in the CRC field itself
                table.setdefault(1 << bit, 8 * n + bit)
            self._tables[n] = table
        return table

    def repair(self, body, crc):
        """The corrected `body` (bytes) if one bit flip explains the CRC, else None."""
        pos = self.table(len(body)).get(zlib.crc32(body) ^ crc)
        if pos is None:
            return None
        fixed = bytearray(body)
        if pos < 8 * len(body):
            fixed[pos >> 3] ^= 1 << (pos & 7)
        return bytes(fixed)


_SYNDROMES = _Syndromes()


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

    def __init__(self, correct=()):
        self.buffer = bytearray()
        self.discarded = 0  # bytes thrown away while hunting for packets
        self.bad_packets = 0  # candidate packets rejected (bad length or CRC)
        self.corrected = 0  # packets repaired (one flipped bit)
        self.correct = frozenset(correct)  # packet types that may be repaired
        self.last_corrected = False  # whether the last packet returned was repaired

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
            crc = int.from_bytes(buf[end : end + 4], "little")
            body = bytes(buf[2:end])
            self.last_corrected = f.crc32(body) != crc
            if self.last_corrected:
                body = self._repair(body, crc)
                if body is None:
                    self._reject()
                    continue
            packet = Packet(body[0], body[1], body[4:])
            del buf[: end + 4]
            return packet

    def _repair(self, body, crc):
        """A body with one bit flipped back, if allowed for its type and length."""
        if not self.correct:
            return None
        fixed = _SYNDROMES.repair(body, crc)
        if fixed is None or fixed[0] not in self.correct or fixed[2:4] != body[2:4]:
            return None
        self.corrected += 1
        return fixed

    def _discard(self, n):
        if n:
            del self.buffer[:n]
            self.discarded += n

    def _reject(self):
        self.bad_packets += 1
        self._discard(1)
