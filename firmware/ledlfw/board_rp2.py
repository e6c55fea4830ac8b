# The Raspberry Pi Pico board: the only firmware module on the board that touches
# `machine`. Wiring, parts and LED codes: docs/HARDWARE.md.
#
#   SPI0   FRAM (MB85RS4MT) and two MCP3208 ADCs, one chip select each
#   UART0  9600 8N1 to the MAX3232 level shifter (the RS-232 link)
#   GP14   start/stop button, GP15 event-mark button (to ground, pulled up)
#   LED    the Pico's own LED; VSYS/3 on the internal ADC (battery)
#
# The bus has one owner at a time. The 200 Hz hard-timer callback reads the ADCs over
# SPI0 while the main loop reads and writes the FRAM over the same wires: a tick that
# fires while the main loop holds the bus is deferred (counted) and run, in order, as
# soon as that FRAM transaction ends (at most ~1.7 ms late: a 2 KiB read at 10 MHz).
# The FRAM runs at _FRAM_HZ, the ADCs at _ADC_HZ; the bus is left at the ADC rate
# whenever the main loop does not hold it, so the callback never reconfigures it.
#
# Interrupt rules (MicroPython docs/reference/isr_rules.rst): the timer callback and
# everything it calls allocate nothing (tests/rp2 runs every tick under heap_lock),
# use integers only and touch only preallocated buffers.
#
# RP2040 vs RP2350 (Pico 2): the pins, SPI0, UART0, the ADC on GP29 (VSYS/3) and the
# 2**30 tick wrap are the same; the LED is "LED" on both (GP25; on a Pico W / Pico 2 W it
# is on the wireless chip, and GP29 is shared with it, so VSYS reads need care there).
# Build the bundle with --arch armv7m for an RP2350 (make firmware ARCH=armv7m).
import os
import struct
import time
import binascii
from micropython import const
from machine import Pin, SPI, UART, Timer, ADC, unique_id, disable_irq, enable_irq
from ledlfw.mb85rs4mt import Fram, BoardFault, FRAM_ID, MEMORY_SIZE  # noqa: F401
from ledlfw.mcp3208 import Mcp3208Pair
from ledlfw.panel import LED_IDLE, LED_RECORDING, LED_NEARLY_FULL, LED_FAULT  # noqa: F401

_SPI_ID = const(0)
_PIN_MISO = const(16)
_PIN_FRAM_CS = const(17)
_PIN_SCK = const(18)
_PIN_MOSI = const(19)
_PIN_ADC0_CS = const(20)
_PIN_ADC1_CS = const(21)
_UART_ID = const(0)
_PIN_UART_TX = const(0)
_PIN_UART_RX = const(1)
_PIN_BUTTON_START = const(14)
_PIN_BUTTON_MARK = const(15)
_PIN_LED = const(25)
_PIN_VSYS = const(29)  # ADC3: VSYS through the Pico's 3:1 divider

_ADC_HZ = const(1_000_000)  # MCP3208 at 3.3 V: about 1.3 MHz at most
_FRAM_HZ = const(10_000_000)  # MB85RS4MT takes 40 MHz; 10 MHz is safe on hookup wire
_BAUD = const(9600)
_TXBUF = const(256)
_RXBUF = const(1024)
_TX_CHUNK = const(16)  # bytes offered to UART.write at a time (see Uart.write)

# buttons: a level must hold this long to count (a press lasts 100 ms or more)
_DEBOUNCE_MS = const(30)

# LED: the logger's states (ledlfw.panel LED_*) as 2-second patterns of twenty 100 ms
# slots, bit i = slot i. Recording with less than a tenth of the ring free shows
# "nearly full".
_LED_SLOT_MS = const(100)
_LED_SLOTS = const(20)
LED_PATTERNS = (
    0x00001,  # idle: one 100 ms flash every 2 s
    0x7FDFF,  # recording: on, a 100 ms gap every second
    0x33333,  # nearly full: 200 ms on, 200 ms off
    0x55555,  # fault: 100 ms on, 100 ms off
)
_FILL_CHECK_MS = const(1000)

