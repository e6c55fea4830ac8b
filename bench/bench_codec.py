"""Compression benchmark (issue 6): the compressed page encoding (encoding 2, "rice") on
the simulator's signal sources, filtered and decimated to 20 Hz exactly as the logger does
(docs/FORMAT.md "Sampling"), cut into pages exactly as the firmware fills them (the host's
reference encoder, which the tests hold byte-identical to the firmware).

Figures: bits per sample with every overhead (page headers, first frames, block headers,
padding, unused page space), minutes of 16-channel flight in 512 KiB, download time /
flight time at 9600 baud (link efficiency 0.9917, measured by bench_download.py), and
on the MicroPython unix port the encoder's µs per frame and the recorder's allocations.

    .venv/bin/python bench/bench_codec.py [--seconds 300]
"""
import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from ledl.store import codec
from ledlmodel import scenario_names, scenario_source
from ledlsim.signals import get_source

ROOT = Path(__file__).resolve().parents[1]
MICROPYTHON = Path(sys.executable).parent / "micropython"
N_CHANNELS, RATE_HZ = 16, 20
DATA_PAGES = 254  # 255 ring pages, one of them the flight's header page
LINE_BYTES_S = 9600 / 10 * 0.9917  # 8N1 at 9600 baud, measured efficiency
BLOCK = 10  # commit_frames: one block, one commit every 0.5 s


def logger_samples(ticks):
    """200 Hz ADC ticks -> the logger's 20 Hz samples (FORMAT.md "Sampling")."""
    x = np.clip(ticks.astype(np.int64), 0, 4095) << 12
    y = x[0].copy()
    out = [(y + 2048) >> 12]
    for i in range(1, len(x)):
        y = y + (((x[i] - y) * 37) >> 8)
        if i % 10 == 0:
            out.append((y + 2048) >> 12)
    return np.array(out, dtype=np.int16)


def sources(seconds):
    for name in ("synthetic", "synthetic-glide"):
        yield name, get_source(name, 1), seconds
    for name in scenario_names():
        src = scenario_source(name, 1)
        yield name, src, src.seconds


def minutes_in_memory(bits):
    return DATA_PAGES * 2048 * 8 / (bits * N_CHANNELS * RATE_HZ) / 60


def download_ratio(bits):
    return bits * N_CHANNELS * RATE_HZ / 8 / LINE_BYTES_S


def firmware_costs(samples):
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "frames.bin"
        path.write_bytes(np.asarray(samples, "<i2").tobytes())
        proc = subprocess.run(
            [str(MICROPYTHON), "-X", "heapsize=8M", str(ROOT / "bench" / "fw_codec_bench.py"),
             str(path)], cwd=ROOT, capture_output=True, text=True, check=True,
            env={"MICROPYPATH": f"{ROOT / 'firmware'}:{ROOT / 'tests' / 'firmware'}"})
    return {k: float(v) for k, v in (line.split() for line in proc.stdout.splitlines())}


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seconds", type=float, default=300.0,
                   help="length of the synthetic flights (scenarios run their plan)")
    args = p.parse_args()
    print(f"encoding 2 (rice), blocks of {BLOCK} frames, 16 channels at 20 Hz:")
    print(f"  {'source':18} {'s':>5} {'payload':>8} {'all-in':>7} {'min/512K':>9} "
          f"{'dl/flight':>9}")
    total_bits = total_samples = 0
    worst = 0.0
    day = None
    for name, src, secs in sources(args.seconds):
        x = logger_samples(src.next_ticks(int(secs * 200)))
        m = codec.measure(x, BLOCK)
        bits = m["bits_per_sample"]
        total_bits += bits * m["samples"]
        total_samples += m["samples"]
        worst = max(worst, bits)
        day = x if name == "day" else day
        print(f"  {name:18} {secs:5.0f} {m['payload_bits']:8.3f} {bits:7.3f} "
              f"{minutes_in_memory(bits):9.1f} {download_ratio(bits):9.3f}")
    mean = total_bits / total_samples
    print(f"all sources: {mean:.3f} bits/sample with every overhead (worst {worst:.3f}; "
          f"goal <= 6.5; plain 17.07)")
    print(f"  {minutes_in_memory(mean):.1f} minutes of 16-channel flight in 512 KiB "
          f"(worst source {minutes_in_memory(worst):.1f}; goal >= 33; plain 12.7)")
    print(f"  download time / flight time at 9600 baud: {download_ratio(mean):.3f} "
          f"(worst {download_ratio(worst):.3f}; goal <= 0.28; plain 0.71)")
    cost = firmware_costs(day)
    print("firmware on the unix port (day scenario):")
    print(f"  rice encoder (plan + emit, viper): {cost['encoder_us_per_frame']:.2f} us/frame, "
          "0 allocations (heap_lock test)")
    for enc in ("plain", "rice"):
        print(f"  recorder.add_frame, {enc}: {cost['recorder_us_per_frame_' + enc]:.2f} "
              f"us/frame, {cost['recorder_alloc_bytes_per_frame_' + enc]:.1f} bytes "
              "allocated/frame (the commits' memoryview slices and CRCs, as before)")


if __name__ == "__main__":
    main()
