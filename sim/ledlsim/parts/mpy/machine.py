# Stand-in for the rp2 port's `machine` module on the MicroPython unix port: the calls
# board_rp2.py makes, acting on the simulated Pico in rp2sim.py. Signatures follow
# the rp2 port (and micropython-rp2-stubs); what the board must get right is checked
# here: SPI clock rate and mode against the selected chip, UART 8N1 framing and pins,
# one chip selected at a time. Every call is an interrupt point (rp2sim.World.poll).
from rp2sim import world, SimFault

_LED_PIN = 25
_ADC_PINS = {26: 0, 27: 1, 28: 2, 29: 3}


class Pin:
    IN = 0
    OUT = 1
    OPEN_DRAIN = 2
    ALT = 3
    PULL_UP = 1
    PULL_DOWN = 2
    IRQ_FALLING = 4
    IRQ_RISING = 8

    def __init__(self, id, mode=-1, pull=-1, *, value=None, alt=-1):
        if id == "LED":
            id = _LED_PIN
        if not isinstance(id, int) or not 0 <= id <= 29:
            raise ValueError("invalid pin")
        self.id = id
        self._s = world.pin(id)
        self.init(mode, pull, value=value)

    def init(self, mode=-1, pull=-1, *, value=None, alt=-1):
        s = self._s
        if value is not None:
            s.out = 1 if value else 0
        if pull != -1:
            s.pull = pull if pull is not None else 0
        if mode != -1:
            old = s.level()
            s.mode = 1 if mode in (Pin.OUT, Pin.OPEN_DRAIN) else 0
            s._changed(old, s.level())

    def value(self, v=None):
        world.poll()
        if v is None:
            return self._s.level()
        self._s.drive(v)

    def __call__(self, v=None):
        world.poll()
        if v is None:
            return self._s.level()
        self._s.drive(v)

    def on(self):
        self.value(1)

    def off(self):
        self.value(0)

    def high(self):
        self.value(1)

    def low(self):
        self.value(0)

    def toggle(self):
        self.value(1 - self._s.out)

    def irq(self, handler=None, trigger=IRQ_FALLING | IRQ_RISING, hard=False):
        self._s.handler = handler
        self._s.trigger = trigger


