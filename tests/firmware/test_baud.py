# SET_BAUD (PROTOCOL.md): OK at the old speed, switch once it is out, probation at the
# new speed, fallback to 9600, and the idle fallback of a logger a host left behind.
import struct
from mpytest import run
from ledlfw.logger import Logger
from fakeboard import ask, FakeBoard, FakeUart, packet, parse_packets


class BaudUart(FakeUart):
    """A FakeUart that records speed changes and what was sent at each speed."""

    def __init__(self):
        super().__init__()
        self.baud = 9600
        self.changes = []
        self.sent_at = []  # (baud, bytes) in order

    def set_baud(self, baud):
        self.changes.append(baud)
        self.baud = baud

    def write(self, data):
        n = super().write(data)
        self.sent_at.append((self.baud, bytes(data[0:n])))
        return n


def _logger():
    board = FakeBoard()
    board.uart = BaudUart()
    return board, Logger(board)


def _ask(board, lg, ptype, seq=1, payload=b""):
    return ask(board, lg, ptype, seq, payload, polls=200)


def _set(board, lg, baud, seq=1):
    return _ask(board, lg, 0x10, seq, struct.pack("<I", baud))


def test_ok_at_the_old_speed_then_switch():
    board, lg = _logger()
    got = _set(board, lg, 115200)
    assert got == [(0x80, 1, struct.pack("<I", 115200))], got
    lg.server.poll()
    assert board.uart.changes == [115200]
    assert all(b == 9600 for b, _d in board.uart.sent_at)  # the OK left at 9600
    assert lg.server.baud == 115200 and lg.server.probation


def test_a_good_packet_ends_probation_and_the_speed_stays():
    board, lg = _logger()
    _set(board, lg, 115200)
    lg.server.poll()
    board.ms += 500
    assert _ask(board, lg, 0x0F, 2, b"probe") == [(0x8F, 2, b"probe")]
    assert not lg.server.probation
    board.ms += 5000
    lg.server.poll()
    assert board.uart.changes == [115200]
    assert board.uart.sent_at[-1][0] == 115200


def test_no_packet_at_the_new_speed_reverts_to_9600():
    board, lg = _logger()
    _set(board, lg, 57600)
    lg.server.poll()
    board.ms += 1900
    lg.server.poll()
    assert board.uart.changes == [57600]
    board.ms += 200  # 2.1 s after the switch
    lg.server.poll()
    assert board.uart.changes == [57600, 9600] and lg.server.baud == 9600
    assert _ask(board, lg, 0x0F, 3, b"back") == [(0x8F, 3, b"back")]


def test_garbage_does_not_end_probation():
    board, lg = _logger()
    _set(board, lg, 115200)
    lg.server.poll()
    bad = bytearray(packet(0x0F, 4, b"x"))
    bad[-1] ^= 1
    board.uart.inbox.extend(b"\x00\xff\x13" + bad)
    for _ in range(5):
        lg.server.poll()
    assert lg.server.probation
    board.ms += 2100
    lg.server.poll()
    assert board.uart.changes == [115200, 9600]


def test_unknown_speeds_and_bad_lengths_are_refused():
    board, lg = _logger()
    for baud in (0, 300, 19200, 1000000):
        got = _set(board, lg, baud)
        assert got[0][0] == 0xFF and got[0][2][0] == 2, (baud, got)
    got = _ask(board, lg, 0x10, 1, b"\x00\x96")
    assert got[0][0] == 0xFF and got[0][2][0] == 2
    assert board.uart.changes == []


def test_a_board_without_set_baud_refuses():
    board = FakeBoard()  # its plain FakeUart cannot change speed
    lg = Logger(board)
    board.uart.inbox.extend(packet(0x10, 1, struct.pack("<I", 115200)))
    for _ in range(10):
        lg.server.poll()
    got = parse_packets(board.uart.take())
    assert got[0][0] == 0xFF and got[0][2][0] == 2


def test_set_baud_ends_a_running_stream():
    board, lg = _logger()
    board.uart.tx_room = 64  # a slow UART: the stream is still running
    board.uart.inbox.extend(packet(0x05, 1, struct.pack("<IIH", 0, 65536, 0)))
    for _ in range(5):
        lg.server.poll()
    assert lg.server.stream is not None
    board.uart.inbox.extend(packet(0x10, 2, struct.pack("<I", 115200)))
    for _ in range(400):
        lg.server.poll()
    assert lg.server.stream is None and board.uart.changes == [115200]
    replies = [p for p in parse_packets(board.uart.take()) if p[1] == 2]
    assert replies == [(0x80, 2, struct.pack("<I", 115200))]


def test_back_to_9600_has_no_probation():
    board, lg = _logger()
    _set(board, lg, 115200)
    lg.server.poll()
    _set(board, lg, 9600, seq=5)
    lg.server.poll()
    assert board.uart.changes == [115200, 9600] and not lg.server.probation
    board.ms += 100000
    lg.server.poll()
    assert board.uart.changes == [115200, 9600]


def test_a_host_that_went_away_leaves_the_logger_at_9600_after_a_minute():
    board, lg = _logger()
    _set(board, lg, 115200)
    lg.server.poll()
    _ask(board, lg, 0x0F, 2, b"ok")
    board.ms += 59000
    lg.server.poll()
    assert lg.server.baud == 115200
    board.ms += 2000
    lg.server.poll()
    assert lg.server.baud == 9600 and board.uart.changes == [115200, 9600]


def test_a_long_stream_is_not_idle():
    board, lg = _logger()
    _set(board, lg, 115200)
    lg.server.poll()
    _ask(board, lg, 0x0F, 2, b"ok")
    board.uart.tx_room = 16
    board.uart.inbox.extend(packet(0x05, 3, struct.pack("<IIH", 0, 4096, 0)))
    for _ in range(100):  # 100 s of streaming, no command from the host
        board.ms += 1000
        lg.server.poll()
    assert lg.server.baud == 115200


run(globals())
