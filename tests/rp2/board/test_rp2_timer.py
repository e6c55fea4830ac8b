# The hard-timer callback: allocation-free (every tick runs under heap_lock), deferred
# while the main loop holds the bus, run in order at release, nothing lost.
import array
from mpytest import run
from rp2sim import world
from rp2harness import board, record
from ledlfw.logger import Logger


def test_every_tick_of_a_flight_runs_under_heap_lock():
    b, parts = board()
    assert world.heap_lock_hard
    lg = Logger(b)
    flight, frames = record(lg, 20)
    assert world.irq_error is None
    assert world.irq_count >= 4000 and lg.sampler.gaps == 0 and frames >= 4000 // 10


def test_the_callback_is_a_hard_timer_at_200_hz():
    b, parts = board()
    lg = Logger(b)
    b.start_timer(200, lg.sampler.tick)
    b.start_timer(200, lg.sampler.tick)  # again (fast-forward, then run): one timer
    active = [t for t in world.timers if t.active]
    assert len(active) == 1 and active[0].hard and active[0].period_us == 5000
    b.stop_timer()
    assert not [t for t in world.timers if t.active]


def test_an_allocating_callback_is_caught():
    b, parts = board()
    b.start_timer(200, lambda: [1, 2, 3])
    try:
        world.advance_us(5000)
    except MemoryError:
        pass
    else:
        assert world.irq_error is not None
    b.stop_timer()


def test_ticks_that_land_in_a_fram_transaction_wait_and_run_in_order():
    b, parts = board()
    seen = array.array("i", [0])

    def tick():
        seen[0] += 1
        if b.bus.busy:  # a deferred tick runs with the bus held: not inside a transaction
            assert not any(p.out == 0 for p in world.spi_buses[0][:1])
    b.start_timer(200, tick)
    buf = bytearray(2048)
    for i in range(200):  # 2 KiB at 10 MHz: 1.6 ms of bus time each, 5 ms per tick
        b.memory.read((i % 200) * 2048, buf)
        world.advance_us(1000)
    assert world.irq_error is None
    fired = world.irq_count
    assert seen[0] == fired and b.bus.deferred == 0
    assert parts.fram.transactions > 200
    b.stop_timer()


def test_deferral_happens_and_keeps_the_frames():
    b, parts = board()
    lg = Logger(b)
    b.start_timer(200, lg.sampler.tick)
    lg.start()
    buf = bytearray(2048)
    t0 = world.us
    for i in range(400):
        world.advance_us(2500)
        b.memory.read(0, buf)  # a download while recording
        if i % 4 == 3:
            lg.drain()
    ticks = (world.us - t0) // 5000
    flight, frames = lg.stop()
    assert world.irq_error is None and lg.sampler.gaps == 0
    assert b.bus.deferred_total > 20, b.bus.deferred_total
    assert abs(frames - ticks // 10) <= 1, (frames, ticks)


run(globals())