class SPI:
    MSB = 0
    LSB = 1

    def __init__(self, id, baudrate=1000000, *, polarity=0, phase=0, bits=8,
                 firstbit=MSB, sck=None, mosi=None, miso=None):
        if id not in (0, 1):
            raise ValueError("SPI(%d) doesn't exist" % id)
        self.id = id
        self.baudrate = 0
        self.polarity = self.phase = 0
        self.bits = 8
        self.firstbit = SPI.MSB
        self.pins = (sck.id if sck else None, mosi.id if mosi else None,
                     miso.id if miso else None)
        self.inits = 0
        self.init(baudrate, polarity=polarity, phase=phase, bits=bits, firstbit=firstbit)

    def init(self, baudrate=-1, *, polarity=-1, phase=-1, bits=-1, firstbit=-1,
             sck=None, mosi=None, miso=None):
        world.poll()
        self.inits += 1
        if baudrate != -1:
            self.baudrate = baudrate
        if polarity != -1:
            self.polarity = polarity
        if phase != -1:
            self.phase = phase
        if bits != -1:
            self.bits = bits
        if firstbit != -1:
            self.firstbit = firstbit

    def deinit(self):
        pass

    def _device(self):
        world.poll()
        dev = world.selected(self.id)
        if dev is not None:
            if self.baudrate > dev.max_hz:
                raise SimFault("%s clocked at %d Hz, at most %d" % (
                    type(dev).__name__, self.baudrate, dev.max_hz))
            mode_ok = False
            for m in dev.modes:  # no tuple built: this runs inside the timer interrupt
                if m[0] == self.polarity and m[1] == self.phase:
                    mode_ok = True
            if not mode_ok or self.bits != 8 or self.firstbit != SPI.MSB:
                raise SimFault("%s: SPI mode %d,%d, %d bits not supported" % (
                    type(dev).__name__, self.polarity, self.phase, self.bits))
        world.spi_transfers += 1
        return dev

    def _spend(self, n):
        world.spi_bytes += n
        world.spend_us(n * 8000000 // self.baudrate)  # the bus time of n bytes

    def write(self, buf):
        dev = self._device()
        n = len(buf)
        self._spend(n)
        if dev is not None:
            for i in range(n):  # dev.exchange(...) directly: a bound method allocates
                dev.exchange(buf[i])

    def readinto(self, buf, write=0):
        dev = self._device()
        n = len(buf)
        self._spend(n)
        if dev is None:
            for i in range(n):
                buf[i] = 0xFF  # nobody drives MISO: the pull-up
            return
        for i in range(n):
            buf[i] = dev.exchange(write)

    def read(self, nbytes, write=0):
        buf = bytearray(nbytes)
        self.readinto(buf, write)
        return bytes(buf)

    def write_readinto(self, write_buf, read_buf):
        dev = self._device()
        n = len(write_buf)
        self._spend(n)
        if dev is None:
            for i in range(n):
                read_buf[i] = 0xFF
            return
        for i in range(n):
            read_buf[i] = dev.exchange(write_buf[i])


class UART:
    """rp2 UART semantics: write() takes what fits in txbuf and returns the count, None
    when nothing fits (timeout=0); readinto()/read() return None when nothing came."""

    def __init__(self, id, baudrate=115200, bits=8, parity=None, stop=1, *, tx=None,
                 rx=None, txbuf=256, rxbuf=256, timeout=0, timeout_char=0, **kw):
        if id not in (0, 1):
            raise ValueError("UART(%d) doesn't exist" % id)
        self.id = id
        self.port = world.uart_ports.get(id)
        self.tx_pin = tx.id if tx else None
        self.rx_pin = rx.id if rx else None
        self.level = 0.0  # bytes in the modelled transmit buffer
        self.t_us = world.now_us()
        self.rx = bytearray(max(rxbuf, 32))
        self.rx_n = 0
        self.rx_overflow = 0
        self.largest_write = 0
        self.init(baudrate, bits, parity, stop, txbuf=txbuf, timeout=timeout,
                  timeout_char=timeout_char)

    def init(self, baudrate=-1, bits=-1, parity=-1, stop=-1, *, txbuf=-1, timeout=-1,
             timeout_char=-1, **kw):
        if baudrate != -1:
            self.baudrate = baudrate
        if bits != -1:
            self.bits = bits
        if parity != -1:
            self.parity = parity
        if stop != -1:
            self.stop = stop
        if txbuf != -1:
            self.txbuf = txbuf
        if timeout != -1:
            self.timeout = timeout
        if timeout_char != -1:
            self.timeout_char = timeout_char

    def _drain(self):
        now = world.now_us()
        bytes_per_us = self.baudrate / 10 / 1e6
        self.level = max(0.0, self.level - (now - self.t_us) * bytes_per_us)
        self.t_us = now

    def write(self, data):
        world.poll()
        self._drain()
        n = min(len(data), int(self.txbuf - self.level))
        self.largest_write = max(self.largest_write, len(data))
        if n <= 0:
            return None
        self.level += n
        if self.port is not None:
            self.port.write(bytes(data[0:n]))
        return n

    def txdone(self):
        self._drain()
        return self.level < 1

    def _fill(self):
        if self.port is None:
            return
        room = len(self.rx) - self.rx_n
        if room:
            self.rx_n += self.port.read_into(memoryview(self.rx)[self.rx_n:], room)

    def any(self):
        world.poll()
        self._fill()
        return self.rx_n

    def readinto(self, buf, nbytes=-1):
        world.poll()
        self._fill()
        n = min(len(buf) if nbytes < 0 else nbytes, self.rx_n)
        if n == 0:
            return None
        buf[0:n] = self.rx[0:n]
        self.rx[0:self.rx_n - n] = self.rx[n:self.rx_n]
        self.rx_n -= n
        return n

    def read(self, nbytes=-1):
        buf = bytearray(len(self.rx) if nbytes < 0 else nbytes)
        n = self.readinto(buf)
        return None if n is None else bytes(buf[0:n])


class Timer:
    ONE_SHOT = 0
    PERIODIC = 1

    def __init__(self, id=-1, *, mode=PERIODIC, freq=-1, period=-1, callback=None,
                 hard=False, tick_hz=1000):
        if id != -1:
            raise ValueError("rp2 has only virtual timers (id -1)")
        self.active = False
        self.hard = hard
        if callback is not None:
            self.init(mode=mode, freq=freq, period=period, callback=callback, hard=hard,
                      tick_hz=tick_hz)

    def init(self, *, mode=PERIODIC, freq=-1, period=-1, callback=None, hard=False,
             tick_hz=1000):
        if freq > 0:
            self.period_us = int(1000000 // freq)
        elif period > 0:
            self.period_us = int(period * 1000000 // tick_hz)
        else:
            raise ValueError("freq or period")
        self.mode = mode
        self.callback = callback
        self.hard = hard
        self.due = world.now_us() + self.period_us
        self.active = True
        if self not in world.timers:
            world.timers.append(self)

    def deinit(self):
        self.active = False
        if self in world.timers:
            world.timers.remove(self)


class ADC:
    CORE_TEMP = 4

    def __init__(self, pin):
        if isinstance(pin, Pin):
            pin = pin.id
        self.channel = _ADC_PINS.get(pin, pin)
        if not 0 <= self.channel <= 4:
            raise ValueError("invalid ADC channel")

    def read_u16(self):
        world.poll()
        raw = world.internal_adc[self.channel] & 0xFFF
        return (raw << 4) | (raw >> 8)  # as the rp2 port scales 12 bits to 16


def unique_id():
    return world.uid


def disable_irq():
    was = world.irq_masked
    world.irq_masked = True
    return was


def enable_irq(state=False):
    world.irq_masked = state
    world.poll()


def reset():
    world.resets += 1
    raise SystemExit(97)  # the simulated board resets: the process ends


def soft_reset():
    reset()


def idle():
    world.sleep_us(1000)


def freq(hz=None):
    return 125000000
