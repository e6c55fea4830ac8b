# The command protocol end to end inside the firmware: every command, malformed input,
# erase guarding, and streaming while recording.
import json
import random
import struct
from mpytest import run
from ledlfw.logger import Logger
from ledlfw.ring import page_address
from fakeboard import ask, FakeBoard, run_ticks, packet, parse_packets, plain


def _logger():
    board = FakeBoard()
    return board, plain(Logger(board))


def _ask(board, lg, ptype, seq=1, payload=b""):
    return ask(board, lg, ptype, seq, payload)


def _one(board, lg, ptype, payload=b"", seq=1):
    got = _ask(board, lg, ptype, seq, payload)
    assert len(got) == 1, got
    assert got[0][1] == seq
    return got[0][0], got[0][2]


def _error_code(reply):
    assert reply[0] == 0xFF, reply
    return reply[1][0]


def _with_flight(seconds=10):
    board, lg = _logger()
    lg.start()
    run_ticks(lg, board, seconds * 200)
    lg.stop()
    return board, lg


def test_identify():
    board, lg = _logger()
    t, p = _one(board, lg, 0x01)
    assert t == 0x81
    fields = struct.unpack("<IBBBBIHHHH", p[:20])
    assert fields == (0x12345678, 1, 1, 16, 0, 524288, 2048, 1, 255, 4112), fields
    assert p[20:] == b"0.1.0"


def test_status_and_list_flights():
    board, lg = _with_flight()
    t, p = _one(board, lg, 0x02)
    assert t == 0x82 and len(p) == 40
    f = struct.unpack("<BBBBHHHHIIIIQI", p)
    assert f[0:4] == (0, 1, 0, 0) and f[4:8] == (1, 1, 5, 250)
    assert f[8:12] == (5, 0, 200, 0), f
    t, p = _one(board, lg, 0x03)
    assert t == 0x83 and struct.unpack("<H", p[:2])[0] == 1
    assert struct.unpack("<HBBIIHHI", p[2:22]) == (1, 3, 0, 0, 4, 5, 0, 200)


def test_list_flights_pages_through_many_flights():
    board, lg = _logger()
    for _ in range(140):  # header-only flights, as power cuts right after START leave
        lg.start()
        lg.sampler.end()
        lg.recording = False
    t, p = _one(board, lg, 0x03)
    assert struct.unpack("<H", p[:2]) == (128,) and len(p) == 2 + 20 * 128
    t, p = _one(board, lg, 0x03, struct.pack("<H", 128))
    assert struct.unpack("<H", p[:2]) == (12,)
    assert struct.unpack("<HBBIIHHI", p[2:22])[0] == 129
    assert _error_code(_one(board, lg, 0x03, b"x")) == 2


def test_read_pages_streams_memory_bytes_and_no_page():
    board, lg = _with_flight()
    got = _ask(board, lg, 0x04, 7, struct.pack("<IHH", 3, 4, 512))
    assert all(seq == 7 for _t, seq, _p in got)
    data = {}
    nopage = []
    for t, _s, p in got[:-1]:
        if t == 0x84:
            seq, off = struct.unpack("<IH", p[:6])
            data.setdefault(seq, bytearray(2048))[off:off + len(p) - 6] = p[6:]
            assert len(p) - 6 == 512
        else:
            assert t == 0x86
            nopage.append(struct.unpack("<I", p)[0])
    assert sorted(data) == [3, 4] and nopage == [5, 6]
    for seq, page in data.items():
        a = page_address(seq)
        assert page == board.memory.data[a:a + 2048]
    t, _s, p = got[-1]
    assert t == 0x85 and struct.unpack("<HHB", p) == (10, 2, 0)


