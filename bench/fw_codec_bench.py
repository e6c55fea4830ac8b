# MicroPython side of bench_codec.py: the rice encoder's cost per 20 Hz frame on the unix
# port (16 channels, blocks of 10 frames: plan + emit, amortised per frame) and what the
# recorder allocates per frame with each encoding (bytes and blocks, via gc).
#   micropython fw_codec_bench.py FRAMES.bin   (int16 frames, 16 channels, frame-major)
import array
import gc
import sys
import time
from ledlfw.codec import Coder
from ledlfw.recorder import Recorder
from ledlfw.ring import Ring
from fakeboard import RamMemory

NCH = 16
BLOCK = 10
with open(sys.argv[1], "rb") as f:
    frames = array.array("H", f.read())
n_frames = len(frames) // NCH


def encoder_us():
    coder = Coder(NCH, 60)
    out = bytearray(4096)
    best = None
    for _ in range(5):
        t0 = time.ticks_us()
        for start in range(0, n_frames - BLOCK, BLOCK):
            coder.restart(frames, start)  # not a page start each time, but the same work
            coder.plan(frames, start, BLOCK)
            coder.emit(out, 0, frames, start, BLOCK)
        dt = time.ticks_diff(time.ticks_us(), t0) / (n_frames // BLOCK * BLOCK)
        best = dt if best is None or dt < best else best
    return best


def recorder_cost(encoding):
    memory = RamMemory()
    rec = Recorder(memory, Ring(memory, 0, 1), NCH, 7)
    rec.begin_flight(1, b"{}", True, BLOCK, encoding)
    n = min(n_frames, 20 * 120)
    gc.collect()
    gc.disable()
    a0 = gc.mem_alloc()
    t0 = time.ticks_us()
    for f in range(n):
        rec.add_frame(f, frames, f * NCH)
    dt = time.ticks_diff(time.ticks_us(), t0) / n
    alloc = gc.mem_alloc() - a0
    gc.enable()
    return dt, alloc / n


print("encoder_us_per_frame %.2f" % encoder_us())
for enc in ("plain", "rice"):
    us, alloc = recorder_cost(enc)
    print("recorder_us_per_frame_%s %.2f" % (enc, us))
    print("recorder_alloc_bytes_per_frame_%s %.2f" % (enc, alloc))
