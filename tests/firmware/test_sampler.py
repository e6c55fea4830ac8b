# The 20 Hz frame path: exact frame indices, gaps, and no allocation in the timer callback.
import micropython
from mpytest import run
from ledlfw.framequeue import FrameQueue
from ledlfw.sampler import Sampler
from fakeboard import FakeAdc


def _sampler(depth=40):
    adc = FakeAdc()
    q = FrameQueue(16, depth)
    s = Sampler(adc, range(16), 10, q)
    return adc, q, s


def _frames(q):
    out = []
    while True:
        slot = q.pop()
        if slot < 0:
            return out
        out.append((q.frame[slot], q.samples[slot * 16]))
        q.release()


def test_one_frame_every_ten_ticks_from_the_first_tick():
    adc, q, s = _sampler()
    s.begin()
    for _ in range(101):
        s.tick()
    assert [f for f, _ in _frames(q)] == list(range(11))


def test_timer_callback_allocates_nothing():
    adc, q, s = _sampler()
    s.begin()
    tick = s.tick
    tick()  # first tick initialises the filter
    micropython.heap_lock()
    try:
        for _ in range(1000):
            tick()
            if len(q) > 30:
                q.clear()
        adc.failing = True
        for _ in range(50):
            tick()
    finally:
        micropython.heap_unlock()
    assert s.frame == 106


def test_failed_reads_become_gaps_not_silence():
    adc, q, s = _sampler()
    s.begin()
    for _ in range(50):
        s.tick()  # frames 0..4 (ticks 0, 10, .., 40)
    adc.failing = True
    for _ in range(20):
        s.tick()  # ticks 50..69: frames 5, 6 lost
    adc.failing = False
    for _ in range(31):
        s.tick()  # ticks 70..100: frame 7 lost (tick 61..70 window includes a failure)
    got = [f for f, _ in _frames(q)]
    assert got == [0, 1, 2, 3, 4, 8, 9, 10], got
    assert s.gaps == 3


def test_full_queue_drops_and_counts():
    adc, q, s = _sampler(depth=4)
    s.begin()
    for _ in range(100):
        s.tick()
    got = [f for f, _ in _frames(q)]
    assert got == [0, 1, 2], got
    assert q.dropped == 7 and s.gaps == 7


def test_samples_are_the_filtered_counts():
    adc, q, s = _sampler()
    adc.levels[0] = 1000
    s.begin()
    for _ in range(11):
        s.tick()
    assert [v for _, v in _frames(q)] == [1000, 1000]


run(globals())
