# The Raspberry Pi Pico board: the only firmware module on the board that touches
# `machine`. Wiring (docs/HARDWARE.md): SPI0 shared by the FRAM and two MCP3208 ADCs,
# UART0 to the RS-232 level shifter, two buttons, the status LED.
#
# The sampler's hard-timer callback reads the ADCs over SPI0 while the main loop writes
# pages to the FRAM over the same bus, so the bus has one owner at a time: when the timer
# fires while the main loop holds the bus, the tick is deferred and run as soon as the
# FRAM transaction ends (a few hundred µs late, well inside the 5 ms tick).
import os
import struct
import time
import binascii
import micropython
from micropython import const
from machine import Pin, SPI, UART, Timer, ADC, unique_id, disable_irq, enable_irq

_SPI_ID = const(0)
_PIN_SCK = const(18)
_PIN_MOSI = const(19)
_PIN_MISO = const(16)
_PIN_FRAM_CS = const(17)
_PIN_ADC0_CS = const(20)
_PIN_ADC1_CS = const(21)
_PIN_UART_TX = const(0)
_PIN_UART_RX = const(1)
_PIN_BUTTON_START = const(14)
_PIN_BUTTON_MARK = const(15)
_SPI_HZ = const(1_000_000)  # MCP3208 at 3.3 V: at most ~1 MHz; the FRAM takes 40 MHz
_DEBOUNCE_MS = const(50)

# MB85RS4MT opcodes
_WREN = const(0x06)
_RDSR = const(0x05)
_READ = const(0x03)
_WRITE = const(0x02)
_RDID = const(0x9F)
FRAM_ID = b"\x04\x7f\x49\x03"
MEMORY_SIZE = const(524288)


class BoardFault(Exception):
    pass


class SharedSpi:
    """SPI0 and who holds it; the timer tick waits for the main loop's transaction."""

    def __init__(self):
        self.spi = SPI(_SPI_ID, baudrate=_SPI_HZ, polarity=0, phase=0,
                       sck=Pin(_PIN_SCK), mosi=Pin(_PIN_MOSI), miso=Pin(_PIN_MISO))
        self.busy = False
        self.deferred = 0  # timer ticks that fired while the bus was busy
        self.tick = None

    def acquire(self):
        self.busy = True

    def release(self):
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


class Fram:
    """MB85RS4MT, 512 K x 8: write-enable before every write, 3-byte addresses."""

    def __init__(self, bus, cs_pin):
        self.bus = bus
        self.cs = Pin(cs_pin, Pin.OUT, value=1)
        self.size = MEMORY_SIZE
        self.cmd = bytearray(4)
        self.one = bytearray(1)
        ident = bytearray(4)
        self._command(_RDID, ident)
        if ident != FRAM_ID:
            raise BoardFault("FRAM not found: RDID %s, expected %s" % (
                binascii.hexlify(ident), binascii.hexlify(FRAM_ID)))

    def _command(self, opcode, reply):
        self.bus.acquire()
        try:
            self.cs(0)
            self.one[0] = opcode
            self.bus.spi.write(self.one)
            self.bus.spi.readinto(reply)
            self.cs(1)
        finally:
            self.bus.release()

    def _address(self, opcode, addr):
        c = self.cmd
        c[0] = opcode
        c[1] = (addr >> 16) & 0xFF
        c[2] = (addr >> 8) & 0xFF
        c[3] = addr & 0xFF
        return c

    def read(self, addr, buf):
        self.bus.acquire()
        try:
            self.cs(0)
            self.bus.spi.write(self._address(_READ, addr))
            self.bus.spi.readinto(buf)
            self.cs(1)
        finally:
            self.bus.release()

    def write(self, addr, data):
        self.bus.acquire()
        try:
            self.one[0] = _WREN
            self.cs(0)
            self.bus.spi.write(self.one)
            self.cs(1)
            self.cs(0)
            self.bus.spi.write(self._address(_WRITE, addr))
            self.bus.spi.write(data)
            self.cs(1)
        finally:
            self.bus.release()

    def status(self):
        reply = bytearray(1)
        self._command(_RDSR, reply)
        return reply[0]


