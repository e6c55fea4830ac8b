# The LIVE frame stream (docs/PROTOCOL.md "LIVE"): rates, the packed samples, idle and
# recording, what stops it, and that it never costs the recorder a frame.
import struct
from mpytest import run
from ledlfw import live as live_mod
from ledlfw.logger import Logger
from fakeboard import ask, FakeBoard, packet, parse_packets, plain

LIVE = 0x11
LIVE_FRAME = 0x8A


def _logger():
    board = FakeBoard()
    return board, plain(Logger(board))


def _levels(board, tick):
    for i in range(16):
        board.adc.levels[i] = (i * 257 + tick // 10) % 4096


def _run(lg, board, ticks, t0=0, keepalive=False):
    """Oversample ticks with the main loop's work after every frame; with `keepalive`
    the host sends a PING every second, as a live view does."""
    for t in range(t0, t0 + ticks):
        _levels(board, t)
        if keepalive and t % 200 == 0:
            board.uart.inbox.extend(packet(0x0F, t // 200 & 255, b"k"))
        board.ms += 5
        lg.sampler.tick()
        if t % 10 == 9:
            lg.drain()
            lg.server.poll()
    return t0 + ticks


def unpack(payload, n):
    frame, info = struct.unpack_from("<HB", payload)
    out = []
    j = 3
    for i in range(0, n - 1, 2):
        a, b, c = payload[j], payload[j + 1], payload[j + 2]
        out.append(a | (b & 0x0F) << 8)
        out.append(b >> 4 | c << 4)
        j += 3
    if n % 2:
        out.append(payload[j] | payload[j + 1] << 8)
    return frame, info, out


def _frames(board, also=()):
    got = list(also) + parse_packets(board.uart.take())
    return [p for p in got if p[0] == LIVE_FRAME]


def test_live_ok_and_bad_rates():
    board, lg = _logger()
    got = ask(board, lg, LIVE, 3, b"\x14")
    assert got[0][0] == 0x80 and got[0][1] == 3, got
    assert struct.unpack("<BBH", got[0][2]) == (20, 16, 0)
    for bad in (b"\x03", b"\x15", b"", b"\x01\x02"):
        got = ask(board, lg, LIVE, 4, bad)
        assert got[-1][0] == 0xFF and got[-1][2][0] == 2, (bad, got)
    got = ask(board, lg, LIVE, 5, b"\x00")
    assert got[0][0] == 0x80 and got[0][2][0] == 0
    assert lg.server.live is None and not lg.sampler.running


def test_the_line_budget():
    assert live_mod.packet_size(16) == 37
    assert live_mod.fits_line(20, 16, 9600)  # 7400 bit/s of 9600: room for commands
    assert not live_mod.fits_line(20, 16, 4800)
    assert live_mod.fits_line(10, 16, 4800)


def test_idle_frames_carry_the_filtered_samples():
    board, lg = _logger()
    ask(board, lg, LIVE, 7, b"\x05")  # 5 a second: every 4th frame
    assert lg.sampler.running and not lg.recording
    _run(lg, board, 200 * 3)
    got = _frames(board)
    assert 13 <= len(got) <= 15, len(got)
    prev = None
    for ptype, seq, payload in got:
        assert seq == 7 and len(payload) == live_mod.payload_size(16)
        frame, info, values = unpack(payload, 16)
        assert frame % 4 == 0 and info == 0
        if prev is not None:
            assert frame == prev + 4
        prev = frame
        assert all(0 <= v <= 4095 for v in values)
        # the levels move one count per frame: the filter lags them by a fraction
        for i, v in enumerate(values):
            want = (i * 257 + frame) % 4096
            assert abs(v - want) <= 2 or abs(v - want) >= 4090, (i, v, want)
    assert lg.recorder.next_frame == 0  # nothing recorded


def test_odd_channel_count_packs_the_last_sample_alone():
    buf = bytearray(64)
    s = live_mod.Live(1, 20, 3)
    import array
    s.offer(40, array.array("H", [4095, 1, 2748]), 0, True, 130)
    n = s.build()
    ptype, seq, payload = parse_packets(bytes(s.buf[0:n]))[0]
    frame, info, values = unpack(payload, 3)
    assert (ptype, frame, info, values) == (LIVE_FRAME, 40, 0x80 | 2, [4095, 1, 2748])
    del buf


def test_recording_with_live_loses_no_frame_and_records_the_same():
    pages = []
    for with_live in (False, True):
        board, lg = _logger()
        board.uart.tx_room = 8  # a slow UART: packets wait, frames get replaced
        seen = []
        if with_live:
            ask(board, lg, LIVE, 9, b"\x14")
        t = _run(lg, board, 200)
        seen += ask(board, lg, 0x06, 10)  # START
        t = _run(lg, board, 200 * 20, t, keepalive=True)
        seen += ask(board, lg, 0x07, 11)  # STOP
        assert lg.dropped() == 0 and lg.queue.dropped == 0
        assert lg.flight_list()[0][5] == 400
        got = _frames(board, seen)
        if with_live:
            assert got, "no frames"
            infos = [unpack(p[2], 16)[1] for p in got]
            assert any(i & 0x80 for i in infos)  # frames while recording say so
            assert lg.server.live is not None and lg.sampler.running  # idle again
        pages.append(bytes(board.memory.data[2048:2048 * 12]))
    assert pages[0] == pages[1]


def test_a_start_while_live_begins_the_flight_at_frame_zero():
    board, lg = _logger()
    ask(board, lg, LIVE, 9, b"\x14")
    t = _run(lg, board, 205)
    ask(board, lg, 0x06, 10)
    _run(lg, board, 200, t)
    board.uart.take()
    ask(board, lg, 0x07, 11)
    assert lg.flight_list()[0][5] == 20


def test_live_stops_on_read_abort_set_config_and_silence():
    for stop in ("read", "abort", "config", "silence", "zero"):
        board, lg = _logger()
        ask(board, lg, LIVE, 9, b"\x0a")
        _run(lg, board, 200)
        assert _frames(board)
        if stop == "read":
            ask(board, lg, 0x04, 12, struct.pack("<IHH", 0, 1, 0))
        elif stop == "abort":
            ask(board, lg, 0x0E, 12)
        elif stop == "config":
            ask(board, lg, 0x0B, 12, b'{"notes": "x"}')
        elif stop == "zero":
            ask(board, lg, LIVE, 12, b"\x00")
        else:
            _run(lg, board, 200 * 6)  # 6 s without a packet from the host
        board.uart.take()
        _run(lg, board, 200)
        assert not _frames(board), stop
        assert lg.server.live is None and not lg.sampler.running, stop


def test_any_packet_keeps_it_alive():
    board, lg = _logger()
    ask(board, lg, LIVE, 9, b"\x14")
    t = 0
    for second in range(8):
        t = _run(lg, board, 200, t)
        board.uart.inbox.extend(packet(0x0F, 20 + second, b"k"))  # PING
    board.uart.take()
    t = _run(lg, board, 200, t)
    assert len(_frames(board)) >= 18


def test_replies_are_answered_between_frames():
    board, lg = _logger()
    ask(board, lg, LIVE, 9, b"\x14")
    board.uart.tx_room = 48  # 960 bytes a second at one poll a frame
    t = _run(lg, board, 100)
    board.uart.inbox.extend(packet(0x02, 30))  # STATUS
    t = _run(lg, board, 100, t)
    got = parse_packets(board.uart.take())
    assert any(p[0] == 0x82 and p[1] == 30 for p in got), [p[0] for p in got]
    assert any(p[0] == LIVE_FRAME for p in got)


run(globals())
