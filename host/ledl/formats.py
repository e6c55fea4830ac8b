"""Every binary layout of ledl, declared once (docs/FORMAT.md, docs/PROTOCOL.md).

All integers are little-endian. CRCs are zlib CRC-32 (`crc32` below). The
structures here only describe bytes; checking a page's commit slots lives in
`pages.py`, framing packets in `link.py`, the dump file in `dump.py`.
"""
import enum
import zlib

import construct as c

# --- memory map (FORMAT.md "Memory map") ---------------------------------------------
MEMORY_SIZE = 524288
PAGE_SIZE = 2048
RING_FIRST = 1
RING_PAGES = 255
HEADER_SIZE = 128
PAYLOAD_SIZE = PAGE_SIZE - HEADER_SIZE  # 1920
N_EVENT_SLOTS = 10
CONFIG_SLOT_SIZE = 1024
CONFIG_JSON_MAX = CONFIG_SLOT_SIZE - 16  # 1008
FORMAT_VERSION = 1
PAGE_MAGIC = b"LEDP"
CONFIG_MAGIC = b"LECF"
FILL_VALUE = -32768  # int16 sample value for frames that are not there
ADC_MIN, ADC_MAX = 0, 4095  # the 12-bit ADC's rails, in counts (MCP3208)

# --- packets (PROTOCOL.md "Packets") -------------------------------------------------
SYNC = b"\xeb\x90"
PACKET_HEADER_SIZE = 6
PACKET_OVERHEAD = PACKET_HEADER_SIZE + 4  # header + CRC
MAX_PAYLOAD = 4096 + 16  # 4112
PROTOCOL_VERSION = 1
PAGE_DATA_OVERHEAD = 6  # seq u32 + offset u16 in front of the data
DEFAULT_BAUD = 9600  # every session starts here; a logger reverts to it (PROTOCOL.md)
BAUDS = (9600, 57600, 115200, 230400)  # PROTOCOL.md SET_BAUD: the speeds a logger may take
PROBATION_S = 2.0  # PROTOCOL.md SET_BAUD: a logger reverts to 9600 without a good packet
FLIGHTS_PER_REPLY = 128  # PROTOCOL.md 0x83 FLIGHTS: entries per reply


def crc32(*parts):
    """CRC-32 (zlib) over the concatenation of `parts` without joining them."""
    crc = 0
    for part in parts:
        crc = zlib.crc32(part, crc)
    return crc


def page_address(seq):
    """Memory address of the page with sequence number `seq` (FORMAT.md)."""
    return PAGE_SIZE * (RING_FIRST + seq % RING_PAGES)


def frames_per_page(n_channels):
    return PAYLOAD_SIZE // (2 * n_channels) if n_channels else 0


# --- ring pages (FORMAT.md "Ring page layout") ----------------------------------------
class PageKind(enum.IntEnum):
    HEADER = 1
    DATA = 2


class Encoding(enum.IntEnum):
    JSON = 0
    PLAIN = 1
    RICE = 2  # FORMAT.md "encoding 2"
    ARICE = 3  # FORMAT.md "encoding 3", the firmware's default


class EventKind(enum.IntEnum):
    MARK = 1
    GAP = 2
    END = 3


class MarkSource(enum.IntEnum):
    BUTTON = 1
    HOST = 2


# The first 24 bytes: the part of the header every commit CRC covers.
PageHeader = c.Struct(
    "magic" / c.Const(PAGE_MAGIC),
    "version" / c.Int8ul,
    "kind" / c.Int8ul,
    "encoding" / c.Int8ul,
    "n_channels" / c.Int8ul,
    "logger_id" / c.Int32ul,
    "flight" / c.Int16ul,
    "reserved" / c.Default(c.Int16ul, 0),
    "seq" / c.Int32ul,
    "first_frame" / c.Int32ul,
)
PAGE_HEADER_SIZE = PageHeader.sizeof()  # 24

CommitSlot = c.Struct(
    "n_frames" / c.Int16ul,
    "payload_len" / c.Int16ul,
    "n_events" / c.Int8ul,
    "commit" / c.Int8ul,
    "reserved" / c.Default(c.Int16ul, 0),
    "crc" / c.Int32ul,
)
SLOT_SIZE = CommitSlot.sizeof()  # 12
SLOT_A_OFFSET = PAGE_HEADER_SIZE  # 24
SLOT_B_OFFSET = SLOT_A_OFFSET + SLOT_SIZE  # 36
EVENTS_OFFSET = SLOT_B_OFFSET + SLOT_SIZE  # 48

Event = c.Struct(
    "frame" / c.Int32ul,
    "kind" / c.Int8ul,
    "source" / c.Int8ul,
    "value" / c.Int16ul,
)
EVENT_SIZE = Event.sizeof()  # 8

Page = c.Struct(
    "header" / PageHeader,
    "slots" / c.Array(2, CommitSlot),
    "events" / c.Array(N_EVENT_SLOTS, Event),
    "payload" / c.Bytes(PAYLOAD_SIZE),
)
assert EVENTS_OFFSET + N_EVENT_SLOTS * EVENT_SIZE == HEADER_SIZE
assert Page.sizeof() == PAGE_SIZE

