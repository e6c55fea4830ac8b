"""Checking one ring page or the configuration area (docs/FORMAT.md).

A page is EMPTY (no magic), DAMAGED (magic but no usable commit) or VALID. Its content
is what its newest valid commit slot covers; bytes beyond that are ignored.
"""
import dataclasses
import enum
import json
from typing import NamedTuple

import construct as c

from .. import formats as f
from .arice import CREDIT_BITS, ENC_ARICE, SAMPLE_BITS, stream_bytes
from .codec import ENC_RICE, decode_cached
from ..errors import FormatError

# Compiled parsers: the same declarations, ~10x faster for the 255 pages of a dump.
_header = f.PageHeader.compile()
_slot = f.CommitSlot.compile()
_event = f.Event.compile()
_config_header = f.ConfigSlotHeader.compile()


class PageStatus(enum.Enum):
    EMPTY = "empty"
    DAMAGED = "damaged"
    VALID = "valid"


class Event(NamedTuple):
    frame: int
    kind: int  # formats.EventKind
    source: int
    value: int


@dataclasses.dataclass(frozen=True)
class PageInfo:
    """One checked page. For a DAMAGED page the header fields are unverified claims."""

    status: PageStatus
    seq: int = 0
    flight: int = 0
    kind: int = 0
    encoding: int = 0
    n_channels: int = 0
    logger_id: int = 0
    first_frame: int = 0
    n_frames: int = 0
    events: tuple = ()
    payload: bytes = b""  # encoding 3: with the stream's tail byte appended
    commit: int = -1
    problem: str = ""
    payload_bits: int = 0  # encoding 3: the stream's length in bits


    @property
    def valid(self):
        return self.status is PageStatus.VALID

    def has_event(self, kind):
        return any(e.kind == kind for e in self.events)


def _is_stream_page(raw):
    """An encoding-3 data page: its stream may go on into unused event slots."""
    return raw[5] == f.PageKind.DATA and raw[6] == ENC_ARICE


def _slot_is_valid(raw, offset, slot, stream):
    if slot.n_events > f.N_EVENT_SLOTS:
        return False
    room = f.PAYLOAD_SIZE
    covered = slot.payload_len
    if stream:  # the slots the events leave; the tail's byte needs room too
        room += f.EVENT_SIZE * (f.N_EVENT_SLOTS - slot.n_events)
        covered += (slot.reserved & 0xFF) > 0
    if covered > room:
        return False
    events_end = f.EVENTS_OFFSET + f.EVENT_SIZE * slot.n_events
    if stream:
        payload = stream_bytes(raw, slot.payload_len)
    else:
        payload = raw[f.HEADER_SIZE : f.HEADER_SIZE + slot.payload_len]
    crc = f.crc32(
        raw[: f.PAGE_HEADER_SIZE],
        raw[offset : offset + 8],
        raw[f.EVENTS_OFFSET : events_end],
        payload,
    )
    return crc == slot.crc


def newest_slot(raw):
    """The newest valid commit slot of a page (FORMAT.md rule), or None."""
    offsets = (f.SLOT_A_OFFSET, f.SLOT_B_OFFSET)
    slots = [_slot.parse(raw[o : o + f.SLOT_SIZE]) for o in offsets]
    stream = _is_stream_page(raw)
    valid = [s for o, s in zip(offsets, slots) if _slot_is_valid(raw, o, s, stream)]
    if len(valid) < 2:
        return valid[0] if valid else None
    a, b = valid
    if b.commit == (a.commit + 1) % 256:
        return b
    if a.commit == (b.commit + 1) % 256:
        return a
    # Not consecutive: cannot come from the firmware's alternation; keep the fuller one.
    return max(valid, key=lambda s: (s.payload_len, s.n_events))


def slots_intact(raw):
    """False when a commit slot holds something but fails its CRC: the page may have
    held more than its newest valid commit covers (used on salvaged dump pages)."""
    stream = _is_stream_page(raw)
    for offset in (f.SLOT_A_OFFSET, f.SLOT_B_OFFSET):
        blob = bytes(raw[offset : offset + f.SLOT_SIZE])
        if blob in (bytes(f.SLOT_SIZE), b"\xff" * f.SLOT_SIZE):
            continue
        if not _slot_is_valid(raw, offset, _slot.parse(blob), stream):
            return False
    return True


def _content_problem(header, slot, raw):
    if header.version != f.FORMAT_VERSION:
        return f"format version {header.version}"
    if header.kind == f.PageKind.DATA and header.encoding == f.Encoding.PLAIN:
        if slot.payload_len != 2 * header.n_channels * slot.n_frames:
            return "payload_len does not match n_frames"
    elif header.kind == f.PageKind.DATA and header.encoding == ENC_RICE:
        return _compressed_problem(raw, header, slot)
    elif header.kind == f.PageKind.DATA and header.encoding == ENC_ARICE:
        return _stream_problem(header, slot)
    elif header.kind not in (f.PageKind.HEADER, f.PageKind.DATA):
        return f"unknown page kind {header.kind}"
    return ""


