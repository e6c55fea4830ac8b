# Stand-in for `time` on the simulated Pico: ticks from rp2sim's clock, wrapping at
# 2**30 as on the board (the unix port's own ticks practically never wrap), sleeps
# that advance simulated time (or wait scaled real time) and fire timers on the way.
# The real module stays reachable as `utime`.
from rp2sim import world, TICKS_MASK, TICKS_HALF
import utime as _utime


def ticks_ms():
    world.poll()
    return world.ticks_ms()


def ticks_us():
    world.poll()
    return world.ticks_us()


def ticks_cpu():
    return ticks_us()


def ticks_add(ticks, delta):
    return (ticks + delta) & TICKS_MASK


def ticks_diff(a, b):
    return ((a - b + TICKS_HALF) & TICKS_MASK) - TICKS_HALF


def sleep_us(us):
    world.sleep_us(us)


def sleep_ms(ms):
    world.sleep_us(ms * 1000)


def sleep(s):
    world.sleep_us(int(s * 1000000))


def time():
    return _utime.time()


def time_ns():
    return _utime.time_ns()


def gmtime(secs=None):
    return _utime.gmtime(secs)


def localtime(secs=None):
    return _utime.localtime(secs)


def mktime(t):
    return _utime.mktime(t)
