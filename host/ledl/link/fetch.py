"""Fetching pages over a faulty line: requests, assembly, selective re-reads.

Every page (and the configuration area) being fetched is a `Target` with a coverage
mask. The first read of a page is a READ_PAGES (the logger checks the page is there);
after it only the bytes still missing are asked for again, with READ_MEMORY over exactly
those ranges, so a bit error costs one packet, not a page, and a pulled cable costs what
was on the wire. Data packets are self-describing (seq and offset, or address), so the
packets of a stream that a new request replaced still count. The next request goes out
as soon as the current one's bytes are all in (no wait for READ_DONE); a request ends
early when the line falls silent for the stream-gap timeout.

The packet size follows the error rate (adapt.py). A request asks for at most
REQUEST_PACKETS packets, so a new size applies from the next request; only when the line
got worse in the middle of a request is the rest asked for again at once, smaller (the
packets already on their way are not asked for twice).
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
IN_FLIGHT_SMALL = 2  # packets of <= 512 B still arriving after a stream is replaced
REQUEST_PACKETS = 16  # packets a request of less than whole pages asks for at most: a
# new size applies from the next request without replacing a stream (a turnaround per
# 16 packets: ~1 % at 256 B a packet)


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

    def holes(self, skip=None):
        """[(start, end)] of uncovered bytes, holes closer than MERGE_GAP merged; bytes
        in `skip` (page offsets: a packet on its way) count as covered."""
        out, i, mask = [], 0, self.mask
        if skip is not None:
            mask = bytearray(mask)
            mask[skip[0]:skip[1]] = b"\1" * (skip[1] - skip[0])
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

    def next_packet(self):
        """(start, end) memory addresses of the packet(s) after the last good one: those
        the logger has sent or is sending when a new request replaces this stream (the
        one on the wire, and for small packets one more in the transmit buffers)."""
        i = self.last_index + 1
        n = IN_FLIGHT_SMALL if self.chunk <= 512 else 1
        if self.kind == "pages":
            seq, offset = self.first + i // self.per_page, (i % self.per_page) * self.chunk
            if seq >= self.first + self.count:
                return None
            start = f.page_address(seq) + offset
            return start, min(start + n * self.chunk, f.page_address(seq) + f.PAGE_SIZE)
        start = self.first + i * self.chunk
        end = self.first + self.count
        return (start, min(start + n * self.chunk, end)) if start < end else None

    def index(self, seq=None, offset=0, address=None):
        if self.kind == "pages":
            return (seq - self.first) * self.per_page + offset // self.chunk
        return (address - self.first) // self.chunk


def plan_requests(targets, chunk, in_flight=None):
    """Requests for everything still missing, in address order; `in_flight` (memory
    addresses) is a packet still on its way, not asked for again."""
    whole = sorted(t.key for t in targets.values() if t.whole)
    # below whole pages the size may still climb: at most REQUEST_PACKETS a request, so
    # a new size applies from the next one; whole pages have nowhere to climb
    out, limit = [], REQUEST_PACKETS * chunk if chunk < f.PAGE_SIZE else f.MEMORY_SIZE
    per_request = max(1, limit // f.PAGE_SIZE)
    for run_first, run_count in _runs(whole):
        for first in range(run_first, run_first + run_count, per_request):
            count = min(per_request, run_first + run_count - first)
            ranges = {s: (0, f.PAGE_SIZE) for s in range(first, first + count)}
            out.append(Request("pages", first, count, chunk, ranges))
    holes = []
    for t in sorted((t for t in targets.values() if not t.whole), key=lambda t: t.address):
        skip = None
        if in_flight and in_flight[0] < t.address + f.PAGE_SIZE and t.address < in_flight[1]:
            skip = (max(in_flight[0] - t.address, 0), min(in_flight[1] - t.address, f.PAGE_SIZE))
        holes += [(t.address + a, t.address + b, t) for a, b in t.holes(skip)]
    for hole_start, hole_end, members in _merge(holes):
        for start in range(hole_start, hole_end, limit):
            end = min(start + limit, hole_end)
            ranges = {t.key: (max(start - t.address, 0), min(end - t.address, f.PAGE_SIZE))
                      for t in members if t.address < end and start < t.address + f.PAGE_SIZE}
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
        self.in_flight = None  # (start, end) of a replaced stream's last packet

    def add(self, target):
        self.targets[target.key] = target
        self.by_address[target.address] = target

    def run(self):
        last_progress = time.monotonic()
        while self.targets:
            progress = 0
            in_flight, self.in_flight = self.in_flight, None
            for request in plan_requests(self.targets, self.policy.chunk, in_flight):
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
            if self.policy.chunk < request.chunk and left > 4 * self.policy.chunk:
                # the line got worse: packets this big are being lost, ask again smaller
                self._mark_tried(request, partial_only=True)
                self.in_flight = request.next_packet()  # comes anyway: not asked again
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
        self.stats.repaired_packets += self.client.link.rx.last_corrected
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
                if not target.reread:  # read whole again: the same bytes mean damage
                    target.reread = True
                    self.stats.reread += 1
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

