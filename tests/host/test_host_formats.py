"""Round trips of every layout in ledl.formats, and the constants of FORMAT.md."""
import struct

import construct as c
import pytest

from ledl import formats as f


def test_constants_match_the_format():
    assert (f.MEMORY_SIZE, f.PAGE_SIZE, f.RING_FIRST, f.RING_PAGES) == (524288, 2048, 1, 255)
    assert (f.HEADER_SIZE, f.PAYLOAD_SIZE, f.MAX_PAYLOAD) == (128, 1920, 4112)
    assert f.page_address(0) == 2048
    assert f.page_address(254) == 2048 * 255
    assert f.page_address(255) == 2048  # wraps onto page index 1
    assert f.frames_per_page(16) == 60


def test_crc_is_zlib():
    assert f.crc32(b"123456789") == 0xCBF43926
    assert f.crc32(b"1234", b"56789") == 0xCBF43926


ROUND_TRIPS = [
    (f.PageHeader, dict(version=1, kind=2, encoding=1, n_channels=16, logger_id=7, flight=3,
                        reserved=0, seq=99, first_frame=600), 24),
    (f.CommitSlot, dict(n_frames=60, payload_len=1920, n_events=2, commit=5, reserved=0,
                        crc=0xDEADBEEF), 12),
    (f.Event, dict(frame=12, kind=1, source=2, value=1), 8),
    (f.ConfigSlotHeader, dict(version=1, reserved=0, length=10, generation=4, crc=1), 16),
    (f.DumpHeader, dict(version=1, page_size=2048, logger_id=5), 16),
    (f.RecordHeader, dict(address=4096, length=2048, status=0, reserved=b"\0\0\0"), 16),
    (f.PacketHeader, dict(type=0x81, seq=9, length=300), 6),
    (f.Identity, dict(logger_id=1, protocol=1, format=1, n_channels=16, board=0,
                      memory_size=524288, page_size=2048, ring_first=1, ring_pages=255,
                      max_payload=4112, fw_version="0.1.0"), None),
    (f.Status, dict(recording=True, ring=True, full=False, clock_set=True, flight=3,
                    n_flights=2, pages_used=10, pages_free=245, next_seq=11, oldest_seq=1,
                    frames=600, dropped=0, clock_ms=1765600000250, uptime_ms=1000), 40),
    (f.ReadPagesArgs, dict(first_seq=10, count=5, chunk=512), 8),
    (f.ReadMemoryArgs, dict(address=0, length=2048, chunk=0), 10),
    (f.PageData, dict(seq=10, offset=512, data=b"abc"), None),
    (f.NoPage, dict(seq=10), 4),
    (f.MemoryData, dict(address=2048, data=b"xyz"), None),
    (f.ReadDone, dict(packets=10, pages_missing=1, aborted=False), 5),
    (f.SetClockArgs, dict(unix_ms=1765600000250), 8),
    (f.EraseArgs, dict(token=0x1234, through_seq=f.ERASE_ALL), 8),
    (f.Token, dict(token=77), 4),
    (f.StartOk, dict(flight=4), 2),
    (f.StopOk, dict(flight=4, frames=1200), 6),
    (f.MarkOk, dict(frame=300, mark=2), 6),
    (f.EraseOk, dict(pages=255), 2),
    (f.Error, dict(code=3, message="recording"), None),
]


@pytest.mark.parametrize("struct_, value, size", ROUND_TRIPS,
                         ids=[str(i) for i in range(len(ROUND_TRIPS))])
def test_round_trip(struct_, value, size):
    blob = struct_.build(value)
    if size is not None:
        assert len(blob) == size
    parsed = struct_.parse(blob)
    for key, expected in value.items():
        assert parsed[key] == expected
    assert struct_.build(parsed) == blob


def test_identity_layout_matches_protocol():
    blob = struct.pack("<IBBBBIHHHH", 0x12345678, 1, 1, 16, 1, 524288, 2048, 1, 255, 4112)
    ident = f.Identity.parse(blob + b"0.1.0")
    assert ident.logger_id == 0x12345678 and ident.board == 1 and ident.fw_version == "0.1.0"


def test_flights_entries():
    entries = [dict(flight=1, flags=dict(header=True, ended=True, recording=False), reserved=0,
                    first_seq=10, last_seq=13, n_pages=4, reserved2=0, frames=150)]
    blob = f.Flights.build(entries)
    assert len(blob) == 2 + 20
    assert blob[2:5] == struct.pack("<HB", 1, 3)
    (entry,) = f.Flights.parse(blob)
    assert entry.flags.header and entry.flags.ended and not entry.flags.recording


def test_error_message_tolerates_non_ascii():
    assert f.Error.parse(b"\x02bad\xff").message.startswith("bad")


def test_wrong_magic_is_rejected():
    with pytest.raises(c.ConstError):
        f.DumpHeader.parse(b"NOTADUMP" + bytes(8))


def test_type_names():
    assert f.type_name(0x04) == "READ_PAGES"
    assert f.type_name(0xFF) == "ERROR"
    assert f.type_name(0x42) == "0x42"
