# MicroPython side of bench_firmware.py: µs per 20 Hz frame (16 channels: 10 oversamples,
# filter, decimation, frame queue, page write and commits), on RAM and on the file memory.
import sys
import time
import micropython
from ledlfw.logger import Logger
from ledlfw.board_unix import FileMemory
sys.path.append("tests/firmware")
from fakeboard import FakeBoard, RamMemory


class BufferAdc:
    """16 input words a tick from a preallocated buffer, handed over as the unix board's
    FIFO ADC does: what the sampler costs without the simulator's FIFO I/O."""

    def __init__(self):
        self.buf = bytearray(32 * 200)
        for i in range(len(self.buf) // 2):
            v = (i * 37) % 4096
            self.buf[2 * i] = v & 255
            self.buf[2 * i + 1] = v >> 8
        self.pos = 0
        self.inputs = bytearray(range(16))
        self.n = 16

    def configure(self, inputs):
        pass  # the sampler picks the inputs from the words, as with the unix board

    @micropython.native
    def read(self):
        pos = self.pos
        nxt = pos + 32
        self.pos = 0 if nxt == len(self.buf) else nxt
        return pos


def bench(memory, frames, encoding):
    board = FakeBoard(memory)
    board.adc = BufferAdc()
    lg = Logger(board)
    lg.set_config({"encoding": encoding})
    lg.start()
    tick = lg.sampler.tick
    drain = lg.drain
    t0 = time.ticks_us()
    for _ in range(frames):
        for _ in range(10):
            tick()
        drain()
    dt = time.ticks_diff(time.ticks_us(), t0)
    lg.stop()
    return dt / frames


frames = 60 * 20 * 2  # two minutes of flight a run; the encodings take turns, 15 runs
# each, and the best is reported, as timeit does, because other processes on the
# machine only ever add time (interleaving keeps a burst of load from favouring one)
ENCODINGS = ("plain", "rice", "arice")
ram = {enc: [] for enc in ENCODINGS}
for _ in range(15):
    for enc in ENCODINGS:
        ram[enc].append(bench(RamMemory(), frames, enc))
for enc in ENCODINGS:
    f = sorted(bench(FileMemory(sys.argv[1]), frames, enc) for _ in range(5))
    r = sorted(ram[enc])
    print("us_per_frame_ram_%s %.2f" % (enc, r[0]))
    print("us_per_frame_ram_median_%s %.2f" % (enc, r[len(r) // 2]))
    print("us_per_frame_file_%s %.2f" % (enc, f[0]))
