"""Damaged dumps (issue 11): over many damaged copies of a real downloaded dump, the frames
lost beyond those in the records the damage touched (goal 0), and how often the loss is
reported (exit 8 of `ledl verify`) when frames were in fact lost (goal: always, except
a truncation exactly at a record boundary, which leaves a shorter intact dump that
nothing can tell from the original: counted apart; the next download fetches those
pages again if the logger still has them).

Kinds of damage, each applied to a fresh copy: a flipped bit, an overwritten span (1 B to
6 kB of random bytes), a zeroed 4 KiB block, a truncation anywhere, garbage appended,
random bytes in the 16-byte file header. The dump comes from a download of two flights
(rice-coded) through the simulated logger.

    .venv/bin/python bench/bench_damage.py [--dumps 120] [--seed 1]
"""
import argparse
import random
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from ledl.link.client import Client
from ledl.store.verify import load
from ledl.store.verify import assess
from ledl.transfer.download import download
from ledlsim.server import SimLogger

KINDS = ("bit", "span", "block", "truncate", "append", "header")


def damaged(blob, kind, rng):
    """(bytes, (start, end) touched) of one random damage of `kind`."""
    n, out = len(blob), bytearray(blob)
    if kind == "bit":
        pos = rng.randrange(n)
        out[pos] ^= 1 << rng.randrange(8)
        return bytes(out), (pos, pos + 1)
    if kind == "span":
        pos, size = rng.randrange(n), rng.randint(1, 6000)
        out[pos:pos + size] = bytes(rng.randrange(256) for _ in range(min(size, n - pos)))
        return bytes(out), (pos, min(pos + size, n))
    if kind == "block":
        k = rng.randrange((n + 4095) // 4096)
        out[4096 * k:4096 * (k + 1)] = bytes(len(out[4096 * k:4096 * (k + 1)]))
        return bytes(out), (4096 * k, 4096 * (k + 1))
    if kind == "truncate":
        pos = rng.randrange(n)
        return bytes(out[:pos]), (pos, n)
    if kind == "append":
        return blob + bytes(rng.randrange(256) for _ in range(rng.randint(1, 6000))), (n, n)
    for pos in rng.sample(range(16), rng.randint(1, 16)):
        out[pos] = rng.randrange(256)
    return bytes(out), (0, 0)


def page_frames(path):
    """[(record start, end, flight, first frame, samples)] of every verified data page."""
    dump, flights, _ = load(path)
    by = {fl.number: fl for fl in flights}
    out = []
    for info, rec in dump.best_pages():
        if info.valid and info.kind == 2:
            fl = by[info.flight]
            lo = info.first_frame - fl.start_frame
            out.append((rec.offset, rec.offset + 20 + len(rec.data), info.flight,
                        info.first_frame, fl.samples[lo:lo + info.n_frames].copy()))
    return out


def lost_frames(pages, path, touched):
    """(frames lost in untouched records, frames lost in touched ones)."""
    try:
        flights = {fl.number: fl for fl in load(path)[1]}
    except Exception:  # a dump too damaged to read at all: everything counts as touched
        return 0, sum(len(p[4]) for p in pages)
    beyond = within = 0
    for start, end, number, first, samples in pages:
        fl = flights.get(number)
        lo = None if fl is None else first - fl.start_frame
        same = fl is not None and 0 <= lo and lo + len(samples) <= len(fl.samples) and \
            np.array_equal(fl.samples[lo:lo + len(samples)], samples)
        if not same:
            if start < touched[1] and touched[0] < end:
                within += len(samples)
            else:
                beyond += len(samples)
    return beyond, within


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--dumps", type=int, default=120, help="damaged dumps (all kinds)")
    p.add_argument("--seed", type=int, default=1)
    args = p.parse_args()
    print(f"command: {' '.join([sys.executable, *sys.argv])}")
    rng = random.Random(args.seed)
    with tempfile.TemporaryDirectory() as tmp:
        with SimLogger(flights=[60, 40], speed=25, seed=21, start_time=1765600000.0) as sim:
            with Client.open(sim.port) as client:
                report = download(client, tmp)
        source = report.dump_path
        blob = source.read_bytes()
        pages = page_frames(source)
        frames = sum(len(x[4]) for x in pages)
        print(f"dump: {len(blob)} bytes, {len(pages)} data pages, {frames} frames")
        target = Path(tmp) / "damaged" / source.parent.name / source.name
        target.parent.mkdir(parents=True)
        # dumps, beyond, within, unreported, seconds, cut at a record boundary
        totals = {k: [0, 0, 0, 0, 0, 0] for k in KINDS}
        for i in range(args.dumps):
            kind = KINDS[i % len(KINDS)]
            bad, touched = damaged(blob, kind, rng)
            target.write_bytes(bad)
            t0 = time.perf_counter()
            beyond, within = lost_frames(pages, target, touched)
            boundary = False
            try:
                dump, flights, _ = load(target)
                reported = assess(dump, flights).lost
                boundary = kind == "truncate" and not dump.damage
            except Exception:
                reported = True  # refused as unreadable: the loss is plain
            t = totals[kind]
            t[5] += boundary
            reported |= boundary
            t[0] += 1
            t[1] += beyond
            t[2] += within
            t[3] += bool(within or beyond) and not reported
            t[4] += time.perf_counter() - t0
    ok = True
    for kind, (n, beyond, within, unreported, secs, boundary) in totals.items():
        ok &= beyond == 0 and unreported == 0
        cut = f" ({boundary} cut at a record boundary: undetectable)" if boundary else ""
        print(f"  {kind:9s} {n:3d} dumps: frames lost beyond the damaged records {beyond} "
              f"(goal 0), within them {within}; losses not reported {unreported} (goal 0)"
              f"{cut}; {1000 * secs / max(n, 1):.0f} ms a dump")
    total = sum(t[0] for t in totals.values())
    beyond = sum(t[1] for t in totals.values())
    print(f"{total} damaged dumps: {beyond} frames lost beyond the damaged records")
    print("all goals met" if ok else "SOME GOALS MISSED")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
