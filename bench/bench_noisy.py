"""Download through an independent noisy line (issue 26): link efficiency of a 2-minute
flight at 9600 baud with bit errors 1e-4 and dropped bytes 1e-5 both ways, the
simulated logger unpaced behind the line (`noisy_line.NoisyLine`, not the simulator's
own line), x2 speed.

Efficiency = payload (the flight's pages and the configuration area, delivered verified
to the dump) / line capacity (960 B/s on the line's own clock, from just before the
first command to the last byte reaching the host). Goal >= 0.85; the best packet size
alone allows ~0.92 at 1e-4 (link/adapt.py). The buffer depth (--depth) is the line's
own, beyond the ~20 KiB each pty holds.

    .venv/bin/python bench/bench_noisy.py [--runs 3] [--ber 1e-4] [--drop 1e-5] [--depth N]
"""
import argparse
import sys
import tempfile

from noisy_line import NoisyLine

from ledl.link.client import Client
from ledl.store.dump import read_dump
from ledl.transfer.download import download
from ledlsim.server import SimLogger

FLIGHT_S = 120.0  # the usual flight: ~28 kB with the configuration area
GOAL = 0.85
LINE_BYTES_S = 960.0  # 9600 baud, 8N1


def one_run(seed, ber, drop, speed, depth):
    with tempfile.TemporaryDirectory() as tmp:
        with SimLogger(flights=[FLIGHT_S], speed=speed, baud=0, seed=1,
                       start_time=1765600000) as sim:
            with NoisyLine(sim.port, speed=speed, ber=ber, drop=drop, seed=seed,
                           depth=depth) as line:
                t0 = line.clock()
                with Client.open(line.port) as client:
                    report = download(client, tmp, baud_max=9600, patience=30)
                line_s = line.down.last_at - t0
                carried = line.down.delivered
                spoilt = (line.down.flipped, line.down.dropped, line.up.flipped,
                          line.up.dropped)
            memory = sim.memory_path.read_bytes()
        wrong = sum(info.valid and rec.data != memory[rec.address:rec.address + 2048]
                    for info, rec in read_dump(report.dump_path).best_pages())
    return report, report.useful_bytes / (line_s * LINE_BYTES_S), line_s, carried, wrong, \
        spoilt


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--runs", type=int, default=3)
    p.add_argument("--ber", type=float, default=1e-4)
    p.add_argument("--drop", type=float, default=1e-5)
    p.add_argument("--speed", type=float, default=2.0)
    p.add_argument("--depth", type=int, default=None,
                   help="bytes the line itself holds per direction (default: unbounded)")
    args = p.parse_args()
    print(f"command: {' '.join([sys.executable, *sys.argv])}")
    ok = True
    for run in range(args.runs):
        report, eff, line_s, carried, wrong, spoilt = one_run(7 + run, args.ber, args.drop,
                                                              args.speed, args.depth)
        ok &= eff >= GOAL and report.complete and not wrong
        print(f"  run {run + 1}: efficiency {eff:.4f} (goal >= {GOAL}) in {line_s:.1f} s; "
              f"{report.useful_bytes} B payload, {carried} B on the line to the host, "
              f"{report.requests} requests, {report.lost_packets} packets lost, "
              f"{report.repaired_packets} repaired, chunk "
              f"{'→'.join(map(str, report.chunks))}, "
              f"{'complete' if report.complete else 'INCOMPLETE'}, {wrong} corrupted; line: "
              f"{spoilt[0]} bits flipped, {spoilt[1]} bytes dropped to the host, "
              f"{spoilt[2]} / {spoilt[3]} to the logger", flush=True)
    print("goal met" if ok else "GOAL MISSED")


if __name__ == "__main__":
    main()
