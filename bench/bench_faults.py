"""Download on a faulty line (issue 5): efficiency of a full-memory download at 9600 baud
at bit error rates 0, 1e-5 and 1e-4 (uniform and bursty, both directions), undetected
corruption over many faulty downloads, and pages fetched twice after a disconnect.

Efficiency = payload / line capacity in simulated time: payload is every byte of logger
memory delivered verified to the dump (255 ring pages + the config area), capacity is
960 B/s from just before IDENTIFY to the last byte reaching the host. Bursty: bursts of
16 random bytes (64 flipped bits on average) at the rate giving the same mean bit error
rate. Goals: >= 0.99, >= 0.95, >= 0.60.

    .venv/bin/python bench/bench_faults.py [--speed 20] [--full-speed 10] [--downloads 100]
"""
import argparse
import random
import sys
import tempfile
import time

from ledl.link.client import Client
from ledl.transfer.download import download
from ledl.store.dump import read_dump
from ledlsim.line import BitErrors, Bursts, DropBytes, InsertBytes
from ledlsim.server import SimLogger

FULL_FLIGHT_S = 254 * 3.0  # 254 data pages of 3 s + the header page fill the ring
BURST_BYTES = 16
GOALS = {0: 0.99, 1e-5: 0.95, 1e-4: 0.60}


def line_faults(ber, bursty, seed):
    """Faults for (to_host, to_logger) at mean bit error rate `ber`."""
    if not ber:
        return [], []
    if bursty:
        rate = ber * 8 / (BURST_BYTES * 4)  # per byte; a burst flips 64 bits on average
        return ([Bursts(rate, BURST_BYTES, seed)], [Bursts(rate, BURST_BYTES, seed + 1)])
    return [BitErrors(ber, seed)], [BitErrors(ber, seed + 1)]


def timed_download(sim, out, **kw):
    before = sim.line.stats()
    with Client.open(sim.port) as client:
        report = download(client, out, **kw)
    after = sim.line.stats()
    sim_s = after["last_to_host"] - before["sim_elapsed"]
    return report, sim_s


def full_memory(speed, ber, bursty):
    to_host, to_logger = line_faults(ber, bursty, seed=11)
    with tempfile.TemporaryDirectory() as tmp:
        with SimLogger(flights=[FULL_FLIGHT_S], speed=speed, seed=1, start_time=1765600000,
                       encoding="plain", faults_to_host=to_host, faults_to_logger=to_logger) as sim:
            report, sim_s = timed_download(sim, tmp, baud_max=9600)
            memory = sim.memory_path.read_bytes()
        wrong = corrupted_pages(report, memory)
    return report, report.useful_bytes / (sim_s * 960), sim_s, wrong


def corrupted_pages(report, memory):
    """Verified pages in the dump whose bytes differ from the logger's memory."""
    wrong = 0
    for info, rec in read_dump(report.dump_path).best_pages():
        if info.valid and rec.data != memory[rec.address:rec.address + 2048]:
            wrong += 1
    return wrong


def many_faulty_downloads(speed, n):
    """n downloads of a small memory, each through different heavy faults."""
    rng = random.Random(5)
    totals = dict(downloads=0, pages=0, wrong=0, repaired=0, lost=0, incomplete=0)
    with SimLogger(flights=[12], speed=speed, seed=3, encoding="plain") as sim:
        memory = sim.memory_path.read_bytes()
        for i in range(n):
            kind = ("ber", "burst", "mixed")[i % 3]
            ber = rng.choice((3e-4, 1e-3))
            seed = 1000 + 2 * i
            if kind == "ber":
                faults = [BitErrors(ber, seed)]
            elif kind == "burst":
                faults = [Bursts(ber / 8, BURST_BYTES, seed)]
            else:
                faults = [BitErrors(ber / 2, seed), DropBytes(1e-4, seed + 7),
                          InsertBytes(1e-4, seed + 9), Bursts(ber / 16, 8, seed + 3)]
            sim.line.to_host.faults[:] = faults + [sim.line.to_host.silence]
            sim.line.to_logger.faults[:] = [BitErrors(ber, seed + 1), sim.line.to_logger.silence]
            with tempfile.TemporaryDirectory() as tmp:
                report, _s = timed_download(sim, tmp, baud_max=9600, patience=30)
                totals["wrong"] += corrupted_pages(report, memory)
            totals["downloads"] += 1
            totals["pages"] += report.fetched
            totals["repaired"] += report.repaired_packets
            totals["lost"] += report.lost_packets
            totals["incomplete"] += not report.complete
    return totals


