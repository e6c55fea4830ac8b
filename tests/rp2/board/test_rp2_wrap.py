# Board time across the 2**30 tick wrap (forced: the counters start just before it).
import struct
from mpytest import run
from rp2sim import world
from fakeboard import packet, parse_packets
from rp2harness import board, exchange
from ledlfw.logger import Logger
import time


def test_ticks_wrap_at_2_30_and_diff_across_it():
    b, parts = board()
    world.start_near_wrap(1000)
    t0 = b.ticks_ms()
    assert t0 == (1 << 30) - 1000
    world.advance_us(3000 * 1000)
    t1 = b.ticks_ms()
    assert t1 < t0 and t1 == 2000 and b.ticks_diff(t1, t0) == 3000
    world.start_near_wrap(10, 500)
    u0 = time.ticks_us()
    world.advance_us(1000)
    assert time.ticks_diff(time.ticks_us(), u0) == 1000 and time.ticks_us() == 500


def test_the_logger_clock_runs_on_across_the_wrap():
    b, parts = board()
    world.start_near_wrap(5000)
    lg = Logger(b)
    lg.set_clock(1765600000000)
    b.start_timer(200, lg.sampler.tick)
    lg.start()
    before = lg.now_ms()
    for i in range(2000):  # 10 s, the wrap in the middle
        world.advance_us(5000)
        if i % 10 == 9:
            lg.drain()
    after = lg.now_ms()
    flight, frames = lg.stop()
    assert after - before >= 10000 and after - before < 10100, after - before
    assert 200 <= frames <= 202 and lg.sampler.gaps == 0
    assert b.ticks_ms() < 10000  # wrapped


def _token(lg, port, seq):
    out = parse_packets(exchange(lg, port, packet(0x0C, seq)))
    assert out and out[-1][0] == 0x89, out
    return struct.unpack("<I", out[-1][2])[0]


def _erase(lg, port, seq, token):
    out = parse_packets(exchange(lg, port, packet(0x0D, seq, struct.pack("<II", token, 0))))
    return out[-1]


def test_an_erase_token_expires_by_its_age_across_the_wrap():
    b, parts = board()
    world.start_near_wrap(10000)
    lg = Logger(b)
    token = _token(lg, parts.port, 1)
    world.advance_us(20 * 1000000)  # 20 s later, past the wrap: still fresh (30 s life)
    assert b.ticks_ms() < 20000
    reply = _erase(lg, parts.port, 2, token)
    assert reply[0] != 0xFF, reply
    world.start_near_wrap(10000)
    token = _token(lg, parts.port, 3)
    world.advance_us(31 * 1000000)  # 31 s: too old, even though the ticks went round
    reply = _erase(lg, parts.port, 4, token)
    assert reply[0] == 0xFF and reply[2][0] == 4, reply


run(globals())
