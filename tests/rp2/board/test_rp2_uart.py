# UART0: 9600 8N1 on GP0/GP1, non-blocking writes into its 256-byte buffer.
from mpytest import run
from rp2sim import world
from fakeboard import packet, parse_packets
from rp2harness import board, exchange
from ledlfw.logger import Logger


def test_uart0_is_9600_8n1_on_gp0_gp1_and_never_waits():
    b, parts = board()
    u = b.uart.u
    assert (u.id, u.baudrate, u.bits, u.parity, u.stop) == (0, 9600, 8, None, 1)
    assert (u.tx_pin, u.rx_pin, u.txbuf, u.timeout, u.timeout_char) == (0, 1, 256, 0, 0)


def test_a_long_write_takes_what_fits_in_small_chunks():
    b, parts = board()
    n = b.uart.write(bytes(1000))
    assert n == 256 and b.uart.u.largest_write <= 16
    assert b.uart.write(b"more") == 0  # full: 0, not None
    world.advance_us(10 * 1000000 // 960 + 1)  # ten byte times
    assert b.uart.write(bytes(100)) == 10


def test_nothing_to_read_is_zero():
    b, parts = board()
    assert b.uart.readinto(bytearray(8)) == 0 and b.uart.any() == 0


def test_the_logger_answers_over_uart0():
    b, parts = board()
    lg = Logger(b)
    out = exchange(lg, parts.port, packet(0x0F, 7, b"hello"))
    got = parse_packets(out)
    assert got and got[0][0] == 0x8F and got[0][1] == 7, got


run(globals())