# --- configuration area (FORMAT.md "Configuration area") -----------------------------
ConfigSlotHeader = c.Struct(
    "magic" / c.Const(CONFIG_MAGIC),
    "version" / c.Int8ul,
    "reserved" / c.Default(c.Int8ul, 0),
    "length" / c.Int16ul,
    "generation" / c.Int32ul,
    "crc" / c.Int32ul,
)
CONFIG_HEADER_SIZE = ConfigSlotHeader.sizeof()  # 16

# --- the host's dump file (FORMAT.md "The host's dump file") -------------------------
DUMP_MAGIC = b"LEDLDUMP"
DUMP_VERSION = 1
RECORD_MAGIC = b"PGRC"


class RecordStatus(enum.IntEnum):
    VERIFIED = 0
    DAMAGED = 1
    RAW = 2


DumpHeader = c.Struct(
    "magic" / c.Const(DUMP_MAGIC),
    "version" / c.Int16ul,
    "page_size" / c.Int16ul,
    "logger_id" / c.Int32ul,
)
DUMP_HEADER_SIZE = DumpHeader.sizeof()  # 16

# Followed by `length` data bytes and a CRC-32 (u32) of header + data.
RecordHeader = c.Struct(
    "magic" / c.Const(RECORD_MAGIC),
    "address" / c.Int32ul,
    "length" / c.Int32ul,
    "status" / c.Int8ul,
    "reserved" / c.Default(c.Bytes(3), b"\0\0\0"),
)
RECORD_HEADER_SIZE = RecordHeader.sizeof()  # 16
RECORD_CRC_SIZE = 4
RECORD_OVERHEAD = RECORD_HEADER_SIZE + RECORD_CRC_SIZE  # a record's bytes beyond its data

# --- protocol (PROTOCOL.md) ----------------------------------------------------------
PacketHeader = c.Struct(
    "sync" / c.Const(SYNC),
    "type" / c.Int8ul,
    "seq" / c.Int8ul,
    "length" / c.Int16ul,
)


class Cmd(enum.IntEnum):
    IDENTIFY = 0x01
    STATUS = 0x02
    LIST_FLIGHTS = 0x03
    READ_PAGES = 0x04
    READ_MEMORY = 0x05
    START = 0x06
    STOP = 0x07
    MARK = 0x08
    SET_CLOCK = 0x09
    GET_CONFIG = 0x0A
    SET_CONFIG = 0x0B
    ERASE_TOKEN = 0x0C
    ERASE = 0x0D
    ABORT = 0x0E
    PING = 0x0F
    SET_BAUD = 0x10
    LIVE = 0x11


class Reply(enum.IntEnum):
    OK = 0x80
    IDENTITY = 0x81
    STATUS = 0x82
    FLIGHTS = 0x83
    PAGE_DATA = 0x84
    READ_DONE = 0x85
    NO_PAGE = 0x86
    MEMORY_DATA = 0x87
    CONFIG = 0x88
    TOKEN = 0x89
    LIVE_FRAME = 0x8A
    PONG = 0x8F
    ERROR = 0xFF


class ErrorCode(enum.IntEnum):
    UNKNOWN = 1
    BAD_ARGS = 2
    BUSY = 3
    BAD_TOKEN = 4
    BAD_CONFIG = 5
    FULL = 6
    NOT_RECORDING = 7
    RECORDING = 8


def type_name(value):
    """'IDENTIFY', 'PAGE_DATA', ... or '0x42' for a type nobody declared."""
    for family in (Cmd, Reply):
        try:
            return family(value).name
        except ValueError:
            pass
    return f"0x{value:02X}"


# Text the device sends: decoded leniently, a stray byte must not break a reply.
AsciiText = c.ExprAdapter(
    c.GreedyBytes,
    lambda obj, ctx: obj.decode("ascii", "replace"),
    lambda obj, ctx: obj.encode("ascii"),
)

Identity = c.Struct(
    "logger_id" / c.Int32ul,
    "protocol" / c.Int8ul,
    "format" / c.Int8ul,
    "n_channels" / c.Int8ul,
    "board" / c.Int8ul,  # 0 unix, 1 rp2
    "memory_size" / c.Int32ul,
    "page_size" / c.Int16ul,
    "ring_first" / c.Int16ul,
    "ring_pages" / c.Int16ul,
    "max_payload" / c.Int16ul,
    "fw_version" / AsciiText,
)

Status = c.Struct(
    "recording" / c.Flag,
    "ring" / c.Flag,
    "full" / c.Flag,
    "clock_set" / c.Flag,
    "flight" / c.Int16ul,
    "n_flights" / c.Int16ul,
    "pages_used" / c.Int16ul,
    "pages_free" / c.Int16ul,
    "next_seq" / c.Int32ul,
    "oldest_seq" / c.Int32ul,
    "frames" / c.Int32ul,
    "dropped" / c.Int32ul,
    "clock_ms" / c.Int64ul,
    "uptime_ms" / c.Int32ul,
)
assert Status.sizeof() == 40