def test_read_memory_and_range_checks():
    board, lg = _with_flight()
    got = _ask(board, lg, 0x05, 2, struct.pack("<IIH", 100, 3000, 2000))
    assert [t for t, _s, _p in got] == [0x87, 0x87, 0x85]
    assert [struct.unpack("<I", p[:4])[0] for _t, _s, p in got[:2]] == [100, 2100]
    blob = got[0][2][4:] + got[1][2][4:]
    assert blob == board.memory.data[100:3100]
    assert len(_ask(board, lg, 0x05, 3, struct.pack("<IIH", 0, 5000, 0))) == 3  # 4096 + rest
    assert _error_code(_one(board, lg, 0x05, struct.pack("<IIH", 524000, 1000, 0))) == 2
    assert _error_code(_one(board, lg, 0x04, struct.pack("<IHH", 0, 1, 8))) == 2


def test_start_stop_mark_and_their_errors():
    board, lg = _logger()
    assert _error_code(_one(board, lg, 0x07)) == 7
    assert _error_code(_one(board, lg, 0x08)) == 7
    t, p = _one(board, lg, 0x06)
    assert t == 0x80 and struct.unpack("<H", p) == (1,)
    assert _error_code(_one(board, lg, 0x06)) == 8
    run_ticks(lg, board, 100)
    t, p = _one(board, lg, 0x08)
    assert struct.unpack("<IH", p) == (10, 1)
    run_ticks(lg, board, 100)
    t, p = _one(board, lg, 0x07)
    assert t == 0x80 and struct.unpack("<HI", p) == (1, 20)


def test_set_clock_goes_into_the_flight_header():
    board, lg = _logger()
    assert _one(board, lg, 0x09, struct.pack("<Q", 1765600000250)) == (0x80, b"")
    board.ms += 1000
    _one(board, lg, 0x06)
    page = bytearray(2048)
    board.memory.read(page_address(0), page)
    n = struct.unpack_from("<H", page, 24 + 2)[0]
    header = json.loads(bytes(page[128:128 + n]))
    assert b'"start_time":1765600001.250' in bytes(page[128:128 + n])
    assert abs(header["filter"]["cutoff_hz"] - 4.979) < 0.001


def test_get_and_set_config():
    board, lg = _logger()
    t, p = _one(board, lg, 0x0A)
    cfg = json.loads(p)
    assert t == 0x88 and cfg["channels"][5]["axis"] == "x"
    change = {"channels": [None, None, None, None, {"axis": "y"}], "notes": "towed glide"}
    t, p = _one(board, lg, 0x0B, json.dumps(change).encode())
    assert t == 0x88 and json.loads(p)["channels"][4]["axis"] == "y"
    # survives a restart
    lg2 = Logger(FakeBoard(board.memory))
    assert lg2.config["channels"][4]["axis"] == "y" and lg2.config["notes"] == "towed glide"
    assert lg2.config["channels"][4]["desc"] == "Rate gyro 1 (rotatable mount)"
    for bad in (b"{", b"[1]", b'{"ring": 3}', b'{"channels": [{"input": 99}]}',
                b'{"nonsense": 1}', b'{"notes": "' + b"x" * 300 + b'"}'):
        assert _error_code(_one(board, lg, 0x0B, bad)) == 5, bad
    _one(board, lg, 0x06)
    assert _error_code(_one(board, lg, 0x0B, b'{"ring": false}')) == 3


def test_a_flight_after_set_config_is_sampled_by_the_timer():
    board, lg = _logger()
    lg.start_timer()
    _one(board, lg, 0x0B, b'{"notes": "second sortie", "commit_frames": 5}')
    _one(board, lg, 0x06)
    for i in range(400):  # the board's timer fires; the main loop drains
        board.ms += 5
        board.timer()
        if i % 10 == 9:
            lg.drain()
    flight, frames = struct.unpack("<HI", _one(board, lg, 0x07)[1])
    assert frames == 40, frames


