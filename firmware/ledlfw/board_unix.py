# The unix-port board: what the simulator gives the logger in place of the hardware.
# The only firmware module on the unix port that touches files, termios or time.
#
# - memory: a 512 KiB file, the FRAM image byte for byte (survives restarts like FRAM)
# - uart:   a serial device path (a pty slave), raw, non-blocking, with a model of the
#           board's 256-byte transmit FIFO draining at baud/10 bytes per second
# - adc:    16 little-endian int16 counts per 200 Hz tick, one per ADC input, read from a
#           FIFO or file the simulator feeds
# - clock:  ticks that wrap at 2**30 as on the board; real time scaled by `speed`, or
#           simulated time advanced explicitly while a flight is fast-forwarded
import os
import select
import struct
import termios
import time
import micropython
from micropython import const
from ledlfw.config import N_INPUTS
from ledlfw.mb85rs4mt import MEMORY_SIZE  # the chip the unix board's memory file stands for

TICKS_PERIOD = const(0x40000000)
TICKS_HALF = const(0x20000000)
TX_FIFO = const(256)
LATE_MS = const(2000)  # real ms a due ADC tick waits for a late feed
CATCH_UP = const(100)  # ticks run back to back at most before the main loop drains


class PowerCut(BaseException):
    """Raised by the memory when a simulated power cut is due (test hook)."""


class FileMemory:
    def __init__(self, path, cut_after_bytes=-1):
        self.size = MEMORY_SIZE
        try:
            have = os.stat(path)[6]
        except OSError:
            have = -1
        if have < MEMORY_SIZE:
            with open(path, "ab") as f:
                f.write(bytes(MEMORY_SIZE - max(have, 0)))
        self.f = open(path, "r+b")
        self.budget = cut_after_bytes  # bytes that may still be written; -1: no cut

    def read(self, addr, buf):
        self.f.seek(addr)
        self.f.readinto(buf)

    def write(self, addr, data):
        n = len(data)
        if self.budget >= 0:
            if n > self.budget:  # the cut falls inside this write: a torn write
                self.f.seek(addr)
                self.f.write(memoryview(data)[0:self.budget])
                self.f.flush()
                raise PowerCut()
            self.budget -= n
        self.f.seek(addr)
        self.f.write(data)