FlightFlags = c.FlagsEnum(c.Int8ul, header=1, ended=2, recording=4)

FlightEntry = c.Struct(
    "flight" / c.Int16ul,
    "flags" / FlightFlags,
    "reserved" / c.Default(c.Int8ul, 0),
    "first_seq" / c.Int32ul,
    "last_seq" / c.Int32ul,
    "n_pages" / c.Int16ul,
    "reserved2" / c.Default(c.Int16ul, 0),
    "frames" / c.Int32ul,
)
assert FlightEntry.sizeof() == 20

Flights = c.PrefixedArray(c.Int16ul, FlightEntry)

ReadPagesArgs = c.Struct("first_seq" / c.Int32ul, "count" / c.Int16ul, "chunk" / c.Int16ul)
ReadMemoryArgs = c.Struct("address" / c.Int32ul, "length" / c.Int32ul, "chunk" / c.Int16ul)
PageData = c.Struct("seq" / c.Int32ul, "offset" / c.Int16ul, "data" / c.GreedyBytes)
NoPage = c.Struct("seq" / c.Int32ul)
MemoryData = c.Struct("address" / c.Int32ul, "data" / c.GreedyBytes)
ReadDone = c.Struct("packets" / c.Int16ul, "pages_missing" / c.Int16ul, "aborted" / c.Flag)
SetBaudArgs = c.Struct("baud" / c.Int32ul)  # OK answers with the same u32

SetClockArgs = c.Struct("unix_ms" / c.Int64ul)
EraseArgs = c.Struct("token" / c.Int32ul, "through_seq" / c.Int32ul)
Token = c.Struct("token" / c.Int32ul)
StartOk = c.Struct("flight" / c.Int16ul)
StopOk = c.Struct("flight" / c.Int16ul, "frames" / c.Int32ul)
MarkOk = c.Struct("frame" / c.Int32ul, "mark" / c.Int16ul)
EraseOk = c.Struct("pages" / c.Int16ul)
Error = c.Struct("code" / c.Int8ul, "message" / AsciiText)

ERASE_ALL = 0xFFFFFFFF
MAX_PING = 64
CHUNK_MIN, CHUNK_MAX = 16, 4096


# --- LIVE (PROTOCOL.md "LIVE") ---------------------------------------------------------
LIVE_FRAME_RATE = 20  # frames a second the logger samples
LIVE_RATES = (1, 2, 4, 5, 10, 20)  # what LIVE accepts (frames pushed a second)
LIVE_TIMEOUT_S = 5.0  # the logger stops the stream after this long without a packet
LIVE_LINE_SHARE = 0.80  # the logger refuses a rate whose packets need more of the line


def unpack12(data, n):
    """n 12-bit samples packed two in three bytes (low byte first), as numpy int16."""
    import numpy as np

    raw = np.frombuffer(bytes(data), np.uint8).astype(np.int16)
    pairs = n // 2
    need = 3 * pairs + (2 if n % 2 else 0)
    if len(raw) < need:
        raise ValueError(f"{len(raw)} bytes hold fewer than {n} 12-bit samples")
    trip = raw[:3 * pairs].reshape(pairs, 3)
    out = np.empty(n, np.int16)
    out[0:2 * pairs:2] = trip[:, 0] | (trip[:, 1] & 0x0F) << 8
    out[1:2 * pairs:2] = trip[:, 1] >> 4 | trip[:, 2] << 4
    if n % 2:
        out[-1] = raw[3 * pairs] | (raw[3 * pairs + 1] & 0x0F) << 8
    return out


def pack12(values):
    """The inverse of unpack12 (tests, and anyone building frames)."""
    v = [int(x) & 0xFFF for x in values]
    out = bytearray()
    for i in range(0, len(v) - 1, 2):
        a, b = v[i], v[i + 1]
        out += bytes((a & 0xFF, a >> 8 | (b & 0x0F) << 4, b >> 4))
    if len(v) % 2:
        out += bytes((v[-1] & 0xFF, v[-1] >> 8))
    return bytes(out)


def live_payload_size(n_channels):
    return 3 + (3 * n_channels + 1) // 2


def live_packet_size(n_channels):
    return PACKET_OVERHEAD + live_payload_size(n_channels)


LiveArgs = c.Struct("rate" / c.Int8ul)  # frames a second; 0 stops the stream
LiveOk = c.Struct("rate" / c.Int8ul, "n_channels" / c.Int8ul,
                  "battery_mv" / c.Int16ul)  # battery 0: the board does not measure it
LiveInfo = c.BitStruct("recording" / c.Flag, "gaps" / c.BitsInteger(7))
LiveFrame = c.Struct(
    "frame" / c.Int16ul,  # low 16 bits of the frame index (flight's, or since LIVE began)
    "info" / LiveInfo,  # gaps: the sampler's dropped-frame count, modulo 128
    "packed" / c.GreedyBytes,  # n_channels samples, 12 bits each: unpack12(packed, n)
)
