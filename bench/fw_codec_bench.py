# MicroPython side of bench_codec.py: the arice encoder's cost per 20 Hz frame on the
# unix port (16 channels, commits of 10 frames, one page after another, amortised per
# frame) and what the recorder allocates per frame with each encoding (bytes, via gc).
#   micropython fw_codec_bench.py FRAMES.bin   (int16 frames, 16 channels, frame-major)
import array
import gc
import sys
import time
from ledlfw.arice import Coder
from ledlfw.recorder import Recorder
from ledlfw.ring import Ring
from fakeboard import RamMemory

NCH = 16
BLOCK = 10
with open(sys.argv[1], "rb") as f:
    frames = array.array("H", f.read())
n_frames = len(frames) // NCH


def encoder_us():
    coder = Coder(NCH, 128)
    out = bytearray(2048 + 128)
    best = None
    for _ in range(5):
        t0 = time.ticks_us()
        start = 0
        while start < n_frames - BLOCK:
            coder.start(out, frames, start)
            start += 1
            while start < n_frames - BLOCK:
                got = coder.put(out, frames, start, BLOCK, 2048)
                start += got
                if got < BLOCK:
                    break
        dt = time.ticks_diff(time.ticks_us(), t0) / start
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
for enc in ("plain", "rice", "arice"):
    us, alloc = recorder_cost(enc)
    print("recorder_us_per_frame_%s %.2f" % (enc, us))
    print("recorder_alloc_bytes_per_frame_%s %.2f" % (enc, alloc))