class Clock:
    def __init__(self, speed):
        self.speed = speed
        self.sim_us = 0  # simulated microseconds since boot
        self.simulated = False
        self.offset_ms = 0  # forced tick offset, to test wrap-around
        self._last = time.ticks_us()
        self._carry = 0.0

    def now_us(self):
        if not self.simulated:
            t = time.ticks_us()
            self._carry += time.ticks_diff(t, self._last) * self.speed
            self._last = t
            whole = int(self._carry)
            self.sim_us += whole
            self._carry -= whole
        return self.sim_us

    def advance_us(self, us):
        self.sim_us += us

    def follow_real_time(self):
        self._last = time.ticks_us()
        self._carry = 0.0
        self.simulated = False

    def ticks_ms(self):
        return (self.now_us() // 1000 + self.offset_ms) & (TICKS_PERIOD - 1)


class FifoAdc:
    """Ticks of 16 int16 counts from the simulator.

    A real board's ADC answers every tick, so a tick never fails only because the
    simulator's feed (another process, on a machine that may be busy) is late: in
    simulated time, time waits for the data; in real time a due tick waits up to
    LATE_MS of real time for them. A feed silent that long is dry: its reads fail at
    once (frames not sampled, a GAP) until data arrive again."""

    def __init__(self, path, clock):
        self.f = open(path, "rb")
        self.poller = select.poll()
        self.poller.register(self.f, select.POLLIN)
        self.clock = clock
        self.buf = bytearray(2 * N_INPUTS * 128)
        self.mv = memoryview(self.buf)
        self.views = [self.mv[32 * i:32 * i + 32] for i in range(len(self.buf) // 32)]
        self.pos = 0
        self.fill = 0
        self.inputs = bytearray(range(N_INPUTS))
        self.n = N_INPUTS
        self.dry = False  # the feed stayed silent for LATE_MS: fail at once until data
        self.late_waits = 0  # reads that had to wait for the feed (for tests)

    def configure(self, inputs):
        self.inputs = bytearray(inputs)
        self.n = len(inputs)

    def _refill(self):
        """Move the ticks the FIFO holds into `buf`, one tick per read: a blocking
        read of more than is there would wait for the rest (the unix port cannot read
        a FIFO without blocking), and the simulator writes whole ticks, so a FIFO that
        polls readable holds at least one. No allocation: the tick views are made once."""
        if self.pos:
            rest = self.fill - self.pos
            self.buf[0:rest] = self.mv[self.pos:self.fill]
            self.fill = rest
            self.pos = 0
        poll = self.poller.poll
        if not poll(0):
            if self.clock.simulated:
                wait = -1  # simulated time waits for the data
            elif self.dry:
                return
            else:
                wait = LATE_MS
                self.late_waits += 1
            if not poll(wait):
                self.dry = True
                return
        f = self.f
        views = self.views
        i = self.fill // 32
        while i < len(views):
            if not f.readinto(views[i]):
                self.dry = True  # end of file: the simulator has gone
                break
            i += 1
            self.dry = False
            if not poll(0):
                break
        self.fill = 32 * i

    @micropython.native
    def read(self):
        """Offset in `buf` of the next tick's 16 input words, or -1 (no data in time)."""
        pos = self.pos
        if self.fill - pos < 32:
            self._refill()
            pos = 0
            if self.fill < 32:
                return -1
        self.pos = pos + 32
        return pos


class FailingFifoAdc(FifoAdc):
    """Test hook (--gap-after N): every read after the first N fails."""

    def __init__(self, path, clock, fail_after):
        super().__init__(path, clock)
        self.left = fail_after

    def read(self):
        pos = super().read()
        self.left -= 1
        return pos if self.left >= 0 else -1


def open_raw_tty(path):
    """A tty (a pty slave) opened raw and non-blocking: reads return what has arrived.
    (The unix port's termios has no VMIN/VTIME names: Linux's indices are 6 and 5.)"""
    f = open(path, "r+b")
    fd = f.fileno()
    termios.setraw(fd)
    attrs = termios.tcgetattr(fd)
    attrs[6][getattr(termios, "VMIN", 6)] = 0
    attrs[6][getattr(termios, "VTIME", 5)] = 0
    termios.tcsetattr(fd, termios.TCSANOW, attrs)
    return f


class PtyUart:
    def __init__(self, path, clock, baud):
        self.f = open_raw_tty(path)
        self.clock = clock
        self.bytes_per_us = baud / 10 / 1e6 if baud else 0
        self.level = 0.0  # bytes in the modelled transmit FIFO
        self.t_us = clock.now_us()
        self.poller = select.poll()
        self.poller.register(self.f, select.POLLIN)

    def _drain(self):
        now = self.clock.now_us()
        self.level = max(0.0, self.level - (now - self.t_us) * self.bytes_per_us)
        self.t_us = now

    def write(self, data):
        n = len(data)
        if self.bytes_per_us:
            self._drain()
            n = min(n, int(TX_FIFO - self.level))
            if n <= 0:
                return 0
            self.level += n
        try:
            k = self.f.write(data[0:n] if n < len(data) else data)
        except OSError:
            return 0  # the other end is gone for now; the bytes are lost as on a wire
        return k or 0

    def tx_room_wait_us(self, want):
        """Simulated µs until `want` bytes fit in the transmit FIFO."""
        if not self.bytes_per_us:
            return 0
        self._drain()
        short = self.level + want - TX_FIFO
        return 0 if short <= 0 else int(short / self.bytes_per_us) + 1

    def readinto(self, buf):
        try:
            return self.f.readinto(buf) or 0
        except OSError:
            return 0

    def set_baud(self, baud):
        """Change speed as the board's UART does: the transmit FIFO drains at the old
        speed first (bounded wait), then the new speed applies to both directions. The
        speed is also set on the pty (termios), which is how the simulator's line
        learns it, as a UART's peer would by its clock (docs/SIM.md)."""
        for _ in range(1000):
            wait_us = self.tx_room_wait_us(TX_FIFO)
            if wait_us <= 0:
                break
            time.sleep_us(max(1, int(wait_us / self.clock.speed)))
        fd = self.f.fileno()
        attrs = termios.tcgetattr(fd)
        attrs[4] = attrs[5] = getattr(termios, "B%d" % baud)
        termios.tcsetattr(fd, termios.TCSANOW, attrs)
        self._drain()
        self.bytes_per_us = baud / 10 / 1e6 if self.bytes_per_us else 0


class UnixBoard:
    board_id = 0

    def __init__(self, memory, uart, adc, clock, logger_id):
        self.memory = memory
        self.uart = uart
        self.adc = adc
        self.clock = clock
        self._logger_id = logger_id
        self._timer = None
        self._period_us = 0
        self._next_us = 0
        self.led_state = 0
        self._pressed = 0

    # ticks that wrap as the board's do
    def ticks_ms(self):
        return self.clock.ticks_ms()

    @staticmethod
    def ticks_diff(a, b):
        return ((a - b + TICKS_HALF) & (TICKS_PERIOD - 1)) - TICKS_HALF

    def unique_id(self):
        return self._logger_id

    @staticmethod
    def random32():
        return struct.unpack("<I", os.urandom(4))[0]

    def buttons(self):
        """Presses since the last call (bit 0 start/stop, bit 1 mark): the unix port has
        no buttons, but the simulator presses them (`press`, main_unix --mark-tick)."""
        p, self._pressed = self._pressed, 0
        return p

    def press(self, bits):
        self._pressed |= bits

    def led(self, state):
        self.led_state = state

    def start_timer(self, hz, callback):
        self._timer = callback
        self._period_us = 1000000 // hz
        self._next_us = self.clock.now_us() + self._period_us

    def run_due_ticks(self):
        """Run the timer ticks that are due, at most CATCH_UP of them; True if more are
        due. A board's timer interrupts the main loop on time; this process may have
        been descheduled, and then catches up in bursts the main loop drains between,
        so that its frame queue does not overflow for the machine's sake."""
        now = self.clock.now_us()
        n = 0
        while self._timer is not None and now >= self._next_us:
            if n == CATCH_UP:
                return True
            self._timer()
            self._next_us += self._period_us
            n += 1
        return False

    def idle(self, max_ms):
        """Wait up to max_ms (simulated) for UART input, running timer ticks when due."""
        clock = self.clock
        deadline = clock.now_us() + max_ms * 1000
        while True:
            if self.run_due_ticks():
                return  # behind: let the main loop drain the frames first
            now = clock.now_us()
            if now >= deadline:
                return
            until = min(deadline, self._next_us) if self._timer else deadline
            # never negative: poll(-1) would sleep until UART input, not until a tick
            # that fell due while this process was descheduled (or waiting for its ADC);
            # rounded up: at x25 a tick is 0.2 ms real apart, and poll(0) would spin a
            # core; a wait of 1 ms runs the ticks due meanwhile together, as a busy
            # machine does anyway (UART input still wakes it at once)
            real_ms = max(0, int((until - now) / clock.speed / 1000 + 0.999))
            if self.uart.poller.poll(real_ms):
                self.run_due_ticks()
                return
