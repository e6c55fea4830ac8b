# Buttons (debounced), the status LED patterns and the battery voltage.
from mpytest import run
from rp2sim import world
import wiring
from rp2harness import board, run_ms
from ledlfw.logger import Logger
from ledlfw.board_rp2 import LED_PATTERNS, LED_IDLE, LED_RECORDING, LED_FAULT, \
    LED_NEARLY_FULL


def _press(b, pin, ms):
    world.set_input(pin, 0)
    run_ms(b, ms)
    world.set_input(pin, 1)
    run_ms(b, 50)


def test_a_press_counts_once():
    b, parts = board()
    _press(b, wiring.BUTTON_START, 120)
    assert b.buttons() == 1 and b.buttons() == 0
    _press(b, wiring.BUTTON_MARK, 120)
    assert b.buttons() == 2


def test_bounces_and_glitches_do_not_count():
    b, parts = board()
    for _ in range(10):  # 2 ms on, 2 ms off: a bouncing contact
        world.set_input(wiring.BUTTON_START, 0)
        run_ms(b, 2)
        world.set_input(wiring.BUTTON_START, 1)
        run_ms(b, 2)
    _press(b, wiring.BUTTON_MARK, 15)  # a 15 ms glitch
    run_ms(b, 100)
    assert b.buttons() == 0


def test_a_bouncing_press_counts_once():
    b, parts = board()
    for _ in range(5):
        world.set_input(wiring.BUTTON_START, 0)
        run_ms(b, 1)
        world.set_input(wiring.BUTTON_START, 1)
        run_ms(b, 1)
    _press(b, wiring.BUTTON_START, 200)
    assert b.buttons() == 1


def test_the_buttons_start_mark_and_stop_a_flight():
    b, parts = board()
    lg = Logger(b)
    b.start_timer(200, lg.sampler.tick)
    _press(b, wiring.BUTTON_START, 100)
    lg.service()
    assert lg.recording and b.led_state == LED_RECORDING
    _press(b, wiring.BUTTON_MARK, 100)
    lg.service()
    assert lg.marks == 1
    _press(b, wiring.BUTTON_START, 100)
    lg.service()
    assert not lg.recording and b.led_state == LED_IDLE
    assert world.irq_error is None


def _levels(b, ms):
    out = []
    for _ in range(ms // 100):
        run_ms(b, 100)
        out.append(world.pins[25].out)
    return out


def _expected(state):
    return [(LED_PATTERNS[state] >> i) & 1 for i in range(20)]


def test_led_patterns():
    b, parts = board()
    world.us = 0
    for state in (LED_IDLE, LED_RECORDING, LED_FAULT):
        b.led(state)
        world.us = 0
        got = _levels(b, 2000)
        assert got == _expected(state), (state, got)
    assert sum(_expected(LED_IDLE)) == 1 and sum(_expected(LED_FAULT)) == 10


def test_nearly_full_shows_while_recording():
    b, parts = board()
    full = [False]
    b.fill = lambda: full[0]
    b.led(LED_RECORDING)
    full[0] = True
    run_ms(b, 1100)
    assert b._nearly_full
    world.us = 0
    got = _levels(b, 2000)
    assert got == _expected(LED_NEARLY_FULL), got


def test_battery_keeps_the_twelve_real_bits():
    b, parts = board()
    for mv in (3000, 3700, 4200, 5000):
        wiring.set_vsys_mv(mv)
        assert abs(b.battery_mv() - mv) <= 3, (mv, b.battery_mv())


run(globals())
