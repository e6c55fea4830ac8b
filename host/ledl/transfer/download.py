"""Downloading a logger into its dump: plan, fetch, verify, append (PROTOCOL.md).

Like a Campbell logger's "data since last collection": pages already verified in the
dump, and final, are not fetched again (`final_seqs`). Every verified page is appended
(flushed and fsync'd) the moment it is complete, so a download cut at any point (cable,
Ctrl-C, SIGKILL) loses nothing it has verified, and the next run resumes from there.
The fetching itself (selective re-reads, adaptive packet size) is in fetch.py; the
connection (baud negotiation, fallback, reconnects) in session.py.
"""
import dataclasses
import time
from pathlib import Path

from .. import formats as f
from ..link.adapt import ChunkPolicy
from ..store.dump import DumpWriter, dump_path, read_dump
from ..store.lock import FolderLock
from ..errors import LedlError, LinkError
from ..link.fetch import Fetcher
from ..link.targets import CONFIG, Target
from ..store.pages import check_page
from ..store.verify import seq_ranges
from ..link.session import NoLogger, Session

PATIENCE_S = 60.0  # how long a download waits for a silent or vanished line
PACED_SLACK = 1.02  # a paced line carries at most its capacity; 2 % for the clocks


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
    skipped: int = 0  # pages already verified (and final) in the dump
    fetched: int = 0  # pages verified and appended
    reread: int = 0  # pages that needed more than one request
    bad: list = dataclasses.field(default_factory=list)  # seqs recorded as damaged
    unread: list = dataclasses.field(default_factory=list)  # seqs never complete
    gone: list = dataclasses.field(default_factory=list)  # seqs the logger no longer has
    config_read: bool = False  # the configuration area is in the dump (read, or unchanged)
    config_unchanged: bool = False  # its slot headers matched the dump's copy: not re-read
    bytes: int = 0  # data bytes received, re-reads and duplicates included
    duplicate_bytes: int = 0  # data bytes received for bytes already held
    useful_bytes: int = 0  # bytes appended to the dump
    requests: int = 0  # READ_PAGES / READ_MEMORY sent
    lost_packets: int = 0  # data packets that never arrived intact
    repaired_packets: int = 0  # data packets with one flipped bit, repaired
    chunks: list = dataclasses.field(default_factory=list)  # packet sizes used, in order
    bauds: list = dataclasses.field(default_factory=list)  # line speeds used, in order
    reconnects: int = 0  # times the port vanished and was opened again
    stalls: int = 0  # rounds in which nothing came in
    elapsed_s: float = 0.0
    capacity_bytes: float = 0.0  # what the line could have carried meanwhile
    dump_damage: str = ""  # damage the existing dump had (kept as found, never cut)
    interrupted: bool = False  # stopped by Ctrl-C (what was verified is in the dump)
    stale_bytes: int = 0  # bytes kept from the stream a dead host left running
    line_bytes: int = 0  # bytes that came in on the line, framing and garbage included

    @property
    def efficiency(self):
        """Useful payload bytes / line capacity (8N1: baud/10 bytes a second)."""
        return self.useful_bytes / self.capacity_bytes if self.capacity_bytes else 0.0

    @property
    def line_overrun(self):
        """How many times more the line carried than its baud allows in the time taken
        (> 1: not a paced serial line: an unpaced or sped-up simulator, a USB device
        that ignores the baud), or 0 when it did not."""
        ratio = self.line_bytes / self.capacity_bytes if self.capacity_bytes else 0.0
        return ratio if ratio > PACED_SLACK else 0.0

    @property
    def pages_fetched_twice(self):
        return self.duplicate_bytes / f.PAGE_SIZE

    @property
    def complete(self):
        return not self.unread and (self.config_read or self.planned == 0)


