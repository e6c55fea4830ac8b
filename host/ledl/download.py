"""Downloading a logger into its dump: plan, stream, verify, re-read (PROTOCOL.md).

Like a Campbell logger's "data since last collection": pages already verified in the
dump are not fetched again, except the last page of each flight, which may have grown.
Every verified page is appended (flushed and fsync'd) the moment it is complete, so a
download cut at any point loses nothing it has verified.
"""
import dataclasses
import time
from pathlib import Path

from . import formats as f
from .dump import DumpWriter, dump_path, read_dump
from .pages import check_page

RETRY_CHUNKS = (512, 256, 128)  # smaller chunks on a noisy line: an error costs less


@dataclasses.dataclass(frozen=True)
class Progress:
    done_bytes: int
    total_bytes: int
    elapsed_s: float

    @property
    def rate(self):
        """Data bytes per second so far."""
        return self.done_bytes / self.elapsed_s if self.elapsed_s > 0 else 0.0

    @property
    def eta_s(self):
        left = max(self.total_bytes - self.done_bytes, 0)
        return left / self.rate if self.rate else None


@dataclasses.dataclass
class DownloadReport:
    logger_id: int
    dump_path: Path
    baud: int
    flights: list  # the logger's LIST_FLIGHTS entries
    planned: int = 0  # pages the plan asked for
    skipped: int = 0  # pages already verified in the dump
    fetched: int = 0  # pages verified and appended
    reread: int = 0  # page reads after the first pass
    bad: list = dataclasses.field(default_factory=list)  # seqs recorded as damaged
    unread: list = dataclasses.field(default_factory=list)  # seqs never complete
    gone: list = dataclasses.field(default_factory=list)  # seqs the logger no longer has
    config_read: bool = False
    bytes: int = 0  # data bytes received, re-reads included
    useful_bytes: int = 0  # bytes appended to the dump
    elapsed_s: float = 0.0
    dump_repaired: str = ""  # torn tail cut off the existing dump, if any

    @property
    def efficiency(self):
        """Useful payload bytes / line capacity (8N1: baud/10 bytes a second)."""
        capacity = self.elapsed_s * self.baud / 10
        return self.useful_bytes / capacity if capacity else 0.0


def final_seqs(dump, flights):
    """Seqs the dump holds verified copies of that cannot change any more on the logger."""
    if dump is None:
        return set()
    last = {fl.last_seq for fl in flights}
    final = set()
    for info, _rec in dump.best_pages():
        if info.valid and (info.seq not in last or info.has_event(f.EventKind.END)):
            final.add(info.seq)
    return final


def plan(flights, have=(), everything=False):
    """The seqs to fetch: every page of every flight in memory, minus `have`."""
    have = set() if everything else set(have)
    seqs = []
    for fl in flights:
        seqs.extend(s for s in range(fl.first_seq, fl.last_seq + 1) if s not in have)
    return sorted(set(seqs))


def runs(seqs):
    """[(first, count)] of consecutive seqs: one READ_PAGES each (count fits u16)."""
    out = []
    for s in sorted(seqs):
        if out and s == out[-1][0] + out[-1][1] and out[-1][1] < 0xFFFF:
            out[-1][1] += 1
        else:
            out.append([s, 1])
    return [tuple(r) for r in out]


class _Assembly:
    """Pages being assembled from PAGE_DATA chunks."""

    def __init__(self):
        self.pages = {}  # seq -> (bytearray data, bytearray covered mask)
        self.gone = set()

    def add(self, chunk):
        data, mask = self.pages.setdefault(chunk.seq, (bytearray(f.PAGE_SIZE), bytearray(f.PAGE_SIZE)))
        end = min(chunk.offset + len(chunk.data), f.PAGE_SIZE)
        data[chunk.offset : end] = chunk.data[: end - chunk.offset]
        mask[chunk.offset : end] = b"\1" * (end - chunk.offset)

    def complete(self, seq):
        entry = self.pages.get(seq)
        return bytes(entry[0]) if entry and entry[1].count(1) == f.PAGE_SIZE else None


