"""Download on a faulty line (issues 5 and 11): link efficiency of a 2-minute flight and
of a full memory at 9600 baud at bit error rates 0, 1e-5 and 1e-4, undetected corruption
over many faulty downloads, pages fetched twice after a disconnect, and the bytes on the
line of a full-memory download whose host is killed (SIGKILL) halfway, then run again,
directly and behind deep buffers (64 KiB; 256 KiB filled by a dead host's READ of every
page). The noisy line of issue 26 through an independent line model: bench_noisy.py.

Efficiency = payload / line capacity in simulated time: payload is every byte delivered
verified to the dump (the flight's pages, or 255 ring pages, + the config area), capacity
is 960 B/s from just before the first command to the last byte reaching the host. The
line runs in simulated time at a small speed-up (--flight-speed, --full-speed: the host's
timeouts and CPU time are real time, so a large speed-up overcharges them). Faults at BER
b: bit errors b toward the PC with dropped bytes at b/10, bit errors b/10 toward the
logger (the issue's line: 1e-4 / 1e-5 / 1e-5). Bursty (full memory): bursts of 16 random
bytes (64 flipped bits on average) at the rate giving the same mean bit error rate, both
ways. Goals: 2-minute flight >= 0.95 at 1e-5, >= 0.80 at 1e-4; full memory >= 0.99 at 0,
>= 0.95 at 1e-5, >= 0.85 at 1e-4 (bursty: 0.95, 0.60); resumed after a kill at half
<= 1.05 x payload on the line in all.

    .venv/bin/python bench/bench_faults.py [--speed 20] [--full-speed 4] [--downloads 100]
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
FLIGHT_S = 120.0  # the usual flight: rice-coded, ~32 kB
BURST_BYTES = 16
GOALS = {("flight", 0): 0.95, ("flight", 1e-5): 0.95, ("flight", 1e-4): 0.80,
         ("full", 0): 0.99, ("full", 1e-5): 0.95, ("full", 1e-4): 0.85,
         ("bursty", 1e-5): 0.95, ("bursty", 1e-4): 0.60}
RESUME_GOAL = 1.05


def line_faults(ber, bursty, seed):
    """Faults for (to_host, to_logger) at mean bit error rate `ber`."""
    if not ber:
        return [], []
    if bursty:
        rate = ber * 8 / (BURST_BYTES * 4)  # per byte; a burst flips 64 bits on average
        return ([Bursts(rate, BURST_BYTES, seed)], [Bursts(rate, BURST_BYTES, seed + 1)])
    return [BitErrors(ber, seed), DropBytes(ber / 10, seed + 2)], [BitErrors(ber / 10, seed + 1)]


def timed_download(sim, out, **kw):
    before = sim.line.stats()
    with Client.open(sim.port) as client:
        report = download(client, out, **kw)
    after = sim.line.stats()
    sim_s = after["last_to_host"] - before["sim_elapsed"]
    return report, sim_s


def full_memory(speed, ber, bursty, seconds=FULL_FLIGHT_S, encoding="plain"):
    to_host, to_logger = line_faults(ber, bursty, seed=11)
    with tempfile.TemporaryDirectory() as tmp:
        with SimLogger(flights=[seconds], speed=speed, seed=1, start_time=1765600000,
                       encoding=encoding, faults_to_host=to_host,
                       faults_to_logger=to_logger) as sim:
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


def resumed_after_kill(speed, buffer=0, dead_reads_all=False):
    """(bytes to the host / payload, complete, simulated s, bytes kept from the stale
    stream) of a full-memory download killed (SIGKILL) when half the pages are in the
    dump, then run again. `buffer`: bytes a serial server / radio link holds between
    logger and PC (the logger unpaced behind it); `dead_reads_all`: the dead host had
    asked for every page in one READ_PAGES (as ledl did before issue 26), so the stale
    stream fills the whole buffer."""
    import signal
    import subprocess

    from ledl.store.dump import dump_path

    with tempfile.TemporaryDirectory() as tmp:
        with SimLogger(flights=[FULL_FLIGHT_S], speed=speed, seed=1, start_time=1765600000,
                       encoding="plain", buffer=buffer) as sim:
            with Client.open(sim.port) as client:
                lid = client.identify().logger_id
            path = dump_path(tmp, lid)
            before, t0 = sim.line.to_host.bytes_out, sim.line.sim_elapsed()
            if dead_reads_all:
                code = (f"import time; from ledl.link.client import Client; "
                        f"c = Client.open({sim.port!r}); c.send_read_pages(0, 255); "
                        f"print('sent', flush=True); time.sleep(600)")
                proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE,
                                        text=True)
                proc.stdout.readline()
                wanted = lambda: len(sim.line.to_host.fifo) >= 0.9 * buffer  # noqa: E731
            else:
                proc = subprocess.Popen([sys.executable, "-m", "ledl.cli", "download",
                                         "--port", sim.port, "--out", tmp, "--no-convert"],
                                        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
                wanted = lambda: path.exists() and path.stat().st_size >= 128 * 2068  # noqa
            deadline = time.monotonic() + 1200
            while time.monotonic() < deadline and proc.poll() is None and not wanted():
                time.sleep(0.05)  # polling the dump's size, not timing anything
            proc.send_signal(signal.SIGKILL)
            proc.wait(10)
            with Client.open(sim.port) as client:
                report = download(client, tmp, baud_max=9600, patience=5)
            carried = sim.line.to_host.bytes_out - before
            took = sim.line.sim_elapsed() - t0
            memory = sim.memory_path.read_bytes()
        payload = 256 * 2048  # 255 ring pages and the configuration area
        wrong = corrupted_pages(report, memory)
    return carried / payload, report.complete and not wrong, took, report.stale_bytes


RESUMES = ((0, False), (64 * 1024, False), (256 * 1024, True))  # (buffer, dead reads all)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--speed", type=float, default=20.0,
                   help="simulated-time speed-up of the small downloads")
    p.add_argument("--full-speed", type=float, default=4.0,
                   help="speed-up of the full-memory downloads: the host's own CPU time "
                        "between requests counts this many times over in simulated time, "
                        "so a lower one measures the line more faithfully")
    p.add_argument("--flight-speed", type=float, default=2.0,
                   help="speed-up of the 2-minute flight downloads")
    p.add_argument("--downloads", type=int, default=100)
    p.add_argument("--skip-full", action="store_true", help="no full-memory downloads")
    p.add_argument("--only", choices=("flight", "full", "counts", "resume"),
                   help="run one part only")
    args = p.parse_args()
    print(f"command: {' '.join([sys.executable, *sys.argv])}")
    ok = True
    part = lambda name: args.only in (None, name)  # noqa: E731
    runs = [("flight", ber, False) for ber in (0, 1e-5, 1e-4)] if part("flight") else []
    if not args.skip_full and part("full"):
        runs += [("full", 0, False), ("full", 1e-5, False), ("bursty", 1e-5, True),
                 ("full", 1e-4, False), ("bursty", 1e-4, True)]
    for what, ber, bursty in runs:
        if what == "flight":
            speed = args.flight_speed
            report, eff, sim_s, wrong = full_memory(speed, ber, False, FLIGHT_S, None)
        else:
            speed = args.full_speed
            report, eff, sim_s, wrong = full_memory(speed, ber, bursty)
        goal = GOALS[(what, ber)] if (what, ber) in GOALS else GOALS[("full", ber)]
        ok &= eff >= goal and wrong == 0 and report.complete
        label = ("2-min flight" if what == "flight" else "full memory") + f" BER {ber:g}" + \
            (" bursty" if bursty else "")
        print(f"  {label:28s} x{speed:g} efficiency {eff:.4f} (goal >= {goal}) in "
              f"{sim_s:.0f} s; "
              f"{report.fetched} pages, {report.lost_packets} packets lost, "
              f"{report.repaired_packets} repaired, chunk {report.chunks[0]}->"
              f"{report.chunks[-1]} ({len(report.chunks) - 1} changes), "
              f"{wrong} corrupted", flush=True)
    totals = many_faulty_downloads(args.speed * 2, args.downloads if part("counts") else 0)
    ok &= totals["wrong"] == 0
    if part("counts"):
        print(f"{totals['downloads']} faulty downloads (BER 3e-4/1e-3, bursts, drops, "
              f"inserts): {totals['pages']} pages verified, {totals['wrong']} corrupted "
              f"undetected, {totals['repaired']} packets repaired, {totals['lost']} lost, "
              f"{totals['incomplete']} incomplete", flush=True)
    for what, (twice, complete, wrong) in (after_disconnects(args.speed).items()
                                           if part("counts") else ()):
        ok &= twice <= 1 and complete and not wrong
        print(f"after a 5 s {what} disconnect: {twice:.2f} pages fetched twice (goal <= 1), "
              f"{'complete' if complete else 'INCOMPLETE'}, {wrong} corrupted")
    for buffer, reads_all in RESUMES if not args.skip_full and part("resume") else ():
        ratio, complete, took, kept = resumed_after_kill(args.full_speed, buffer, reads_all)
        ok &= ratio <= RESUME_GOAL and complete
        where = f"behind a {buffer // 1024} KiB buffer" if buffer else "no buffer"
        dead = "a READ of every page" if reads_all else "ledl download at half"
        print(f"full memory, host SIGKILLed ({dead}), {where}, run again "
              f"(x{args.full_speed:g}): {ratio:.4f} x payload on the line in all (goal <= "
              f"{RESUME_GOAL}), {kept} B of the stale stream kept, "
              f"{'complete' if complete else 'INCOMPLETE'}, {took:.0f} s simulated", flush=True)
    print("all goals met" if ok else "SOME GOALS MISSED")


if __name__ == "__main__":
    main()