def after_disconnects(speed):
    """Pages fetched twice when the cable is pulled, and when the USB adapter is."""
    out = {}
    for what in ("cable", "usb"):
        with tempfile.TemporaryDirectory() as tmp:
            link = f"{tmp}/ttyLEDL"
            with SimLogger(flights=[60], speed=speed, seed=4, link=link,
                           encoding="plain") as sim:
                import threading

                def fault():
                    deadline = time.monotonic() + 60
                    while sim.line.to_host.bytes_out < 20000 and time.monotonic() < deadline:
                        time.sleep(0.002)
                    t0 = sim.line.sim_elapsed()
                    sim.disconnect() if what == "cable" else sim.unplug()
                    while sim.line.sim_elapsed() < t0 + 5.0:
                        time.sleep(0.002)
                    sim.reconnect() if what == "cable" else sim.replug()

                thread = threading.Thread(target=fault, daemon=True)
                thread.start()
                with Client.open(link) as client:
                    report = download(client, tmp, baud_max=9600)
                thread.join(60)
                memory = sim.memory_path.read_bytes()
            out[what] = (report.pages_fetched_twice, report.complete,
                         corrupted_pages(report, memory))
    return out


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--speed", type=float, default=20.0,
                   help="simulated-time speed-up of the small downloads")
    p.add_argument("--full-speed", type=float, default=10.0,
                   help="speed-up of the full-memory downloads: the host's own CPU time "
                        "between requests counts this many times over in simulated time, "
                        "so a lower one measures the line more faithfully")
    p.add_argument("--downloads", type=int, default=100)
    p.add_argument("--skip-full", action="store_true", help="only the counts")
    args = p.parse_args()
    print(f"command: {' '.join([sys.executable, *sys.argv])}")
    print(f"full-memory download at 9600 baud, faults both ways "
          f"(simulated x{args.full_speed:g}):")
    ok = True
    for ber, bursty in ([] if args.skip_full else
                        [(0, False), (1e-5, False), (1e-5, True), (1e-4, False),
                         (1e-4, True)]):
        report, eff, sim_s, wrong = full_memory(args.full_speed, ber, bursty)
        goal = GOALS[ber]
        ok &= eff >= goal and wrong == 0 and report.complete
        label = f"BER {ber:g}" + (" bursty" if bursty else (" uniform" if ber else ""))
        print(f"  {label:18s} efficiency {eff:.4f} (goal >= {goal}) in {sim_s:.0f} s; "
              f"{report.fetched} pages, {report.lost_packets} packets lost, "
              f"{report.repaired_packets} repaired, chunk {report.chunks[0]}->"
              f"{report.chunks[-1]} ({len(report.chunks) - 1} changes), "
              f"{wrong} corrupted", flush=True)
    totals = many_faulty_downloads(args.speed * 2, args.downloads)
    ok &= totals["wrong"] == 0
    print(f"{totals['downloads']} faulty downloads (BER 3e-4/1e-3, bursts, drops, inserts): "
          f"{totals['pages']} pages verified, {totals['wrong']} corrupted undetected, "
          f"{totals['repaired']} packets repaired, {totals['lost']} lost, "
          f"{totals['incomplete']} incomplete", flush=True)
    for what, (twice, complete, wrong) in after_disconnects(args.speed).items():
        ok &= twice <= 1 and complete and not wrong
        print(f"after a 5 s {what} disconnect: {twice:.2f} pages fetched twice (goal <= 1), "
              f"{'complete' if complete else 'INCOMPLETE'}, {wrong} corrupted")
    print("all goals met" if ok else "SOME GOALS MISSED")


if __name__ == "__main__":
    main()