class Mcp3208Pair:
    """Two MCP3208 (inputs 0-7 and 8-15). One conversion is a 3-byte exchange:
    send [0x06 | ch >> 2, (ch & 3) << 6, 0], result ((rx[1] & 0x0F) << 8) | rx[2]."""

    def __init__(self, bus, cs0_pin, cs1_pin):
        self.bus = bus
        self.cs = (Pin(cs0_pin, Pin.OUT, value=1), Pin(cs1_pin, Pin.OUT, value=1))
        self.rx = bytearray(3)
        self.configure(list(range(16)))

    def configure(self, inputs):
        # preallocated per channel: the callback only indexes these
        self.tx = [bytearray((0x06 | ((i & 7) >> 2), ((i & 3) << 6), 0)) for i in inputs]
        self.chip = [self.cs[i >> 3] for i in inputs]
        self.n = len(inputs)

    def read(self, raw):
        spi = self.bus.spi
        rx = self.rx
        for i in range(self.n):
            cs = self.chip[i]
            cs(0)
            spi.write_readinto(self.tx[i], rx)
            cs(1)
            raw[i] = ((rx[1] & 0x0F) << 8) | rx[2]
        return True


class Uart:
    """UART0 at 9600 8N1 with non-blocking writes into its 256-byte buffer."""

    def __init__(self, baud=9600):
        self.u = UART(0, baudrate=baud, bits=8, parity=None, stop=1, tx=Pin(_PIN_UART_TX),
                      rx=Pin(_PIN_UART_RX), txbuf=256, rxbuf=1024, timeout=0,
                      timeout_char=0)

    def write(self, data):
        return self.u.write(data) or 0

    def readinto(self, buf):
        return self.u.readinto(buf) or 0

    def any(self):
        return self.u.any()


class Rp2Board:
    board_id = 1

    def __init__(self):
        self.bus = SharedSpi()
        self.memory = Fram(self.bus, _PIN_FRAM_CS)
        self.adc = Mcp3208Pair(self.bus, _PIN_ADC0_CS, _PIN_ADC1_CS)
        self.uart = Uart()
        try:
            self._led = Pin("LED", Pin.OUT)
        except (TypeError, ValueError):
            self._led = Pin(25, Pin.OUT)
        self.led_state = 0
        self._pressed = 0
        self._last_press = [0, 0]
        for bit, pin in ((1, _PIN_BUTTON_START), (2, _PIN_BUTTON_MARK)):
            p = Pin(pin, Pin.IN, Pin.PULL_UP)
            p.irq(trigger=Pin.IRQ_FALLING, handler=self._button_handler(bit))
        self._vsys = ADC(29)
        self._timer = None
        self._tick = None

    def _button_handler(self, bit):
        def handler(_pin):
            now = time.ticks_ms()
            if time.ticks_diff(now, self._last_press[bit - 1]) > _DEBOUNCE_MS:
                self._pressed |= bit
            self._last_press[bit - 1] = now
        return handler

    # clock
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

    def buttons(self):
        p = self._pressed
        self._pressed = 0
        return p

    def led(self, state):
        self.led_state = state
        self._led(1 if state else 0)

    def battery_mv(self):
        # read_u16 repeats the 12-bit result's top bits in its low 4 bits: drop them;
        # VSYS reaches the ADC through a 3:1 divider, full scale 3.3 V
        return (self._vsys.read_u16() >> 4) * 3 * 3300 // 4095

    def start_timer(self, hz, callback):
        self._tick = callback
        self.bus.tick = callback
        self._timer = Timer(mode=Timer.PERIODIC, freq=hz, callback=self._on_timer, hard=True)

    def _on_timer(self, _t):
        if self.bus.busy:
            self.bus.deferred += 1
        else:
            self._tick()

    def idle(self, max_ms):
        """Sleep up to max_ms, waking when the UART has input."""
        deadline = time.ticks_add(time.ticks_ms(), max_ms)
        while time.ticks_diff(deadline, time.ticks_ms()) > 0:
            if self.uart.any():
                return
            time.sleep_ms(1)
