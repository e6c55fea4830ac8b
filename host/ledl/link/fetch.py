"""Fetching pages over a faulty line: requests, assembly, selective re-reads.

Every page (and the configuration area) being fetched is a `Target` with a coverage
mask. The first read of a page is a READ_PAGES (the logger checks the page is there);
after it only the bytes still missing are asked for again, with READ_MEMORY over exactly
those ranges, so a bit error costs one packet, not a page, and a pulled cable costs what
was on the wire. Data packets are self-describing (seq and offset, or address), so the
packets of a stream that a new request replaced still count. The next request goes out
as soon as the current one's bytes are all in (no wait for READ_DONE); a request ends
early when the line falls silent for the stream-gap timeout.

The packet size follows the error rate (adapt.py); when it moves by a step in the middle
of a long stream, the rest is asked for again at the new size.
"""
import time

from .. import formats as f
from .client import parse_stream_packet
from ..errors import FormatError, LinkError

R = f.Reply
CONFIG = "config"
MERGE_GAP = 64  # covered bytes between two holes re-read rather than paying a turnaround
LOST_PER_GAP = 4  # stream packets counted as lost per hole: longer holes are outages
WHOLE_READS = 4  # READ_PAGES of a page that fails its check, before giving up on it


class Target:
    """One page (or the config area) being assembled."""

    def __init__(self, key, address):
        self.key, self.address = key, address
        self.data = bytearray(f.PAGE_SIZE)
        self.mask = bytearray(f.PAGE_SIZE)
        self.whole = key != CONFIG  # next read: READ_PAGES of the whole page
        self.requests = 0
        self.tried = False  # a request for it has run its course
        self.reread = False
        self.whole_reads = 0
        self.last_bad = None

    def add(self, offset, data):
        """Copy data at `offset`; returns how many bytes were not covered before."""
        end = min(offset + len(data), f.PAGE_SIZE)
        if end <= offset:
            return 0
        new = self.mask[offset:end].count(0)
        self.data[offset:end] = data[: end - offset]
        self.mask[offset:end] = b"\1" * (end - offset)
        return new

    @property
    def complete(self):
        return self.mask.count(0) == 0

    def holes(self):
        """[(start, end)] of uncovered bytes, holes closer than MERGE_GAP merged."""
        out, i, mask = [], 0, self.mask
        while True:
            start = mask.find(0, i)
            if start < 0:
                return out
            end = mask.find(1, start)
            end = f.PAGE_SIZE if end < 0 else end
            if out and start - out[-1][1] < MERGE_GAP:
                out[-1] = (out[-1][0], end)
            else:
                out.append((start, end))
            i = end

    def reset(self):
        self.mask[:] = bytes(f.PAGE_SIZE)
        self.whole = True


