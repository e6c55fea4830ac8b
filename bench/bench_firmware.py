"""Firmware benchmark (issue 2): µs per 20 Hz frame on the MicroPython unix port, and how
many minutes of 16-channel recording the 512 KiB memory holds with the plain encoding.

    .venv/bin/python bench/bench_firmware.py
"""
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MICROPYTHON = Path(sys.executable).parent / "micropython"


def frame_cost():
    with tempfile.TemporaryDirectory() as tmp:
        proc = subprocess.run(
            [str(MICROPYTHON), "-X", "heapsize=8M", str(ROOT / "bench" / "fw_frame_bench.py"),
             str(Path(tmp) / "mem.bin")],
            cwd=ROOT, env={"MICROPYPATH": f"{ROOT / 'firmware'}:{ROOT / 'tests' / 'firmware'}"},
            capture_output=True, text=True, check=True)
    return dict(line.split() for line in proc.stdout.splitlines())


def plain_capacity_minutes(n_channels=16, rate_hz=20):
    ring_pages, payload = 255, 1920
    frames_per_page = payload // (2 * n_channels)
    data_pages = ring_pages - 1  # one flight: one header page
    return data_pages * frames_per_page / rate_hz / 60


def main():
    cost = frame_cost()
    print("firmware frame cost (unix port, 16 ch, 10x oversampling, filter, page write):")
    for enc in ("plain", "rice", "arice"):
        print(f"  {enc:5s}: {float(cost['us_per_frame_ram_' + enc]):.2f} us/frame with RAM "
              f"memory, best of 15 (median {float(cost['us_per_frame_ram_median_' + enc]):.2f};"
              f" goal <= 10); {float(cost['us_per_frame_file_' + enc]):.2f} with the unix "
              f"board's file memory")
    print(f"plain encoding: {plain_capacity_minutes():.1f} minutes of 16-channel 20 Hz "
          f"recording in 512 KiB (one flight)")


if __name__ == "__main__":
    main()
