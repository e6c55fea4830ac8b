"""Host decoding benchmark (issue 16): `ledl convert` of a full dump, 255 pages of one
50-minute 16-channel flight recorded by the real firmware on the MicroPython unix port,
in encoding 3 (arice, the default) and encoding 2 (rice). Prints the wall time of the
whole command (best of 3) and of its parts in-process: checking the pages, decoding them
into the flight (the numpy decoders), the rest (HDF5, HEX, imports).

    .venv/bin/python bench/bench_convert.py
"""
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_codec import logger_samples  # noqa: E402
from ledl.store.decode import decode_pages  # noqa: E402
from ledl.store.dump import DumpWriter, read_dump  # noqa: E402
from ledl.store.pages import check_page  # noqa: E402
from ledlsim.signals import get_source  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent
RECORD = """
import sys, array
from ledlfw.recorder import Recorder
from ledlfw.ring import Ring
from fakeboard import RamMemory
samples = array.array("H", open(sys.argv[1], "rb").read())
memory = RamMemory()
rec = Recorder(memory, Ring(memory, 0, 1), 16, 7)
rec.begin_flight(1, b'{"format":1,"rate_hz":20}', True, 10, sys.argv[3])
n = len(samples) // 16
for f in range(n):
    rec.add_frame(f, samples, f * 16)
rec.end_flight(n)
open(sys.argv[2], "wb").write(memory.data)
"""


def full_dump(tmp, x, encoding):
    script, src, mem = tmp / "record.py", tmp / "in.bin", tmp / f"{encoding}.bin"
    script.write_text(RECORD)
    src.write_bytes(np.asarray(x, "<i2").tobytes())
    subprocess.run([str(BIN / "micropython"), "-X", "heapsize=16M", str(script), str(src),
                    str(mem), encoding], check=True,
                   env={"MICROPYPATH": f"{ROOT / 'firmware'}:{ROOT / 'tests' / 'firmware'}"})
    image = mem.read_bytes()
    dump = tmp / encoding / "logger.dump"
    with DumpWriter(dump, 7) as w:
        w.append(0, image[:2048], 2)
        for a in range(2048, len(image), 2048):
            if image[a:a + 4] == b"LEDP":
                w.append(a, image[a:a + 2048], 0)
    return dump


def main():
    x = logger_samples(get_source("synthetic", 3).next_ticks(3000 * 200))
    print("ledl convert of a full dump (255 pages, 16 channels; wall seconds, best of 3):")
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        for encoding in ("arice", "rice"):
            dump = full_dump(tmp, x, encoding)
            walls = []
            for i in range(3):
                t0 = time.perf_counter()
                subprocess.run([str(BIN / "ledl"), "convert", str(dump), "-o",
                                str(tmp / f"out{encoding}{i}")], check=True,
                               capture_output=True)
                walls.append(time.perf_counter() - t0)
            records = read_dump(dump).page_records()
            t0 = time.perf_counter()
            pages = [check_page(r.data) for r in records]
            t1 = time.perf_counter()
            (flight,), _damaged = decode_pages(pages)
            t2 = time.perf_counter()
            print(f"  {encoding:5}: {min(walls):.2f} s ({len(flight.samples)} frames; "
                  f"page check {t1 - t0:.2f} s, decode {t2 - t1:.2f} s in-process)")
    print("  goal: <= 1 s")


if __name__ == "__main__":
    main()
