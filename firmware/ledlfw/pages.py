# Page layout (docs/FORMAT.md): a 128-byte header, then the payload.
# Building a page and checking one live here; the ring decides where pages go.
import struct
import binascii
from micropython import const

FORMAT_VERSION = const(1)
PAGE_SIZE = const(2048)
HEADER_SIZE = const(128)
PAYLOAD_SIZE = const(1920)
FIXED_SIZE = const(24)
SLOT_A = const(24)
SLOT_B = const(36)
SLOT_SIZE = const(12)
EVENTS_AT = const(48)
EVENT_SIZE = const(8)
MAX_EVENTS = const(10)
MAGIC = b"LEDP"

KIND_HEADER = const(1)
KIND_DATA = const(2)
ENC_JSON = const(0)
ENC_PLAIN = const(1)
ENC_ARICE = const(3)  # (ledlfw.arice); its stream may claim unused event slots

EV_MARK = const(1)
EV_GAP = const(2)
EV_END = const(3)
SRC_BUTTON = const(1)
SRC_HOST = const(2)

# Offsets of fixed header fields read by the ring scan.
OFF_KIND = const(5)
OFF_FLIGHT = const(12)
OFF_SEQ = const(16)
OFF_FIRST_FRAME = const(20)

_FIXED_FMT = "<4sBBBBIHHII"
_SLOT_FMT = "<HHBBHI"


def init_header(page, kind, encoding, n_channels, logger_id, flight, seq, first_frame):
    """Zero the header and fill its fixed part. The magic is written too; the recorder
    keeps it out of memory until the first commit (see Recorder)."""
    for i in range(HEADER_SIZE):
        page[i] = 0
    struct.pack_into(_FIXED_FMT, page, 0, MAGIC, FORMAT_VERSION, kind, encoding,
                     n_channels, logger_id, flight, 0, seq, first_frame)


def put_event(page, index, frame, kind, source, value):
    struct.pack_into("<IBBH", page, EVENTS_AT + EVENT_SIZE * index, frame, kind, source,
                     value if value < 65535 else 65535)


def stream_spill(page, payload_len):
    """Encoding 3: the stream's whole bytes past the payload (payload_len > 1920), read
    from the event slots they claim, slot 9 downward (FORMAT.md "Event slots a stream
    claims"); empty for a stream within the payload."""
    n = payload_len - PAYLOAD_SIZE
    out = bytearray(n if n > 0 else 0)
    for t in range(len(out)):
        out[t] = page[EVENTS_AT + EVENT_SIZE * (MAX_EVENTS - 1 - t // 8) + t % 8]
    return out


def commit_crc(page, slot_at, n_events, payload_len):
    """The CRC a slot must hold, over a page as stored (the stream's spill past the
    payload read from its event slots)."""
    mv = memoryview(page)
    crc = binascii.crc32(mv[0:FIXED_SIZE])
    crc = binascii.crc32(mv[slot_at:slot_at + 8], crc)
    crc = binascii.crc32(mv[EVENTS_AT:EVENTS_AT + EVENT_SIZE * n_events], crc)
    end = min(payload_len, PAYLOAD_SIZE)
    crc = binascii.crc32(mv[HEADER_SIZE:HEADER_SIZE + end], crc)
    if payload_len > PAYLOAD_SIZE:
        crc = binascii.crc32(stream_spill(page, payload_len), crc)
    return crc


def max_stream_bytes(page, n_events):
    """Bytes a page's payload may cover: 1920, and for an encoding-3 data page also the
    event slots its events leave (8 bytes each)."""
    if page[5] == KIND_DATA and page[6] == ENC_ARICE:
        return PAYLOAD_SIZE + EVENT_SIZE * (MAX_EVENTS - n_events)
    return PAYLOAD_SIZE


def fill_slot(page, commit, n_frames, payload_len, n_events):
    """Write commit number `commit` into its slot (A for even, B for odd) of the page
    buffer and return the slot's offset."""
    at = SLOT_A if commit & 1 == 0 else SLOT_B
    struct.pack_into(_SLOT_FMT, page, at, n_frames, payload_len, n_events, commit & 255,
                     0, 0)
    struct.pack_into("<I", page, at + 8, commit_crc(page, at, n_events, payload_len))
    return at


def _slot_valid(page, at):
    n_frames, payload_len, n_events, commit, _r, crc = struct.unpack_from(_SLOT_FMT, page, at)
    if n_events > MAX_EVENTS:
        return -1
    if payload_len + (page[at + 6] > 0) > max_stream_bytes(page, n_events):
        return -1
    if commit_crc(page, at, n_events, payload_len) != crc:
        return -1
    return commit


def newest_slot(page):
    """Offset of the newest valid commit slot of a whole page, or -1 (no valid commit)."""
    if page[0:4] != MAGIC:
        return -1
    a = _slot_valid(page, SLOT_A)
    b = _slot_valid(page, SLOT_B)
    if a < 0 and b < 0:
        return -1
    if a < 0:
        return SLOT_B
    if b < 0:
        return SLOT_A
    return SLOT_B if (b - a) & 255 == 1 else SLOT_A


def slot_fields(page, at):
    """(n_frames, payload_len, n_events, commit) of the slot at `at`."""
    return struct.unpack_from("<HHBB", page, at)


def fixed_fields(page):
    """(kind, encoding, n_channels, logger_id, flight, seq, first_frame)."""
    f = struct.unpack_from(_FIXED_FMT, page, 0)
    return f[2], f[3], f[4], f[5], f[6], f[8], f[9]


def events(page, n_events):
    return [struct.unpack_from("<IBBH", page, EVENTS_AT + EVENT_SIZE * i)
            for i in range(n_events)]


def frames_per_page(n_channels):
    return PAYLOAD_SIZE // (2 * n_channels)
