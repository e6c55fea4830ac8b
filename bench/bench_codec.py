"""Compression benchmark (issues 6 and 16): the logger's compressed encodings on the
simulator's signal sources (filtered and decimated to 20 Hz exactly as the logger does,
docs/FORMAT.md "Sampling") and on real instrument recordings from well-known packages
(bench/real_sensors.py, re-quantised to 12 bits), cut into pages exactly as the firmware
fills them (the host's reference encoders, which the tests hold byte-identical to the
firmware), against a FLAC-style reference coder (bench/flac_ref.py).

Figures per recording: bits per sample with every overhead (page headers, first frames,
tails, unused page space) for encoding 3 ("arice", the default) and encoding 2 ("rice",
the old one); the reference's bits per sample as FLAC's fixed-predictor subframes store
64-sample blocks ("flac": warm-up samples, subframe and Rice headers; no frame headers)
and as a kinder variant whose predictor history runs on across blocks ("flac+"); the
ratios arice / flac and arice / flac+. Then minutes of 16-channel flight in 512 KiB,
download time / flight time at 9600 baud, and on the MicroPython unix port the encoder's
µs per frame and the recorder's allocations.

    .venv/bin/python bench/bench_codec.py [--seconds 300] [--no-real]
"""
import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import flac_ref  # noqa: E402
import real_sensors  # noqa: E402
from ledl.store import codec  # noqa: E402
from ledlmodel import scenario_names, scenario_source  # noqa: E402
from ledlsim.signals import get_source  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
MICROPYTHON = Path(sys.executable).parent / "micropython"
N_CHANNELS, RATE_HZ = 16, 20
DATA_PAGES = 254  # 255 ring pages, one of them the flight's header page
LINE_BYTES_S = 9600 / 10 * 0.9917  # 8N1 at 9600 baud, measured efficiency
BLOCK = 10  # commit_frames: one commit every 0.5 s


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


def sim_sources(seconds):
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


def figures(x):
    new = codec.measure(x, BLOCK, "arice")
    old = codec.measure(x, BLOCK, "rice")
    ref = flac_ref.flac_bits_per_sample(x)
    kind = flac_ref.bits_per_sample(x)
    return dict(arice=new["bits_per_sample"], payload=new["payload_bits"],
                rice=old["bits_per_sample"], flac=ref, flacplus=kind,
                ratio=new["bits_per_sample"] / ref, ratio_plus=new["bits_per_sample"] / kind,
                samples=new["samples"])


HEAD = (f"  {'recording':24} {'ch':>3} {'frames':>6} {'arice':>6} {'payld':>6} {'rice':>6} "
        f"{'flac':>6} {'flac+':>6} {'/flac':>6} {'/flac+':>6}")


def row(name, x, m):
    return (f"  {name:24} {x.shape[1]:3d} {x.shape[0]:6d} {m['arice']:6.3f} {m['payload']:6.3f} "
            f"{m['rice']:6.3f} {m['flac']:6.3f} {m['flacplus']:6.3f} {m['ratio']:6.3f} "
            f"{m['ratio_plus']:6.3f}")


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seconds", type=float, default=300.0,
                   help="length of the synthetic flights (scenarios run their plan)")
    p.add_argument("--no-real", action="store_true", help="skip the real recordings")
    args = p.parse_args()
    print(f"bits/sample, every overhead counted; blocks/commits of {BLOCK} frames")
    print("simulator, 16 channels at 20 Hz:")
    print(HEAD)
    total = n_total = 0.0
    worst = worst_ratio = 0.0
    day = None
    for name, src, secs in sim_sources(args.seconds):
        x = logger_samples(src.next_ticks(int(secs * 200)))
        m = figures(x)
        print(row(name, x, m), flush=True)
        total += m["arice"] * m["samples"]
        n_total += m["samples"]
        worst = max(worst, m["arice"])
        worst_ratio = max(worst_ratio, m["ratio"])
        day = x if name == "day" else day
    mean = total / n_total
    print(f"simulator: {mean:.3f} bits/sample mean (worst {worst:.3f}; goal <= 4.8), "
          f"worst arice/flac {worst_ratio:.3f} (goal <= 1.05)")
    print(f"  {minutes_in_memory(mean):.1f} minutes of 16-channel flight in 512 KiB "
          f"(worst source {minutes_in_memory(worst):.1f}; goal >= 45; plain 12.7)")
    print(f"  download time / flight time at 9600 baud: {download_ratio(mean):.3f} "
          f"(worst {download_ratio(worst):.3f}; plain 0.71)")
    if not args.no_real:
        real = list(real_sensors.quantised())
        if not real:
            print("real recordings: not available (pip could not fetch the wheels)")
        else:
            print("real recordings (bench/real_sensors.py), re-quantised to 12 bits:")
            print(HEAD)
            worst = worst_ratio = 0.0
            for name, _rate, x in real:
                m = figures(x)
                print(row(name, x, m), flush=True)
                worst = max(worst, m["arice"])
                worst_ratio = max(worst_ratio, m["ratio"])
            print(f"real: worst {worst:.3f} bits/sample (goal <= 12.5), worst arice/flac "
                  f"{worst_ratio:.3f} (goal <= 1.05)")
    cost = firmware_costs(day)
    print("firmware on the unix port (day scenario):")
    print(f"  arice encoder (viper): {cost['encoder_us_per_frame']:.2f} us/frame")
    for enc in ("plain", "rice", "arice"):
        print(f"  recorder.add_frame, {enc}: {cost['recorder_us_per_frame_' + enc]:.2f} "
              f"us/frame, {cost['recorder_alloc_bytes_per_frame_' + enc]:.1f} bytes "
              "allocated/frame")


if __name__ == "__main__":
    main()