def _compressed_problem(raw, header, slot):
    payload = raw[f.HEADER_SIZE : f.HEADER_SIZE + slot.payload_len]
    try:
        decode_cached(payload, slot.n_frames, header.n_channels)
    except FormatError as exc:
        return str(exc)
    return ""


def _stream_problem(header, slot):
    """Encoding 3: what can be checked without decoding (the flight decoder decodes the
    pages of a dump together and reports a stream that does not hold its frames)."""
    tail_bits, bits = slot.reserved & 0xFF, 8 * slot.payload_len + (slot.reserved & 0xFF)
    frame = SAMPLE_BITS * header.n_channels
    if tail_bits > 7:
        return f"tail of {tail_bits} bits"
    if slot.n_frames == 0:
        return "payload without frames" if bits else ""
    if bits < frame or bits > frame * slot.n_frames + CREDIT_BITS + SAMPLE_BITS:
        return "payload_len does not match n_frames"
    return ""


def _tail(slot):
    """Encoding 3: (bytes to append to the payload, stream bits)."""
    tail_bits, tail = slot.reserved & 0xFF, slot.reserved >> 8
    return (bytes([tail]) if tail_bits else b""), 8 * slot.payload_len + tail_bits


def check_page(raw):
    """Check one 2048-byte page; returns a PageInfo."""
    if len(raw) != f.PAGE_SIZE:
        raise FormatError(f"a page is {f.PAGE_SIZE} bytes, got {len(raw)}")
    raw = bytes(raw)
    if raw[:4] != f.PAGE_MAGIC:
        return PageInfo(PageStatus.EMPTY)
    header = _header.parse(raw[: f.PAGE_HEADER_SIZE])
    claims = dict(
        seq=header.seq,
        flight=header.flight,
        kind=header.kind,
        encoding=header.encoding,
        n_channels=header.n_channels,
        logger_id=header.logger_id,
        first_frame=header.first_frame,
    )
    slot = newest_slot(raw)
    if slot is None:
        return PageInfo(PageStatus.DAMAGED, problem="no valid commit slot", **claims)
    problem = _content_problem(header, slot, raw)
    if problem:
        return PageInfo(PageStatus.DAMAGED, problem=problem, **claims)
    events = tuple(
        Event(*_event_fields(raw, i)) for i in range(slot.n_events)
    )
    payload = raw[f.HEADER_SIZE : f.HEADER_SIZE + slot.payload_len]
    bits = 8 * len(payload)
    if header.kind == f.PageKind.DATA and header.encoding == ENC_ARICE:
        tail, bits = _tail(slot)
        payload = stream_bytes(raw, slot.payload_len) + tail
    return PageInfo(
        PageStatus.VALID, n_frames=slot.n_frames, events=events, payload=payload,
        commit=slot.commit, payload_bits=bits, **claims,
    )


def _event_fields(raw, index):
    start = f.EVENTS_OFFSET + f.EVENT_SIZE * index
    e = _event.parse(raw[start : start + f.EVENT_SIZE])
    return e.frame, e.kind, e.source, e.value


def header_json(page):
    """The JSON object of a valid flight header page; FormatError if it is not one."""
    try:
        obj = json.loads(page.payload.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise FormatError(f"flight {page.flight}: header page is not JSON ({exc})") from None
    if not isinstance(obj, dict):
        raise FormatError(f"flight {page.flight}: header JSON is not an object")
    return obj


def check_config_area(area):
    """The configuration (dict) from the 2048-byte config area, or None if no valid slot.

    The valid slot with the highest generation wins (FORMAT.md "Configuration area").
    """
    best = None
    for start in range(0, min(len(area), 2 * f.CONFIG_SLOT_SIZE), f.CONFIG_SLOT_SIZE):
        slot = bytes(area[start : start + f.CONFIG_SLOT_SIZE])
        parsed = _config_slot(slot)
        if parsed and (best is None or parsed[0] > best[0]):
            best = parsed
    return best[1] if best else None


def _config_slot(slot):
    try:
        h = _config_header.parse(slot[: f.CONFIG_HEADER_SIZE])
    except c.ConstructError:
        return None
    if h.length > f.CONFIG_JSON_MAX:
        return None
    text = slot[f.CONFIG_HEADER_SIZE : f.CONFIG_HEADER_SIZE + h.length]
    if f.crc32(slot[:12], text) != h.crc:
        return None
    try:
        return h.generation, json.loads(text.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError):
        return None
