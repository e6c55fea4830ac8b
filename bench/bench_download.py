"""Download benchmark (issue 3): link efficiency of a full-memory download at 9600 baud,
and the whole-process time of `ledl convert` on the full 512 KiB dump.

Efficiency = payload bytes / (elapsed simulated time x 960 B/s), the payload being every
byte of logger memory delivered verified to the dump (255 ring pages + the config area).
The line runs in simulated time (--speed) so the benchmark takes a minute, not nine;
elapsed time is measured on the simulated line clock, from just before IDENTIFY to the
last byte of the last reply reaching the host.

    .venv/bin/python bench/bench_download.py [--speed 10]
"""
import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from ledl.link.client import Client
from ledl.transfer.download import download
from ledlsim.server import SimLogger

# 254 plain data pages of 3 s + the header page fill the ring. The link does not care
# what the pages hold; plain pages fill it with the shortest fast-forwarded flight.
FULL_FLIGHT_S = 254 * 3.0


def full_memory_download(speed, baud=9600):
    with tempfile.TemporaryDirectory() as tmp:
        with SimLogger(flights=[FULL_FLIGHT_S], speed=speed, baud=baud, seed=1,
                       encoding="plain", start_time=1765600000) as sim:
            before = sim.line.stats()
            with Client.open(sim.port, baud) as client:
                report = download(client, tmp)
            after = sim.line.stats()
        # until the last byte reached the host: the host's own work after it (closing
        # the dump) is not line time, and at --speed X it would count X times over
        sim_s = after["last_to_host"] - before["sim_elapsed"]
        payload = report.useful_bytes
        dump = report.dump_path
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "ledl.cli", "convert", str(dump), "--out",
                        str(Path(tmp) / "out")], check=True, capture_output=True)
        convert_s = time.perf_counter() - t0
    return report, payload, sim_s, convert_s


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--speed", type=float, default=10.0)
    args = p.parse_args()
    report, payload, sim_s, convert_s = full_memory_download(args.speed)
    eff = payload / (sim_s * 9600 / 10)
    print(f"full-memory download at 9600 baud (simulated x{args.speed:g}):")
    print(f"  {report.fetched} pages verified, {report.reread} re-read, {len(report.bad)} "
          f"damaged; {payload} B payload in {sim_s:.1f} s simulated")
    print(f"  link efficiency {eff:.4f} (goal >= 0.99; MAVLink <= 0.83, XMODEM-1K ~0.985)")
    print(f"ledl convert of the full dump, whole process: {convert_s:.2f} s (goal <= 1 s)")


if __name__ == "__main__":
    main()