def report_lines(report):
    """The final report, as the CLI prints it."""
    r = report
    arrows = lambda xs: "→".join(str(x) for x in xs)  # noqa: E731
    lines = [
        f"logger {r.logger_id}: {r.fetched} pages fetched, {r.skipped} already in the dump, "
        f"{r.reread} re-read, {len(r.bad)} damaged, {len(r.unread)} unread"
        + (f", {len(r.gone)} gone" if r.gone else ""),
        f"  {r.bytes} B received ({r.duplicate_bytes} B twice) in {r.elapsed_s:.1f} s at "
        f"{arrows(r.bauds)} baud, " + (
            f"efficiency not measured (the line carried {r.line_overrun:.1f} times what "
            f"its baud allows: unpaced or sped up)" if r.line_overrun else
            f"efficiency {r.efficiency:.3f} (payload / line capacity)"),
        f"  line: {r.requests} requests, {r.lost_packets} packets lost, "
        f"{r.repaired_packets} repaired, chunk {arrows(r.chunks)} B"
        + (f", {r.reconnects} reconnect(s)" if r.reconnects else ""),
        f"dump: {r.dump_path}" + ("; configuration area unchanged (not read again)"
                                  if r.config_unchanged else ""),
    ]
    if r.stale_bytes:
        lines.append(f"  kept {r.stale_bytes} B of the stream a dead host left running "
                     f"(verified pages, not read again)")
    if r.dump_damage:
        lines.append(f"the dump was damaged before this download ({r.dump_damage}); "
                     f"intact records kept, what the logger still had fetched again")
    if r.bad:
        lines.append(f"damaged in the logger's memory (kept as damaged): seq {seq_ranges(r.bad)}")
    if r.unread:
        lines.append(f"not read: seq {seq_ranges(r.unread)} (run download again: it fetches "
                     f"only what is missing)")
    if r.gone:
        lines.append(f"no longer on the logger: seq {seq_ranges(r.gone)}")
    return lines


# --- what to fetch -----------------------------------------------------------------------


def is_final(info, flight, following=None):
    """Whether a verified copy of a page can no longer change on the logger.

    `flight` is the logger's LIST_FLIGHTS entry of the page's flight (None: not there any
    more); `following` the dump's copy of the next page (seq + 1), if any. Header pages
    are written once; a data page is final once the copy holds all it ever will: an END
    or GAP event, a full event table, a full plain payload, the next page of the flight
    starting at the frame after the copy's last (a compressed page's capacity varies, so
    only the next page says it was closed there), or the last page of a flight that is
    not recording whose copy holds all the flight's frames (a cut flight). A copy taken
    while its page was being recorded, or an older commit salvaged from a damaged dump,
    is not final: it is fetched again."""
    if flight is None or info.kind == f.PageKind.HEADER:
        return True
    if info.has_event(f.EventKind.END) or info.has_event(f.EventKind.GAP):
        return True
    if len(info.events) >= f.N_EVENT_SLOTS:
        return True
    plain = info.encoding == f.Encoding.PLAIN
    if plain and info.n_channels and info.n_frames >= f.PAYLOAD_SIZE // (2 * info.n_channels):
        return True
    if (following is not None and following.valid and following.flight == info.flight
            and following.kind == f.PageKind.DATA
            and following.first_frame == info.first_frame + info.n_frames):
        return True
    if info.seq == flight.last_seq and not flight.flags.recording:
        return info.first_frame + info.n_frames >= flight.frames
    return False


def final_seqs(dump, flights):
    """Seqs the dump holds verified copies of that cannot change any more on the logger."""
    if dump is None:
        return set()
    by_seq = {}
    for fl in flights:
        by_seq.update((s, fl) for s in range(fl.first_seq, fl.last_seq + 1))
    best = {info.seq: info for info, _rec in dump.best_pages() if info.valid}
    return {seq for seq, info in best.items()
            if is_final(info, by_seq.get(seq), best.get(seq + 1))}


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


# --- the download ------------------------------------------------------------------------


