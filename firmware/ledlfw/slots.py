# Commit slots without allocating (docs/FORMAT.md "Commit slots"): the same bytes as
# pages.fill_slot, but the CRC-32 is computed in viper straight from the page buffer
# (binascii.crc32 would need a memoryview slice per region, 32 bytes of heap each) and
# written into the slot byte by byte, so no 32-bit integer object is ever made either.
import array
import micropython
from micropython import const

# pages.py's geometry, as private constants the viper code below inlines (a module's
# public const is an attribute lookup in viper); the tests comparing these slots with
# pages.fill_slot's, byte for byte, tie the two
_FIXED_SIZE = const(24)
_SLOT_A = const(24)
_SLOT_B = const(36)
_EVENTS_AT = const(48)
_EVENT_SIZE = const(8)
_HEADER_SIZE = const(128)
_PAGE_SIZE = const(2048)
_LAST_EVENT = const(9)  # the event slot an encoding-3 stream claims first


def _table():
    # slice-by-4 tables: T0 (the usual byte table) at 0, T1 at 256, T2 at 512, T3 at 768
    t = array.array("I", bytes(4 * 1025))
    for n in range(256):
        c = n
        for _ in range(8):
            c = (c >> 1) ^ 0xEDB88320 if c & 1 else c >> 1
        t[n] = c
    for j in (256, 512, 768):
        for n in range(256):
            c = t[j - 256 + n]
            t[j + n] = (c >> 8) ^ t[c & 0xFF]
    t[1024] = 0xFFFFFFFF  # viper cannot hold this constant on a 32-bit port
    return t


CRC_TABLE = _table()


@micropython.viper
def _crc(page: ptr8, t: ptr32, slot: int, n_events: int, payload_len: int):
    # CRC-32 over header[0:24] ‖ slot[0:8] ‖ events ‖ payload, stored at slot + 8;
    # four bytes a step (slice-by-4), the payload's last 0..3 bytes one by one.
    crc = uint(t[1024])
    for r in range(4):
        if r == 0:
            a = 0
            b = _FIXED_SIZE
        elif r == 1:
            a = slot
            b = slot + 8
        elif r == 2:
            a = _EVENTS_AT
            b = _EVENTS_AT + _EVENT_SIZE * n_events
        else:
            a = _HEADER_SIZE
            b = _HEADER_SIZE + payload_len
        i = a
        while i + 4 <= b:
            crc ^= uint(page[i]) | (uint(page[i + 1]) << 8) | (uint(page[i + 2]) << 16) \
                | (uint(page[i + 3]) << 24)
            crc = uint(t[768 + (crc & 0xFF)]) ^ uint(t[512 + ((crc >> 8) & 0xFF)]) \
                ^ uint(t[256 + ((crc >> 16) & 0xFF)]) ^ uint(t[(crc >> 24) & 0xFF])
            i += 4
        while i < b:
            crc = uint(t[(crc ^ uint(page[i])) & 0xFF]) ^ (crc >> 8)
            i += 1
    crc ^= uint(t[1024])
    page[slot + 8] = crc & 0xFF
    page[slot + 9] = (crc >> 8) & 0xFF
    page[slot + 10] = (crc >> 16) & 0xFF
    page[slot + 11] = (crc >> 24) & 0xFF


def fill_slot(page, commit, n_frames, payload_len, n_events, tail_bits=0, tail=0):
    """Commit number `commit` into its slot (A for even, B for odd) of the page buffer;
    returns the slot's offset. `tail_bits`, `tail`: the reserved bytes, which encoding 3
    uses for the stream's last incomplete byte (0 for the other encodings)."""
    at = _SLOT_A if commit & 1 == 0 else _SLOT_B
    page[at] = n_frames & 255
    page[at + 1] = n_frames >> 8
    page[at + 2] = payload_len & 255
    page[at + 3] = payload_len >> 8
    page[at + 4] = n_events
    page[at + 5] = commit & 255
    page[at + 6] = tail_bits
    page[at + 7] = tail
    _crc(page, CRC_TABLE, at, n_events, payload_len)
    return at


@micropython.viper
def zero(buf: ptr8, a: int, b: int):
    """buf[a:b] = 0, without a slice."""
    for i in range(a, b):
        buf[i] = 0


@micropython.viper
def spill(page: ptr8, end: int):
    """Encoding 3: the stream's bytes past the payload, page[2048:end] of the recorder's
    buffer (which continues the payload), into the event slots they claim (FORMAT.md):
    stream byte 1920 + 8j + i goes to byte i of event slot 9 - j."""
    t = _PAGE_SIZE
    while t < end:
        r = t - _PAGE_SIZE
        page[_EVENTS_AT + _EVENT_SIZE * (_LAST_EVENT - (r >> 3)) + (r & 7)] = page[t]
        t += 1
