# The page ring on the logger memory (docs/FORMAT.md, "Memory map").
#
# Contract:
# - The page with sequence number s lives at page index 1 + s % RING_PAGES. Sequence
#   numbers only grow, so the ring always overwrites the oldest page first.
# - Writer: the recorder, one page at a time (`claim`). Readers: read streams and the
#   flight list, which only look at pages through the memory.
# - When full: ring mode overwrites the oldest page; stop-when-full refuses to claim.
# - A power cut: the state is rebuilt at boot from the 24-byte page headers alone.
import array
import struct
from micropython import const
from ledlfw import pages

RING_FIRST = const(1)
RING_PAGES = const(255)
NO_SEQ = const(0xFFFFFFFF)


def page_address(seq):
    return pages.PAGE_SIZE * (RING_FIRST + seq % RING_PAGES)


class Ring:
    def __init__(self, memory, next_seq_floor=0, next_flight_floor=1):
        self.memory = memory
        # Per ring slot: seq (NO_SEQ when empty), flight and kind of the page there.
        self.seq = array.array("I", [NO_SEQ] * RING_PAGES)
        self.flight = array.array("H", bytes(2 * RING_PAGES))
        self.kind = bytearray(RING_PAGES)
        self._head = bytearray(pages.FIXED_SIZE)
        self.scan()
        self.next_seq = max(self.next_seq, next_seq_floor)
        self.next_flight = max(self.next_flight, next_flight_floor)

    def scan(self):
        top_seq = -1
        top_flight = 0
        head = self._head
        for i in range(RING_PAGES):
            self.memory.read(pages.PAGE_SIZE * (RING_FIRST + i), head)
            self.seq[i] = NO_SEQ
            if head[0:4] != pages.MAGIC:
                continue
            kind = head[pages.OFF_KIND]
            seq, = struct.unpack_from("<I", head, pages.OFF_SEQ)
            flight, = struct.unpack_from("<H", head, pages.OFF_FLIGHT)
            if seq % RING_PAGES != i or kind not in (pages.KIND_HEADER, pages.KIND_DATA):
                continue  # not where that seq belongs: garbage, treat as empty
            self.seq[i] = seq
            self.flight[i] = flight
            self.kind[i] = kind
            top_seq = max(top_seq, seq)
            top_flight = max(top_flight, flight)
        self.next_seq = top_seq + 1
        self.next_flight = top_flight + 1

    def has(self, seq):
        return self.seq[seq % RING_PAGES] == seq

    def used(self):
        return sum(1 for s in self.seq if s != NO_SEQ)

    def oldest_seq(self):
        present = [s for s in self.seq if s != NO_SEQ]
        return min(present) if present else self.next_seq

    def full(self):
        """True when the next page would overwrite a page still holding data."""
        return self.seq[self.next_seq % RING_PAGES] != NO_SEQ

    def claim(self, flight, kind):
        """Reserve the next seq for a new page; marks the old page there as gone.
        Returns the seq. The caller writes the page (magic last)."""
        seq = self.next_seq
        i = seq % RING_PAGES
        self.memory.write(page_address(seq), b"\x00\x00\x00\x00")  # old page gone first
        self.seq[i] = seq
        self.flight[i] = flight
        self.kind[i] = kind
        self.next_seq = seq + 1
        return seq

    def flights(self):
        """[(flight, first_seq, last_seq, n_pages, has_header)] oldest first."""
        groups = {}
        for i in range(RING_PAGES):
            s = self.seq[i]
            if s == NO_SEQ:
                continue
            f = self.flight[i]
            g = groups.get(f)
            if g is None:
                groups[f] = [f, s, s, 1, self.kind[i] == pages.KIND_HEADER]
            else:
                g[1] = min(g[1], s)
                g[2] = max(g[2], s)
                g[3] += 1
                g[4] = g[4] or self.kind[i] == pages.KIND_HEADER
        out = list(groups.values())
        out.sort(key=lambda g: g[1])
        return out

    def erase(self, through_seq, keep_flight):
        """Zero the header of every page with seq <= through_seq outside `keep_flight`."""
        zeros = bytes(pages.HEADER_SIZE)
        n = 0
        for i in range(RING_PAGES):
            s = self.seq[i]
            if s == NO_SEQ or s > through_seq or self.flight[i] == keep_flight:
                continue
            self.memory.write(pages.PAGE_SIZE * (RING_FIRST + i), zeros)
            self.seq[i] = NO_SEQ
            n += 1
        return n