class Downloader:
    """One download session; `run()` returns the DownloadReport."""

    def __init__(self, client, out_dir, everything=False, chunk=0, progress=None,
                 read_config=True, baud_max=None, patience=PATIENCE_S, log=None):
        self.client = client
        self.out_dir = Path(out_dir)
        self.everything = everything
        self.policy = ChunkPolicy(fixed=min(chunk, f.PAGE_SIZE) if chunk else 0)
        self.progress = progress
        self.read_config = read_config
        self.session = Session(client, baud_max or client.link.baud, log)
        self.patience = patience
        self._t0 = time.monotonic()
        self._cap0 = client.link.capacity_bytes()
        self._bytes0 = client.link.bytes_in
        self._total = 0
        self._done = 0

    def run(self):
        report = None
        try:
            ident = self._query(self.session.connect)
            flights = self._query(lambda: list(self.client.list_flights()))
            path = dump_path(self.out_dir, ident.logger_id)
            existing = read_dump(path) if path.exists() else None
            report = DownloadReport(logger_id=ident.logger_id, dump_path=path,
                                    baud=self.client.link.baud, flights=flights)
            todo = plan(flights, final_seqs(existing, flights), self.everything)
            report.planned = len(todo)
            report.skipped = sum(fl.last_seq - fl.first_seq + 1 for fl in flights) - len(todo)
            with FolderLock(path.parent), DumpWriter(path, ident.logger_id) as writer:
                report.dump_damage = writer.cut
                config = self.read_config and not self.everything and \
                    self._config_unchanged(existing)
                report.config_read = report.config_unchanged = config
                self._total = f.PAGE_SIZE * (len(todo) + (self.read_config and not config))
                self._fetch(todo, writer, report, self.read_config and not config)
        except KeyboardInterrupt:
            if report is None:
                raise
            report.interrupted = True
        finally:
            if report is not None:
                self._finish(report)
        return report

    def _query(self, ask):
        """A query that keeps being asked (with recoveries) for `patience` seconds: on a
        bad line a short command can fail three times in a row. A port where nothing
        like a logger answers fails at once (NoLogger): patience is for a logger that
        went quiet, not for one that never answered."""
        deadline = time.monotonic() + self.patience
        while True:
            try:
                return ask()
            except NoLogger:
                raise
            except LinkError:
                if time.monotonic() >= deadline:
                    raise
                self.session.recover(deadline)

    def _finish(self, report):
        link = self.client.link
        report.elapsed_s = time.monotonic() - self._t0
        report.capacity_bytes = link.capacity_bytes() - self._cap0
        report.line_bytes = link.bytes_in - self._bytes0
        report.bauds = list(self.session.bauds_used)
        report.baud = link.baud
        report.reconnects = link.reopened
        report.chunks = [self.policy.changes[0][0]] + [b for _a, b in self.policy.changes] \
            if self.policy.changes else [self.policy.chunk]

    def _config_unchanged(self, existing):
        """Whether the logger's configuration area is the one the dump already holds:
        both slot headers (generation, length, CRC of the text) read back equal to the
        newest intact copy. 2 x 16 bytes instead of 2 KiB (2.1 s at 9600 baud)."""
        held = None if existing is None else next(
            (r for r in reversed(existing.records) if r.address == 0 and not r.salvaged
             and r.status == f.RecordStatus.RAW and len(r.data) == f.PAGE_SIZE), None)
        if held is None:
            return False
        for start in (0, f.CONFIG_SLOT_SIZE):
            want = held.data[start:start + f.CONFIG_HEADER_SIZE]
            try:
                got = bytearray(len(want))
                for kind, item in self.client.read_memory(start, len(want)):
                    if kind == f.Reply.MEMORY_DATA and item.address >= start:
                        got[item.address - start:item.address - start + len(item.data)] = \
                            item.data[:len(want) - (item.address - start)]
            except LedlError:
                return False  # read it whole: the safe way
            if bytes(got) != want:
                return False
        return True

    def _fetch(self, todo, writer, report, read_config=True):
        def complete(target):
            return self._complete(target, writer, report)

        fetcher = Fetcher(self.session, self.policy, stats=report, patience=self.patience,
                          on_complete=complete, on_bytes=self._tick)
        if read_config:
            fetcher.add(Target(CONFIG, 0))
        for seq in todo:
            fetcher.add(Target(seq, f.page_address(seq)))
        stale, self.session.stale = self.session.stale, []
        self.policy.prime(stale)  # the packet size from what the line has shown
        report.stale_bytes = fetcher.preload(stale)
        left = fetcher.run()
        report.gone.extend(fetcher.gone)
        report.unread.extend(k for k in left if k != CONFIG)
        report.unread.sort()

    def _complete(self, target, writer, report):
        """A target has all its bytes: verify and append, or ask for it again."""
        raw = bytes(target.data)
        if target.key == CONFIG:
            writer.append(0, raw, f.RecordStatus.RAW)
            report.config_read = True
            report.useful_bytes += f.PAGE_SIZE
            return "done"
        info = check_page(raw)
        if info.valid and info.seq == target.key:
            writer.append(target.address, raw, f.RecordStatus.VERIFIED)
            report.fetched += 1
            report.useful_bytes += f.PAGE_SIZE
            return "done"
        if target.last_bad == raw:
            # The same bytes twice through CRC-checked packets: damaged in memory,
            # not on the line.
            writer.append(target.address, raw, f.RecordStatus.DAMAGED)
            report.bad.append(target.key)
            report.useful_bytes += f.PAGE_SIZE
            return "done"
        target.last_bad = raw  # read again whole; the same bytes then mean damage
        return "retry"

    def _tick(self, nbytes):
        self._done += nbytes
        if self.progress:
            elapsed = time.monotonic() - self._t0
            self.progress(Progress(done_bytes=self._done,
                                   total_bytes=max(self._total, self._done), elapsed_s=elapsed))

    def close(self):
        self.session.close()


def download(client, out_dir, everything=False, chunk=0, progress=None, read_config=True,
             baud_max=None, patience=PATIENCE_S, log=None):
    """Download the logger behind `client` into OUT_DIR/<logger-id>/logger-<id>.dump."""
    d = Downloader(client, out_dir, everything=everything, chunk=chunk, progress=progress,
                   read_config=read_config, baud_max=baud_max, patience=patience, log=log)
    try:
        return d.run()
    finally:
        d.close()