def test_erase_needs_the_current_token_once():
    board, lg = _with_flight()
    before = bytes(board.memory.data)
    assert _error_code(_one(board, lg, 0x0D, struct.pack("<II", 0, 0xFFFFFFFF))) == 4
    t, p = _one(board, lg, 0x0C)
    token = struct.unpack("<I", p)[0]
    assert _error_code(_one(board, lg, 0x0D, struct.pack("<II", token ^ 1, 0xFFFFFFFF))) == 4
    assert _error_code(_one(board, lg, 0x0D, struct.pack("<II", token, 0xFFFFFFFF))) == 4
    assert bytes(board.memory.data[2048:]) == before[2048:]  # nothing erased
    token = struct.unpack("<I", _one(board, lg, 0x0C)[1])[0]
    board.ms += 31000  # expired
    assert _error_code(_one(board, lg, 0x0D, struct.pack("<II", token, 0xFFFFFFFF))) == 4
    token = struct.unpack("<I", _one(board, lg, 0x0C)[1])[0]
    t, p = _one(board, lg, 0x0D, struct.pack("<II", token, 0xFFFFFFFF))
    assert t == 0x80 and struct.unpack("<H", p) == (5,)
    assert lg.ring.used() == 0


def test_ping_abort_unknown_and_bad_lengths():
    board, lg = _logger()
    assert _one(board, lg, 0x0F, b"hello") == (0x8F, b"hello")
    assert _error_code(_one(board, lg, 0x0F, bytes(65))) == 2
    assert _error_code(_one(board, lg, 0x42)) == 1
    assert _error_code(_one(board, lg, 0x01, b"x")) == 2
    assert _error_code(_one(board, lg, 0x04, b"abc")) == 2
    assert _one(board, lg, 0x0E) == (0x80, b"")


def test_bad_crc_gets_no_reply_and_the_next_packet_is_answered():
    board, lg = _logger()
    bad = bytearray(packet(0x01, 1))
    bad[-1] ^= 0xFF
    board.uart.inbox.extend(bad)
    got = _ask(board, lg, 0x0F, 2, b"ok")
    assert got == [(0x8F, 2, b"ok")], got


def test_a_byte_lost_mid_packet():
    board, lg = _logger()
    whole = packet(0x0F, 1, b"abcdef")
    lost = whole[:8] + whole[9:]
    board.uart.inbox.extend(lost)
    for _ in range(10):
        lg.server.poll()
    board.ms += 300  # the line goes quiet: the partial packet is dropped
    lg.server.poll()
    got = _ask(board, lg, 0x0F, 2, b"next")
    assert got == [(0x8F, 2, b"next")], got


def test_random_bytes_never_crash_or_change_memory():
    board, lg = _with_flight()
    before = bytes(board.memory.data)
    random.seed(3)
    for round_ in range(200):
        junk = bytearray(random.getrandbits(8) for _ in range(random.getrandbits(7)))
        if round_ % 3 == 0:  # a sync and a header now and then, to reach deeper code
            junk[0:2] = b"\xeb\x90"
        board.uart.inbox.extend(junk)
        board.uart.inbox.extend(packet(0x0F, round_ & 255, b"p"))
        for _ in range(20):
            lg.server.poll()
        board.ms += 300
        lg.server.poll()
    board.uart.take()
    assert bytes(board.memory.data) == before
    assert _one(board, lg, 0x0F, b"alive") == (0x8F, b"alive")


def test_oversized_length_resyncs():
    board, lg = _logger()
    board.uart.inbox.extend(b"\xeb\x90\x01\x01\xff\xff")
    got = _ask(board, lg, 0x0F, 9, b"z")
    assert got == [(0x8F, 9, b"z")], got


def test_streaming_while_recording_misses_no_frame():
    board, lg = _logger()
    lg.start()
    run_ticks(lg, board, 20 * 200)
    board.uart.tx_room = 12  # a slow UART: each poll moves only a few bytes
    board.uart.inbox.extend(packet(0x04, 1, struct.pack("<IHH", 0, 10, 0)))
    for i in range(200 * 30):
        board.ms += 5
        lg.sampler.tick()
        if i % 10 == 9:
            lg.drain()
            lg.server.poll()
    lg.stop()
    assert lg.dropped() == 0 and lg.queue.dropped == 0
    assert lg.flight_list()[0][5] == 200 * 50 // 10
    got = parse_packets(board.uart.take())
    assert got and got[0][0] == 0x84


run(globals())