_VSYS_MV_NUM = const(9900)  # 3 (divider) x 3300 mV full scale
_VSYS_DEN = const(4096)


def _no_tick():
    pass


class SharedSpi:
    """SPI0 and who holds it. The main loop acquires it for each FRAM transaction; a
    timer tick that fires meanwhile is counted in `deferred` and run at release."""

    def __init__(self):
        self.spi = SPI(_SPI_ID, baudrate=_ADC_HZ, polarity=0, phase=0, bits=8,
                       firstbit=SPI.MSB, sck=Pin(_PIN_SCK), mosi=Pin(_PIN_MOSI),
                       miso=Pin(_PIN_MISO))
        self.busy = False
        self.deferred = 0  # timer ticks that fired while the bus was busy
        self.deferred_total = 0  # since boot, for diagnostics
        self.tick = _no_tick

    def acquire(self):
        self.busy = True
        if _FRAM_HZ != _ADC_HZ:
            self.spi.init(baudrate=_FRAM_HZ)

    def release(self):
        if _FRAM_HZ != _ADC_HZ:
            self.spi.init(baudrate=_ADC_HZ)
        # Run the ticks that waited, in order, still holding the bus so that a timer
        # interrupt meanwhile queues behind them instead of running alongside.
        while True:
            while self.deferred:
                state = disable_irq()
                self.deferred -= 1
                enable_irq(state)
                self.tick()
            self.busy = False
            if not self.deferred:
                return
            self.busy = True


class Uart:
    """UART0 at 9600 8N1, non-blocking: `write` takes what fits in the 256-byte transmit
    buffer and returns the count (0 when full), `readinto` returns what has arrived."""

    def __init__(self, baud=_BAUD):
        self.baud = baud
        self.u = UART(_UART_ID, baudrate=baud, bits=8, parity=None, stop=1,
                      tx=Pin(_PIN_UART_TX), rx=Pin(_PIN_UART_RX), txbuf=_TXBUF,
                      rxbuf=_RXBUF, timeout=0, timeout_char=0)

    def write(self, data):
        # rp2's UART.write with timeout=0 returns a partial count (None when nothing
        # fits) but, once it has put a byte in after waiting, waits up to timeout_char
        # (at least 2 ms at 9600) per further byte. Offering small chunks bounds that
        # wait to _TX_CHUNK characters, ~17 ms, in the rare call that hits it.
        n = len(data)
        done = 0
        mv = memoryview(data)
        while done < n:
            want = n - done
            if want > _TX_CHUNK:
                want = _TX_CHUNK
            k = self.u.write(mv[done:done + want]) or 0
            done += k
            if k < want:
                break
        return done

    def readinto(self, buf):
        return self.u.readinto(buf) or 0

    def any(self):
        return self.u.any()

    def set_baud(self, baud):
        """PROTOCOL.md SET_BAUD: switch once the transmitter is idle (bounded wait: 256
        bytes at 9600 take 27 ms), keeping 8N1 and the pins."""
        for _ in range(100):
            if self.u.txdone():
                break
            time.sleep_ms(1)
        self.u.init(baudrate=baud)
        self.baud = baud


class Buttons:
    """Two push buttons to ground, polled and debounced: a press is a high-to-low
    change of level that holds for _DEBOUNCE_MS; bounces and glitches do not count."""

    def __init__(self, pins, now):
        self.pins = [Pin(p, Pin.IN, Pin.PULL_UP) for p in pins]
        self.stable = [1] * len(pins)
        self.since = [now] * len(pins)
        self.pressed = 0

    def update(self, now):
        for i in range(len(self.pins)):
            level = self.pins[i].value()
            if level == self.stable[i]:
                self.since[i] = now
            elif time.ticks_diff(now, self.since[i]) >= _DEBOUNCE_MS:
                self.stable[i] = level
                self.since[i] = now
                if not level:
                    self.pressed |= 1 << i

    def take(self):
        p = self.pressed
        self.pressed = 0
        return p


