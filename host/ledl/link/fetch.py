"""Fetching pages over a faulty line: one request at a time, each sent before the
previous stream's last packet, re-reads of exactly what failed (targets.py plans them).

Data packets are self-describing (seq and offset, or address), so the packets of an
earlier stream still count whenever they arrive: a deep buffer between logger and PC
(a serial server, a radio link) may deliver a stream long after the next request went
out. No stream is ever replaced while it runs: a request asks for at most
targets.REQUEST_PACKETS packets, so a new packet size applies from the next one.

The next request goes out as soon as only the last packet of the current stream is
still to come (the logger finishes the packet it is sending, then starts the new
stream: no turnaround on the line), or once the current request's bytes are all in; a
request ends early when the line falls silent for the stream-gap timeout. A logger too
slow to have started its last packet when the next request reaches it would lose that
packet each time: after EARLY_MISSES such losses, more than half of the handovers, the
next request waits for the end.

The packet size follows the error rate (adapt.py).
"""
import time

from .. import formats as f
from .client import parse_stream_packet
from ..errors import FormatError, LinkError
from .adapt import OVERHEAD
from .targets import CONFIG, next_request

R = f.Reply
LOST_PER_GAP = 4  # stream packets counted as lost per hole: longer holes are outages
WHOLE_READS = 4  # READ_PAGES of a page that fails its check, before giving up on it
EARLY_MISSES = 3  # last packets lost after an early next request, before sending late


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
        self.running = None  # a request whose stream may still deliver (sent early)
        self.early = True  # send the next request before the last packet
        self.early_misses = 0
        self.handovers = 0

    def add(self, target):
        self.targets[target.key] = target
        self.by_address[target.address] = target

    def preload(self, packets):
        """Stream packets received before this fetch asked for anything (the stale
        stream of a dead host, kept by the session): verified data, they fill targets
        as any packet does. Returns the bytes they covered."""
        return sum(self._take(packet) for packet in packets)

    def run(self):
        last_progress = time.monotonic()
        while self.targets:
            coming = self.running.still_to_come(self.targets) if self.running else None
            request = next_request(self.targets, self.policy.chunk, coming)
            if request is not None:
                progress = self._do(request)
            elif self.running is not None:
                progress = self._follow(self.running, early=False)
            else:
                break  # every target is complete: nothing left to ask for
            if progress:
                last_progress = time.monotonic()
                continue
            if self.running is not None:
                continue  # an early request is still streaming
            deadline = last_progress + self.patience
            if time.monotonic() >= deadline:
                break
            if not self.session.recover(deadline):
                self.stats.stalls += 1
        return list(self.targets)  # what is left: unread

    # --- one request ---------------------------------------------------------------------
    def _send(self, request):
        for key in request.ranges:
            target = self.targets[key]
            if target.requests and not target.reread and key != CONFIG:
                target.reread = True  # an earlier request should have brought it
                self.stats.reread += 1
            target.requests += 1
            if request.kind == "pages":
                target.whole = False
                target.whole_reads += 1
        self.stats.requests += 1
        if request.kind == "pages":
            return self.client.send_read_pages(request.first, request.count, request.chunk)
        return self.client.send_read_memory(request.first, request.count, request.chunk)

    def _do(self, request):
        """Send `request`, then follow its stream; returns the newly covered bytes."""
        try:
            request.seq = self._send(request)
        except LinkError:
            return 0  # the port is gone: the caller's recover() deals with it
        earlier, self.running = self.running, request
        got = self._follow(request, self.early and request.packets > 1, earlier)
        return got

    def _follow(self, request, early, earlier=None):
        """Take packets until `request`'s bytes are in, its READ_DONE, silence, or (early)
        only its last packet is still to come; returns the newly covered bytes.
        `request` stays `self.running` only in the last case."""
        link = self.client.link
        gap = link.gap_timeout(request.chunk)
        idle = gap if request.heard else link.reply_timeout(f.ReadMemoryArgs.sizeof(), 0) + gap
        got, left, heard = 0, request.remaining(self.targets), link.bytes_in
        while left > 0:
            try:
                packet = link.receive(time.monotonic() + idle + 1, idle, request.chunk)
            except LinkError:
                break
            if packet is None:
                break
            idle = gap
            new = self._take(packet, request, earlier)
            if new:
                got += new
                left = request.remaining(self.targets)
                self.on_bytes(new)
            if packet.seq == request.seq and packet.type in (R.READ_DONE, R.ERROR):
                self._count_tail(request, packet)
                break
            if early and left > 0 and request.last_index >= request.packets - 2:
                return got  # the next request goes out now; this one's last packet follows
        if request.last_index < 0 and link.bytes_in - heard > request.chunk:
            # Bytes came but not one good packet of this stream: all lost to errors.
            for _ in range(LOST_PER_GAP):
                self.policy.observe(request.chunk + OVERHEAD, "lost")
        if self.running is request:
            self.running = None
        return got

    def _count_tail(self, request, packet):
        """READ_DONE says how many packets the stream had: the last ones never came."""
        try:
            done = parse_stream_packet(packet) if packet.type == R.READ_DONE else None
        except FormatError:
            return
        if done is not None:
            lost = min(max(done.packets - 1 - request.last_index, 0), LOST_PER_GAP)
            for _ in range(lost):
                self.policy.observe(request.chunk + OVERHEAD, "lost")
                self.stats.lost_packets += 1

    def _take(self, packet, request=None, earlier=None):
        """Use one packet (from this stream, an earlier one, or none of ours); returns
        the bytes it covered."""
        if packet.type not in (R.PAGE_DATA, R.MEMORY_DATA, R.NO_PAGE):
            return 0
        try:
            item = parse_stream_packet(packet)
        except FormatError:
            return 0
        wire = len(packet.payload) + f.PACKET_OVERHEAD
        owner = next((r for r in (request, earlier) if r is not None and r.seq == packet.seq),
                     None)
        if request is not None and owner is request and not request.heard:
            request.heard = True
            self._earlier_over(earlier)
        if request is not None:  # a packet just received (not a preloaded one)
            self.stats.repaired_packets += self.client.link.rx.last_corrected
        if packet.type == R.NO_PAGE:
            if owner is not None and owner.kind == "pages":
                owner.last_index = (item.seq - owner.first + 1) * owner.per_page - 1
            if request is None:
                return 0  # a stale stream's word: the page may be there by now
            target = self.targets.pop(item.seq, None)
            if target is not None:
                self.by_address.pop(target.address, None)
                self.gone.append(item.seq)
            return 0
        if packet.type == R.PAGE_DATA:
            target = self.targets.get(item.seq)
            address = None if target is None else target.address + item.offset
            if target is not None and request is None:
                target.whole = False  # the logger has shown the page is there
            if owner is not None and owner.kind == "pages":
                self._observe(owner, owner.index(item.seq, item.offset), wire)
        else:
            address = item.address
            if owner is not None and owner.kind == "memory":
                self._observe(owner, owner.index(address=address), wire)
        self.stats.bytes += len(item.data)
        new = 0 if address is None else self._add(address, item.data)
        self.stats.duplicate_bytes += len(item.data) - new
        return new

    def _earlier_over(self, earlier):
        """The new stream has begun: the one before it (sent early) delivers no more.
        Its last packet lost each time means a logger that had not started it yet."""
        if earlier is None:
            return
        self.handovers += 1
        if earlier.remaining(self.targets) and earlier.last_index < earlier.packets - 1:
            self.early_misses += 1  # noise loses a few; a slow logger loses every one
            if self.early_misses >= EARLY_MISSES and 2 * self.early_misses > self.handovers:
                self.early = False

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
            self.policy.observe(request.chunk + OVERHEAD, "lost")
            self.stats.lost_packets += 1
        self.policy.observe(wire, "repaired" if repaired else "clean")
