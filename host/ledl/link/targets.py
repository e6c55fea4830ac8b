"""What a download still misses, and the next request for it (fetch.py runs them).

Every page being fetched (and the configuration area) is a `Target` with a coverage
mask. The first read of a page is a READ_PAGES (the logger checks the page is there);
after it only the bytes still missing are asked for again, with READ_MEMORY over exactly
those ranges. `next_request` plans one request at a time from what is missing now, so a
request never asks for bytes that arrived meanwhile (from a stream a deep buffer was
still delivering, or from the stale stream a dead host left), and re-reads go out as
soon as their loss is known, between the reads of new pages, not in a round at the end.
"""
import dataclasses

from .. import formats as f

CONFIG = "config"
MERGE_GAP = 64  # covered bytes between two holes re-read rather than paying a turnaround
# (~30-60 byte times of request, logger and host latency at 9600 baud)
REQUEST_PACKETS = 16  # packets a request asks for at most, whatever their size: a new
# packet size applies from the next request without replacing a stream (a replaced
# stream's packets already in a deep buffer would all come twice), and a line that got
# worse costs at most one request at the old size. With the next request sent before
# the last packet (fetch.py) the bound costs no turnaround.


class Target:
    """One page (or the config area) being assembled."""

    def __init__(self, key, address):
        self.key, self.address = key, address
        self.data = bytearray(f.PAGE_SIZE)
        self.mask = bytearray(f.PAGE_SIZE)
        self.whole = key != CONFIG  # next read: READ_PAGES of the whole page
        self.requests = 0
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

    def missing(self, start=0, end=f.PAGE_SIZE):
        return self.mask[start:end].count(0)

    def holes(self, skip=()):
        """[(start, end)] of uncovered bytes, holes closer than MERGE_GAP merged; bytes
        in `skip` ((start, end) page offsets: packets still on their way) count as
        covered."""
        out, i, mask = [], 0, self.mask
        if skip:
            mask = bytearray(mask)
            for a, b in skip:
                mask[a:b] = b"\1" * (b - a)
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


@dataclasses.dataclass
class Request:
    """One READ_PAGES ("pages": `first` seq, `count` pages) or READ_MEMORY ("memory":
    `first` address, `count` bytes); `ranges` {key: (start, end)} the targets it is for."""

    kind: str
    first: int
    count: int
    chunk: int
    ranges: dict
    seq: int = None  # the packet seq it went out with
    last_index: int = -1  # stream position of the last good packet
    heard: bool = False  # a packet of this stream arrived: the streams before it are over

    @property
    def per_page(self):
        return -(-f.PAGE_SIZE // self.chunk)

    @property
    def packets(self):
        """Data packets in the whole stream."""
        if self.kind == "pages":
            return self.count * self.per_page
        return -(-self.count // self.chunk)

    def index(self, seq=None, offset=0, address=None):
        if self.kind == "pages":
            return (seq - self.first) * self.per_page + offset // self.chunk
        return (address - self.first) // self.chunk

    def still_to_come(self, targets):
        """{key: (start, end)} page offsets of the packets after the last good one: what
        this stream may still deliver."""
        nxt = self.last_index + 1
        if self.kind == "pages":
            page, pos = self.first + nxt // self.per_page, (nxt % self.per_page) * self.chunk
            return {s: (pos if s == page else 0, f.PAGE_SIZE)
                    for s in range(page, self.first + self.count)}
        position, out = self.first + nxt * self.chunk, {}
        for key, (a, b) in self.ranges.items():
            t = targets.get(key)
            if t is not None and b > position - t.address:
                out[key] = (max(a, position - t.address), b)
        return out

    def remaining(self, targets):
        """Bytes this request is for that are still missing."""
        left = 0
        for key, (a, b) in self.ranges.items():
            t = targets.get(key)
            if t is not None:
                left += t.missing(a, b)
        return left


def next_request(targets, chunk, coming=None):
    """The next request for what is missing, or None: re-reads of holes first (lowest
    address), then the first run of pages never read. `coming` {key: (start, end)} are
    bytes a running stream may still deliver: not asked for again."""
    coming = coming or {}
    limit = REQUEST_PACKETS * chunk
    holes = []
    for t in sorted((t for t in targets.values() if not t.whole), key=lambda t: t.address):
        skip = [coming[t.key]] if t.key in coming else ()
        holes += [(t.address + a, t.address + b, t) for a, b in t.holes(skip)]
    if holes:
        start, end, members = _merge(holes)[0]
        end = min(end, start + limit)
        ranges = {t.key: (max(start - t.address, 0), min(end - t.address, f.PAGE_SIZE))
                  for t in members if t.address < end and start < t.address + f.PAGE_SIZE}
        return Request(kind="memory", first=start, count=end - start, chunk=chunk,
                       ranges=ranges)
    whole = sorted(t.key for t in targets.values() if t.whole and t.key not in coming)
    if not whole:
        return None
    count, most = 1, max(1, limit // f.PAGE_SIZE)
    while count < most and count < len(whole) and whole[count] == whole[0] + count:
        count += 1
    ranges = {s: (0, f.PAGE_SIZE) for s in whole[:count]}
    return Request(kind="pages", first=whole[0], count=count, chunk=chunk, ranges=ranges)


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