class Downloader:
    """One download session; `run()` returns the DownloadReport."""

    def __init__(self, client, out_dir, everything=False, chunk=0, retries=3,
                 progress=None, read_config=True):
        self.client = client
        self.out_dir = Path(out_dir)
        self.everything = everything
        self.chunk = chunk
        self.retries = retries
        self.progress = progress
        self.read_config = read_config
        self._t0 = time.monotonic()
        self._total = 0

    def run(self):
        ident = self.client.identify()
        flights = list(self.client.list_flights())
        path = dump_path(self.out_dir, ident.logger_id)
        existing = read_dump(path) if path.exists() else None
        report = DownloadReport(ident.logger_id, path, self.client.link.baud, flights)
        todo = plan(flights, final_seqs(existing, flights), self.everything)
        report.planned = len(todo)
        report.skipped = sum(fl.last_seq - fl.first_seq + 1 for fl in flights) - len(todo)
        self._total = f.PAGE_SIZE * (len(todo) + self.read_config)
        with DumpWriter(path, ident.logger_id) as writer:
            report.dump_repaired = writer.cut
            if self.read_config:
                report.config_read = self._read_config(writer, report)
            self._fetch_all(todo, writer, report)
        report.elapsed_s = time.monotonic() - self._t0
        return report

    def _tick(self, report, nbytes):
        report.bytes += nbytes
        if self.progress:
            elapsed = time.monotonic() - self._t0
            self.progress(Progress(report.bytes, max(self._total, report.bytes), elapsed))

    def _read_config(self, writer, report):
        for attempt in range(self.retries + 1):
            area, covered = bytearray(f.PAGE_SIZE), bytearray(f.PAGE_SIZE)
            for rtype, item in self.client.read_memory(0, f.PAGE_SIZE, self._chunk(attempt)):
                if rtype == f.Reply.MEMORY_DATA and item.address < f.PAGE_SIZE:
                    end = min(item.address + len(item.data), f.PAGE_SIZE)
                    area[item.address : end] = item.data[: end - item.address]
                    covered[item.address : end] = b"\1" * (end - item.address)
                    self._tick(report, len(item.data))
            if covered.count(1) == f.PAGE_SIZE:
                writer.append(0, bytes(area), f.RecordStatus.RAW)
                report.useful_bytes += f.PAGE_SIZE
                return True
        return False

    def _chunk(self, attempt):
        if attempt == 0:
            return self.chunk
        smaller = RETRY_CHUNKS[min(attempt, len(RETRY_CHUNKS)) - 1]
        return min(smaller, self.chunk) if self.chunk else smaller

    def _stream(self, seqs, chunk, report):
        got = _Assembly()
        for first, count in runs(seqs):
            for rtype, item in self.client.read_pages(first, count, chunk):
                if rtype == f.Reply.PAGE_DATA:
                    got.add(item)
                    self._tick(report, len(item.data))
                elif rtype == f.Reply.NO_PAGE:
                    got.gone.add(item.seq)
        return got

    def _fetch_all(self, todo, writer, report):
        pending, last_bad = list(todo), {}
        for attempt in range(self.retries + 1):
            if not pending:
                break
            if attempt:
                report.reread += len(pending)
                self._total += f.PAGE_SIZE * len(pending)
            got = self._stream(pending, self._chunk(attempt), report)
            retry = []
            for seq in pending:
                raw = got.complete(seq)
                if raw is None:
                    if seq in got.gone:
                        report.gone.append(seq)
                    else:
                        retry.append(seq)
                    continue
                info = check_page(raw)
                if info.valid and info.seq == seq:
                    writer.append(f.page_address(seq), raw, f.RecordStatus.VERIFIED)
                    report.fetched += 1
                    report.useful_bytes += f.PAGE_SIZE
                elif last_bad.get(seq) == raw:
                    # Same bytes twice through CRC-checked packets: damaged in memory.
                    self._record_bad(writer, report, seq, raw)
                else:
                    last_bad[seq] = raw
                    retry.append(seq)
            pending = retry
        for seq in pending:
            if seq in last_bad:
                self._record_bad(writer, report, seq, last_bad[seq])
            else:
                report.unread.append(seq)

    @staticmethod
    def _record_bad(writer, report, seq, raw):
        writer.append(f.page_address(seq), raw, f.RecordStatus.DAMAGED)
        report.bad.append(seq)
        report.useful_bytes += f.PAGE_SIZE


def download(client, out_dir, everything=False, chunk=0, retries=3, progress=None,
             read_config=True):
    """Download the logger behind `client` into OUT_DIR/<logger-id>/logger-<id>.dump."""
    return Downloader(client, out_dir, everything, chunk, retries, progress, read_config).run()
