# A board made of RAM for firmware tests on the unix port: memory, ADC, UART and clock
# are plain objects the tests drive step by step.
import array
import struct
from ledlfw.board_unix import PowerCut, TICKS_PERIOD, TICKS_HALF

MEMORY_SIZE = 524288


class RamMemory:
    def __init__(self, image=None, cut_after_bytes=-1):
        self.size = MEMORY_SIZE
        self.data = bytearray(image) if image is not None else bytearray(MEMORY_SIZE)
        self.budget = cut_after_bytes

    def read(self, addr, buf):
        n = len(buf)
        buf[0:n] = memoryview(self.data)[addr:addr + n]

    def write(self, addr, data):
        n = len(data)
        if self.budget >= 0:
            if n > self.budget:
                self.data[addr:addr + self.budget] = memoryview(data)[0:self.budget]
                self.budget = 0
                raise PowerCut()
            self.budget -= n
        self.data[addr:addr + n] = data


class FakeAdc:
    """Every tick hands over `levels` (one count per ADC input); reads fail while
    `failing` is true."""

    def __init__(self, n_inputs=16):
        self.levels = array.array("H", [2048] * n_inputs)
        self.buf = bytearray(2 * n_inputs)
        self.failing = False
        self.ticks = 0

    def configure(self, inputs):
        pass  # every input is "converted"

    def read(self):
        self.ticks += 1
        if self.failing:
            return -1
        buf = self.buf
        levels = self.levels
        for i in range(len(levels)):
            buf[2 * i] = levels[i] & 255
            buf[2 * i + 1] = levels[i] >> 8
        return 0


class FakeUart:
    def __init__(self, tx_room=1 << 30):
        self.inbox = bytearray()  # bytes the host sent, not yet read by the logger
        self.sent = bytearray()  # bytes the logger wrote
        self.tx_room = tx_room  # bytes accepted per write call

    def readinto(self, buf):
        n = min(len(buf), len(self.inbox))
        buf[0:n] = self.inbox[0:n]
        self.inbox = self.inbox[n:]
        return n

    def write(self, data):
        n = min(len(data), self.tx_room)
        self.sent.extend(data[0:n])
        return n

    def take(self):
        out = bytes(self.sent)
        self.sent = bytearray()
        return out


class FakeBoard:
    board_id = 0

    def __init__(self, memory=None, logger_id=0x12345678):
        self.memory = memory if memory is not None else RamMemory()
        self.adc = FakeAdc()
        self.uart = FakeUart()
        self.ms = 0
        self._id = logger_id
        self._rand = 0x9E3779B9
        self.pressed = 0
        self.led_state = 0
        self.timer = None

    def ticks_ms(self):
        return self.ms & (TICKS_PERIOD - 1)

    @staticmethod
    def ticks_diff(a, b):
        return ((a - b + TICKS_HALF) & (TICKS_PERIOD - 1)) - TICKS_HALF

    def unique_id(self):
        return self._id

    def random32(self):
        self._rand = (self._rand * 1103515245 + 12345) & 0xFFFFFFFF
        return self._rand

    def buttons(self):
        p, self.pressed = self.pressed, 0
        return p

    def led(self, state):
        self.led_state = state

    def start_timer(self, hz, callback):
        self.timer = callback

    def idle(self, ms):
        pass


def plain(logger):
    """The logger set to the plain encoding: for tests whose arithmetic is plain pages
    (60 frames each); the compressed encoding has its own tests (test_codec.py)."""
    logger.set_config({"encoding": "plain"})
    return logger


def run_ticks(logger, board, n):
    """n oversample ticks (5 ms each), draining frames as the main loop would."""
    for i in range(n):
        board.ms += 5
        logger.sampler.tick()
        if i % 10 == 9:
            logger.drain()
    logger.drain()


def ask(board, logger, ptype, seq=1, payload=b"", polls=4000):
    """Send one command packet over the fake UART; every well-formed packet sent back."""
    board.uart.inbox.extend(packet(ptype, seq, payload))
    for _ in range(polls):
        logger.server.poll()
        if not logger.server.busy() and not board.uart.inbox:
            break
    return parse_packets(board.uart.take())


def packet(ptype, seq, payload=b""):
    import binascii
    body = bytes([ptype, seq]) + struct.pack("<H", len(payload)) + payload
    return b"\xeb\x90" + body + struct.pack("<I", binascii.crc32(body))


def parse_packets(data):
    """[(type, seq, payload)] of every well-formed packet in data, in order."""
    import binascii
    out = []
    i = 0
    while i + 10 <= len(data):
        if data[i] != 0xEB or data[i + 1] != 0x90:
            i += 1
            continue
        n = data[i + 4] | data[i + 5] << 8
        end = i + 6 + n
        if end + 4 <= len(data) and \
                struct.unpack("<I", data[end:end + 4])[0] == binascii.crc32(data[i + 2:end]):
            out.append((data[i + 2], data[i + 3], bytes(data[i + 6:end])))
            i = end + 4
        else:
            i += 1
    return out