class StatusLed:
    """The LED shows a pattern for the logger's state; `update` keeps it going."""

    def __init__(self, pin):
        self.pin = pin
        self.state = LED_IDLE
        self.level = -1

    def update(self, now, nearly_full):
        state = self.state
        if state == LED_RECORDING and nearly_full:
            state = LED_NEARLY_FULL
        slot = (now // _LED_SLOT_MS) % _LED_SLOTS
        level = (LED_PATTERNS[state] >> slot) & 1
        if level != self.level:
            self.level = level
            self.pin(level)


def _led_pin():
    try:
        return Pin("LED", Pin.OUT)
    except (TypeError, ValueError):
        return Pin(_PIN_LED, Pin.OUT)


class Rp2Board:
    """The board interface the logger expects (see board_unix.UnixBoard)."""
    board_id = 1

    def __init__(self, baud=_BAUD):
        self._led = StatusLed(_led_pin())
        self.bus = SharedSpi()
        self.memory = Fram(self.bus, Pin(_PIN_FRAM_CS, Pin.OUT, value=1),
                           "SPI0 CS GP%d" % _PIN_FRAM_CS)
        self.adc = Mcp3208Pair(self.bus, Pin(_PIN_ADC0_CS, Pin.OUT, value=1),
                               Pin(_PIN_ADC1_CS, Pin.OUT, value=1))
        self.memory.check()
        self.uart = Uart(baud)
        self._buttons = Buttons((_PIN_BUTTON_START, _PIN_BUTTON_MARK), time.ticks_ms())
        self._vsys = ADC(_PIN_VSYS)
        self._timer = None
        self._tick = _no_tick
        self.fill = None  # () -> True when the memory is nearly full (set by main.py)
        self._nearly_full = False
        self._fill_ms = time.ticks_ms()

    def set_baud(self, baud):
        self.uart.set_baud(baud)

    # --- clock -----------------------------------------------------------------------
    @staticmethod
    def ticks_ms():
        return time.ticks_ms()

    @staticmethod
    def ticks_diff(a, b):
        return time.ticks_diff(a, b)

    def unique_id(self):
        return binascii.crc32(unique_id())

    @staticmethod
    def random32():
        return struct.unpack("<I", os.urandom(4))[0]

    # --- buttons, LED, battery -------------------------------------------------------
    def buttons(self):
        self._buttons.update(time.ticks_ms())
        return self._buttons.take()

    @property
    def led_state(self):
        return self._led.state

    def led(self, state):
        self._led.state = state
        self.update()

    def update(self):
        """The board's periodic work (from idle, about every millisecond): buttons and
        the LED pattern."""
        now = time.ticks_ms()
        self._buttons.update(now)
        if self.fill is not None and time.ticks_diff(now, self._fill_ms) >= _FILL_CHECK_MS:
            self._fill_ms = now
            self._nearly_full = self._led.state == LED_RECORDING and self.fill()
        self._led.update(now, self._nearly_full)

    def battery_mv(self):
        # read_u16 scales the 12-bit result to 16 bits by repeating its top bits in the
        # low 4: keep the 12 real bits. VSYS reaches GP29 through a 3:1 divider.
        return (self._vsys.read_u16() >> 4) * _VSYS_MV_NUM // _VSYS_DEN

    # --- the sampling timer ----------------------------------------------------------
    def start_timer(self, hz, callback):
        if self._timer is not None:
            self._timer.deinit()
        self._tick = callback
        self.bus.tick = callback
        self._timer = Timer(-1, mode=Timer.PERIODIC, freq=hz, callback=self._on_timer,
                            hard=True)

    def stop_timer(self):
        if self._timer is not None:
            self._timer.deinit()
            self._timer = None

    def _on_timer(self, _t):
        # hard interrupt: no allocation, no floats, nothing that waits
        bus = self.bus
        if bus.busy:
            bus.deferred += 1
            bus.deferred_total = (bus.deferred_total + 1) & 0x3FFFFFFF  # small int
        else:
            self._tick()

    def idle(self, max_ms):
        """Wait up to max_ms, keeping the LED and buttons going; return early when the
        UART has input."""
        deadline = time.ticks_add(time.ticks_ms(), max_ms)
        for _ in range(max_ms + 1):
            self.update()
            if self.uart.any() or time.ticks_diff(deadline, time.ticks_ms()) <= 0:
                return
            time.sleep_ms(1)
