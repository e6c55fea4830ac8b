# The simulated Pico that the `machine` and `time` stand-ins act on (MicroPython only).
#
# - clock: simulated microseconds `us`. Manual mode (the default, for tests) moves only
#   when told (`advance_us`, or a sleep); real-time mode follows the host clock scaled
#   by `speed`. Ticks wrap at 2**30 as on the board, from forced offsets
#   (`ticks_offset_ms`, `ticks_offset_us`), so the wrap can be put a few seconds away.
# - interrupts: a Timer fires at the first stand-in call at or after it is due (every
#   Pin, SPI, UART and time call is a point where an interrupt may land, as between
#   two instructions on the board), never inside another callback and not while
#   disable_irq is in force. Hard callbacks run under micropython.heap_lock(): any
#   allocation there raises, and the error is kept in `irq_error` and raised again at
#   the next stand-in call outside the interrupt.
# - pins: one PinState per GPIO; an output drives it, `set_input(pin, level)` is the
#   outside world (a button); SPI chips are attached by chip-select pin.
# - SPI: the bus hands each byte to the one chip whose CS is low, checks the clock
#   rate and mode against the chip's limits, and fails loudly on two selected chips.
# - UART: a port object (`LoopPort` for tests, a pty for the simulator) behind a model
#   of the transmit buffer that drains at baud/10 bytes per simulated second.
# - analog: `analog` (16 counts, MCP3208 inputs 0-15) and `internal_adc` (12-bit counts
#   on ADC0-4); `before_tick` is called before each timer callback, outside the
#   interrupt, to move the signals on.
import micropython
import utime

TICKS_PERIOD = 1 << 30
TICKS_MASK = TICKS_PERIOD - 1
TICKS_HALF = 1 << 29


class SimFault(Exception):
    """The firmware did something the parts would not survive (bus fight, overclock)."""


class PinState:
    def __init__(self, n):
        self.n = n
        self.mode = -1  # -1 unset, 0 in, 1 out
        self.pull = 0  # 0 none, 1 up, 2 down
        self.out = 0
        self.external = -1  # level driven from outside, -1 none
        self.device = None  # an SPI chip selected by this pin
        self.bus = None
        self.handler = None
        self.trigger = 0
        self.writes = 0

    def level(self):
        if self.mode == 1:
            return self.out
        if self.external >= 0:
            return self.external
        return 1 if self.pull == 1 else 0

    def drive(self, v):
        v = 1 if v else 0
        old = self.level()
        self.out = v
        self.writes += 1
        if self.mode == 1:
            self._changed(old, v)

    def _changed(self, old, new):
        if old == new:
            return
        if self.device is not None:
            if new == 0:
                self.device.select()
            else:
                self.device.deselect()
        if self.handler is not None and self.trigger & (4 if new == 0 else 8):
            world.pending_pins.append(self)


class LoopPort:
    """A UART's far end for tests: `inbox` is what the host sent, `sent` what came out."""

    def __init__(self):
        self.inbox = bytearray()
        self.sent = bytearray()

    def write(self, data):
        self.sent.extend(data)
        return len(data)

    def read_into(self, buf, n):
        k = min(n, len(self.inbox))
        buf[0:k] = self.inbox[0:k]
        self.inbox = self.inbox[k:]
        return k