class Request:
    """One READ_PAGES or READ_MEMORY; `ranges` {key: (start, end)} it is for."""

    def __init__(self, kind, first, count, chunk, ranges):
        self.kind, self.first, self.count, self.chunk = kind, first, count, chunk
        self.ranges = ranges
        self.seq = None
        self.last_index = -1  # stream position of the last good packet
        self.reached = -1  # memory address of the last good packet
        self.per_page = -(-f.PAGE_SIZE // chunk)

    def index(self, seq=None, offset=0, address=None):
        if self.kind == "pages":
            return (seq - self.first) * self.per_page + offset // self.chunk
        return (address - self.first) // self.chunk


def plan_requests(targets, chunk):
    """Requests for everything still missing, in address order."""
    whole = sorted(t.key for t in targets.values() if t.whole)
    out = []
    for first, count in _runs(whole):
        ranges = {s: (0, f.PAGE_SIZE) for s in range(first, first + count)}
        out.append(Request("pages", first, count, chunk, ranges))
    holes = []
    for t in sorted((t for t in targets.values() if not t.whole), key=lambda t: t.address):
        holes += [(t.address + a, t.address + b, t) for a, b in t.holes()]
    for start, end, members in _merge(holes):
        ranges = {t.key: (max(start - t.address, 0), min(end - t.address, f.PAGE_SIZE))
                  for t in members}
        out.append(Request("memory", start, end - start, chunk, ranges))
    return out


def _runs(seqs):
    out = []
    for s in seqs:
        if out and s == out[-1][0] + out[-1][1] and out[-1][1] < 0xFFFF:
            out[-1][1] += 1
        else:
            out.append([s, 1])
    return [tuple(r) for r in out]


def _merge(holes):
    """Address-contiguous holes (across page boundaries too) into one READ_MEMORY."""
    out = []
    for start, end, t in holes:
        if out and start - out[-1][1] < MERGE_GAP:
            out[-1][1] = max(out[-1][1], end)
            out[-1][2].append(t)
        else:
            out.append([start, end, [t]])
    return out


class Fetcher:
    """Runs requests until every target is verified, recorded as bad, or gone, or
    until nothing has come in for `patience` seconds (then the rest is unread)."""

    def __init__(self, session, policy, stats, patience, on_complete, on_bytes):
        self.session = session
        self.client = session.client
        self.policy = policy
        self.stats = stats  # the DownloadReport: counters are added to it
        self.patience = patience
        self.on_complete = on_complete  # callable(target) -> "done" | "retry"
        self.on_bytes = on_bytes  # callable(new covered bytes) for progress
        self.targets = {}
        self.by_address = {}
        self.gone = []

    def add(self, target):
        self.targets[target.key] = target
        self.by_address[target.address] = target

    def run(self):
        last_progress = time.monotonic()
        while self.targets:
            progress = 0
            for request in plan_requests(self.targets, self.policy.chunk):
                progress += self._do(request)
                if request.chunk != self.policy.chunk or not self.targets:
                    break  # the size moved: plan again from what is missing now
            if progress:
                last_progress = time.monotonic()
                continue
            deadline = last_progress + self.patience
            if time.monotonic() >= deadline:
                break
            if not self.session.recover(deadline):
                self.stats.stalls += 1
        return list(self.targets)  # what is left: unread

    # --- one request ---------------------------------------------------------------------
    def _send(self, request):
        for key in request.ranges:
            target = self.targets.get(key)
            if target is not None:
                target.requests += 1
                if target.tried and not target.reread and key != CONFIG:
                    target.reread = True  # an earlier request should have brought it
                    self.stats.reread += 1
        self.stats.requests += 1
        if request.kind == "pages":
            for s in range(request.first, request.first + request.count):
                self.targets[s].whole = False
                self.targets[s].whole_reads += 1
            return self.client.send_read_pages(request.first, request.count, request.chunk)
        return self.client.send_read_memory(request.first, request.count, request.chunk)

    def _remaining(self, request):
        left = 0
        for key, (a, b) in request.ranges.items():
            t = self.targets.get(key)
            if t is not None:
                left += t.mask[a:b].count(0)
        return left

    def _do(self, request):
        """Send `request` and take packets until its bytes are in or the line is
        silent; returns the number of newly covered bytes."""
        link = self.client.link
        try:
            request.seq = self._send(request)
        except LinkError:
            return 0  # the port is gone: the caller's recover() deals with it
        gap = link.gap_timeout(request.chunk)
        idle = link.reply_timeout(16, 0) + gap
        got, left, heard = 0, self._remaining(request), link.bytes_in
        while left > 0:
            try:
                packet = link.receive(time.monotonic() + idle + 1, idle, request.chunk)
            except LinkError:
                break
            if packet is None:
                break
            idle = gap
            new = self._take(packet, request)
            if new:
                got += new
                left = self._remaining(request)
                self.on_bytes(new)
            if packet.seq == request.seq and packet.type in (R.READ_DONE, R.ERROR):
                break
            if request.chunk != self.policy.chunk and left > 4 * self.policy.chunk:
                self._mark_tried(request, partial_only=True)
                return got  # re-plan at the new size
        self._mark_tried(request)
        if request.last_index < 0 and link.bytes_in - heard > request.chunk:
            # Bytes came but not one good packet of this stream: all lost to errors.
            for _ in range(LOST_PER_GAP):
                self.policy.observe(request.chunk + 16, "lost")
        return got

    def _mark_tried(self, request, partial_only=False):
        """Targets the request has run past (all of them once it has ended)."""
        for key in request.ranges:
            target = self.targets.get(key)
            if target is None:
                continue
            passed = target.address < request.reached or target.mask.count(1)
            if not partial_only or passed:
                target.tried = True

    def _take(self, packet, request):
        """Use one packet (from this stream or a replaced one); returns bytes covered."""
        if packet.type not in (R.PAGE_DATA, R.MEMORY_DATA, R.NO_PAGE):
            return 0
        try:
            item = parse_stream_packet(packet)
        except FormatError:
            return 0
        wire = len(packet.payload) + f.PACKET_OVERHEAD
        mine = packet.seq == request.seq
        if packet.type == R.NO_PAGE:
            if mine and request.kind == "pages":
                request.last_index = (item.seq - request.first + 1) * request.per_page - 1
            target = self.targets.pop(item.seq, None)
            if target is not None:
                self.by_address.pop(target.address, None)
                self.gone.append(item.seq)
            return 0
        if packet.type == R.PAGE_DATA:
            target = self.targets.get(item.seq)
            address = None if target is None else target.address + item.offset
            if mine and request.kind == "pages":
                self._observe(request, request.index(item.seq, item.offset), wire)
        else:
            address = item.address
            if mine and request.kind == "memory":
                self._observe(request, request.index(address=address), wire)
        if mine and address is not None:
            request.reached = max(request.reached, address)
        self.stats.bytes += len(item.data)
        new = 0 if address is None else self._add(address, item.data)
        self.stats.duplicate_bytes += len(item.data) - new
        return new

    def _add(self, address, data):
        """Copy data at a memory address into the targets it covers (a READ_MEMORY
        packet may span two pages); returns the bytes newly covered."""
        new, pos, end = 0, address, address + len(data)
        while pos < end:
            base = pos - pos % f.PAGE_SIZE
            stop = min(end, base + f.PAGE_SIZE)
            target = self.by_address.get(base)
            if target is not None:
                new += target.add(pos - base, data[pos - address : stop - address])
                self._check(target)
            pos = stop
        return new

    def _check(self, target):
        if target.complete and self.targets.get(target.key) is target:
            if self.on_complete(target) == "done":
                self._drop(target)
            elif target.whole_reads >= WHOLE_READS:
                self._drop(target)  # keeps failing its check: left unread
                self.stats.unread.append(target.key)
            else:
                target.reset()

    def _drop(self, target):
        del self.targets[target.key]
        self.by_address.pop(target.address, None)

    def _observe(self, request, index, wire):
        repaired = self.client.link.rx.last_corrected
        lost = min(max(index - request.last_index - 1, 0), LOST_PER_GAP)
        request.last_index = max(request.last_index, index)
        for _ in range(lost):
            self.policy.observe(request.chunk + 16, "lost")
            self.stats.lost_packets += 1
        self.policy.observe(wire, "repaired" if repaired else "clean")
        self.stats.repaired_packets += repaired

