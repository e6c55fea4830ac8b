# Packet framing (docs/PROTOCOL.md, "Packets") and the resynchronising receiver.
import binascii
import struct
from micropython import const

SYNC0 = const(0xEB)
SYNC1 = const(0x90)
HEAD = const(6)
OVERHEAD = const(10)
MAX_PAYLOAD = const(4112)
MAX_COMMAND = const(1100)  # the logger accepts command payloads up to this size


def finish_packet(buf, ptype, seq, length):
    """Frame a packet whose payload is already in buf[6:6+length]; returns its size."""
    buf[0] = SYNC0
    buf[1] = SYNC1
    buf[2] = ptype
    buf[3] = seq
    struct.pack_into("<H", buf, 4, length)
    end = HEAD + length
    struct.pack_into("<I", buf, end, binascii.crc32(memoryview(buf)[2:end]))
    return end + 4


class Receiver:
    """Collects bytes and yields whole packets with a good CRC.

    On a bad length or CRC only the first sync byte is dropped and the search goes on
    from the next byte, so a packet inside a corrupted one is still found."""

    def __init__(self, max_payload=MAX_COMMAND):
        self.max_payload = max_payload
        self.buf = bytearray(HEAD + max_payload + 4)
        self.mv = memoryview(self.buf)
        self.n = 0
        self.bad = 0  # packets rejected (CRC or length)

    def space(self):
        return self.mv[self.n:]

    def added(self, k):
        self.n += k

    def clear(self):
        self.n = 0

    def _drop(self, k):
        n = self.n - k
        if n > 0:
            self.buf[0:n] = self.mv[k:self.n]
        self.n = max(n, 0)

    def packet(self):
        """(type, seq, payload memoryview) of the next good packet, or None.
        The payload view is valid until the next call."""
        if self.pending:
            self._drop(self.pending)
            self.pending = 0
        buf = self.buf
        while True:
            n = self.n
            i = 0
            while i < n - 1 and not (buf[i] == SYNC0 and buf[i + 1] == SYNC1):
                i += 1
            if i:
                # keep a lone trailing 0xEB: it may be the start of a sync
                self._drop(i if buf[i] == SYNC0 else n)
                n = self.n
            if n < HEAD:
                return None
            length = buf[4] | buf[5] << 8
            if length > self.max_payload:
                self.bad += 1
                self._drop(1)
                continue
            end = HEAD + length
            if n < end + 4:
                if n == len(buf):  # cannot complete: resync
                    self._drop(1)
                    continue
                return None
            crc = buf[end] | buf[end + 1] << 8 | buf[end + 2] << 16 | buf[end + 3] << 24
            if binascii.crc32(self.mv[2:end]) != crc:
                self.bad += 1
                self._drop(1)
                continue
            self.pending = end + 4
            return buf[2], buf[3], self.mv[HEAD:end]

    pending = 0