class World:
    def __init__(self):
        self.reset_world()

    def reset_world(self):
        self.us = 0
        self.realtime = False
        self.speed = 1.0
        self._real0 = 0
        self._us0 = 0
        self.ticks_offset_ms = 0
        self.ticks_offset_us = 0
        self.timers = []
        self.irq_masked = False
        self.in_irq = False
        self.irq_error = None
        self.irq_count = 0
        self.heap_lock_hard = True
        self.pins = {}
        self.pending_pins = []
        self.spi_buses = {}  # bus id -> [PinState with a device]
        self.spi_bytes = 0
        self.spi_transfers = 0
        self.uart_ports = {}
        import array
        self.analog = array.array("H", [0] * 16)
        self.internal_adc = array.array("H", [0] * 5)
        self.uid = b"\xe6\x61\x38\x97\x63\x2a\x5b\x2c"
        self.before_tick = None
        self.resets = 0
        self.spend_time = True  # SPI transfers take their bus time in manual mode

    # --- clock -------------------------------------------------------------------
    def now_us(self):
        if self.realtime:
            elapsed = utime.ticks_diff(utime.ticks_us(), self._real0)
            us = self._us0 + int(elapsed * self.speed)
            if us > self.us:
                self.us = us
        return self.us

    def follow_real_time(self, speed=1.0):
        self.speed = speed
        self._real0 = utime.ticks_us()
        self._us0 = self.us
        self.realtime = True

    def stop_real_time(self):
        self.now_us()
        self.realtime = False

    def start_near_wrap(self, ms_before_wrap, us_before_wrap=None):
        """Force the tick counters so that ticks_ms wraps ms_before_wrap from now (and
        ticks_us us_before_wrap from now, default the same time)."""
        now = self.now_us()
        self.ticks_offset_ms = (TICKS_PERIOD - ms_before_wrap - now // 1000) & TICKS_MASK
        if us_before_wrap is None:
            us_before_wrap = ms_before_wrap * 1000
        self.ticks_offset_us = (TICKS_PERIOD - us_before_wrap - now) & TICKS_MASK

    def ticks_ms(self):
        return (self.now_us() // 1000 + self.ticks_offset_ms) & TICKS_MASK

    def ticks_us(self):
        return (self.now_us() + self.ticks_offset_us) & TICKS_MASK

    def advance_us(self, dt):
        """Manual mode: move the clock on by dt, firing every timer on time."""
        target = self.us + dt
        while True:
            t = self._next_timer(target)
            if t is None:
                break
            self.us = t.due
            self._fire(t)
        self.us = target
        self.poll()

    def spend_us(self, dt):
        """Manual mode: time that passes while the firmware works (an SPI transfer);
        timers due meanwhile fire at the next interrupt point."""
        if not self.realtime and self.spend_time:
            self.us += dt

    def sleep_us(self, dt):
        if not self.realtime:
            self.advance_us(dt)
            return
        end = utime.ticks_add(utime.ticks_us(), int(dt / self.speed))
        while utime.ticks_diff(end, utime.ticks_us()) > 0:
            self.poll()
            left = utime.ticks_diff(end, utime.ticks_us())
            step = self._us_to_next_timer_real()
            utime.sleep_us(max(1, min(left, step)))
        self.poll()

    def _us_to_next_timer_real(self):
        due = -1
        for t in self.timers:
            if t.active and (due < 0 or t.due < due):
                due = t.due
        if due < 0:
            return 1000000
        return max(1, int((due - self.now_us()) / self.speed))

    # --- interrupts --------------------------------------------------------------
    def _next_timer(self, until):
        best = None
        for t in self.timers:
            if t.active and t.due <= until and (best is None or t.due < best.due):
                best = t
        return best

    def poll(self):
        """An interrupt point: run what is due, unless masked or already inside one."""
        if self.irq_error is not None and not self.in_irq:
            e, self.irq_error = self.irq_error, None
            raise e
        if self.irq_masked or self.in_irq:
            return
        while self.pending_pins:
            p = self.pending_pins.pop(0)
            p.handler(p)  # soft pin interrupts: scheduled, may allocate
        if not self.timers:
            return
        now = self.now_us()
        for _ in range(1000):  # a bounded catch-up
            t = self._next_timer(now)
            if t is None:
                return
            self._fire(t)

    def _fire(self, t):
        t.due += t.period_us
        if t.mode == 0:  # ONE_SHOT
            t.active = False
        if self.before_tick is not None:
            self.before_tick()
        self.in_irq = True
        self.irq_count += 1
        locked = t.hard and self.heap_lock_hard
        try:
            if locked:
                micropython.heap_lock()
            try:
                t.callback(t)
            finally:
                if locked:
                    micropython.heap_unlock()
        except Exception as e:
            self.irq_error = e
            t.active = False  # as on the board: a failing callback stops its timer
        finally:
            self.in_irq = False

    # --- pins and buses ----------------------------------------------------------
    def pin(self, n):
        p = self.pins.get(n)
        if p is None:
            p = self.pins[n] = PinState(n)
        return p

    def set_input(self, n, level):
        p = self.pin(n)
        old = p.level()
        p.external = level
        if p.mode != 1:
            p._changed(old, p.level())

    def attach_spi(self, bus, cs, device):
        p = self.pin(cs)
        p.device = device
        p.bus = bus
        self.spi_buses.setdefault(bus, []).append(p)

    def selected(self, bus):
        chosen = None
        for p in self.spi_buses.get(bus, ()):
            if p.mode == 1 and p.out == 0:
                if chosen is not None:
                    raise SimFault("SPI%d: two chips selected (GP%d and GP%d)" % (
                        bus, chosen.n, p.n))
                chosen = p
        return None if chosen is None else chosen.device


world = World()
