import micropython
import array
# Flights into pages: the flight header page, frames into data pages, events, commits.
#
# Power-cut contract (docs/FORMAT.md, "Commit slots"): a page's new payload bytes and
# events are written to memory first, then one commit slot; the magic is written only
# with a page's first commit, so a page cut before it is simply empty. At most the
# frames since the last commit (`commit_frames`, 0.5 s by default) plus those still in
# the frame queue are lost, and nothing committed before is touched.
#
# Encodings: with `plain`, frames go straight into the page. With `rice` (FORMAT.md,
# "encoding 2") the frames since the last commit wait in `pend`; every `commit_frames`
# frames (and before an event) they are flushed: coded as one block into the current
# compressed page and committed. A block that does not fit the page's room is cut to
# the frames that fit, the rest starting the next page. A page starts compressed only
# if its first block pays (no more bytes than plain), and takes a block only while it
# pays; otherwise frames go into a plain page, and the page after it tries again.
# With `arice` (FORMAT.md "encoding 3", the default) the pending frames are coded into
# one adaptive bit stream per page (ledlfw/arice.py); a commit covers its whole bytes and
# carries the last 0..7 bits in the slot. Once the stream fills the payload it goes on
# into the event slots nobody uses, claiming them from slot 9 downward (FORMAT.md "Event
# slots a stream claims"): the buffer holds the stream in one row past the page's end,
# and each commit copies those bytes into their slots (slots.spill). Events still fill
# the table from slot 0; the page is full when a frame or an event would collide.
# Frames that are not 12-bit counts go into a plain page (the page they would continue
# is closed first).
#
# Nothing here allocates per frame, commits included: the memory is written through
# memoryviews made once (64-byte chunks of the page, its slots, events and magic), and
# the commit CRC is computed in viper (ledlfw/slots.py).
from ledlfw import pages
from ledlfw import slots
from ledlfw.arice import Coder as ArCoder
from ledlfw.pages import ENC_ARICE
from ledlfw.config import ENCODINGS
from ledlfw.codec import Coder, ENC_RICE
from ledlfw.filter import copy_bytes
from ledlfw.ring import page_address

MAX_COMMIT_FRAMES = 60
_NUMBERS = dict(zip(ENCODINGS, (pages.ENC_PLAIN, ENC_RICE, ENC_ARICE)))  # by config name
CHUNK = 64  # bytes of the page written per memory write of the commit path
SPILL_MAX = pages.EVENT_SIZE * pages.MAX_EVENTS  # arice stream bytes past the payload


class RingFull(Exception):
    pass


class Recorder:
    def __init__(self, memory, ring, n_channels, logger_id):
        self.memory = memory
        self.ring = ring
        self.n_channels = n_channels
        self.logger_id = logger_id
        self.frame_bytes = 2 * n_channels
        self.max_frames = pages.frames_per_page(n_channels)
        # past the page: the arice stream's bytes that go into event slots (in stream
        # order, copied to their slots at commits), then room for the frame the coder
        # tries and takes back
        self.page = bytearray(pages.PAGE_SIZE + SPILL_MAX + 4 * n_channels + 16)
        mv = self.mv = memoryview(self.page)
        self.chunks = tuple(mv[i:i + CHUNK] for i in range(0, pages.PAGE_SIZE, CHUNK))
        self.mv_magic = mv[0:4]
        self.mv_head = mv[4:pages.HEADER_SIZE]
        self.mv_enc = mv[6:7]
        self.mv_slots = (mv[pages.SLOT_A:pages.SLOT_A + pages.SLOT_SIZE],
                         mv[pages.SLOT_B:pages.SLOT_B + pages.SLOT_SIZE])
        self.mv_events = mv[pages.EVENTS_AT:pages.HEADER_SIZE]
        self.flight = 0
        self.overwrite = True
        self.commit_frames = 10
        self.encoding = pages.ENC_PLAIN  # the flight's choice; a page may fall back
        self.enc = pages.ENC_PLAIN  # the open page's encoding
        self.is_open = False  # a data page is being filled
        self.next_frame = 0  # frame index expected next
        self.committed_end = 0  # one past the last committed frame of the flight
        self.pend = array.array("H", bytes(2 * n_channels * MAX_COMMIT_FRAMES))
        self.n_pend = 0  # frames in `pend` (rice only)
        self.coder = Coder(n_channels, MAX_COMMIT_FRAMES)
        self.acoder = ArCoder(n_channels, pages.HEADER_SIZE)
        self.tail_bits = 0  # encoding 3: the stream's last incomplete byte
        self.tail = 0
        # the open page's fields (_open sets them): made here, so that opening a page
        # in the main loop adds no attribute (which would grow the instance's dict)
        self.seq = self.addr = self.first_frame = 0
        self.n_frames = self.plen = self.n_events = self.commits = 0
        self.c_frames = self.c_plen = self.c_events = 0
        self.claimed = 0  # event slots the open page's stream uses (arice)

    # --- flights -------------------------------------------------------------------
    def begin_flight(self, flight, header_json, overwrite, commit_frames, encoding="plain"):
        self.flight = flight
        self.overwrite = overwrite
        self.commit_frames = commit_frames
        self.encoding = _NUMBERS[encoding]
        self.next_frame = 0
        self.committed_end = 0
        self.n_pend = 0
        seq = self._claim(pages.KIND_HEADER)
        page = self.page
        pages.init_header(page, pages.KIND_HEADER, pages.ENC_JSON, self.n_channels,
                          self.logger_id, flight, seq, 0)
        n = len(header_json)
        page[pages.HEADER_SIZE:pages.HEADER_SIZE + n] = header_json
        for i in range(pages.HEADER_SIZE + n, pages.PAGE_SIZE):
            page[i] = 0
        pages.fill_slot(page, 0, 0, n, 0)
        addr = page_address(seq)
        self.memory.write(addr + 4, self.mv[4:pages.PAGE_SIZE])
        self.memory.write(addr, self.mv_magic)

    def end_flight(self, frame_end):
        """Close the flight with an END event at `frame_end` (one past its last frame)."""
        self.add_event(frame_end, pages.EV_END, 0, 0)
        self.close_page()

    # --- frames --------------------------------------------------------------------
    @micropython.native
    def add_frame(self, frame_index, samples, slot_base):
        """Append one frame: n_channels uint16 at samples[slot_base:] (a frame-queue slot)."""
        if frame_index != self.next_frame:
            self._gap(frame_index)
        if self.encoding != pages.ENC_PLAIN:
            copy_bytes(self.pend, self.n_pend * self.frame_bytes, samples, 2 * slot_base,
                       self.frame_bytes)
            self.n_pend += 1
            self.next_frame = frame_index + 1
            if self.n_pend >= self.commit_frames:
                self.flush()
            return
        if self.is_open and self.n_frames == self.max_frames:
            self.close_page()  # closed only now, so a full page still takes events
        if not self.is_open:
            self._open(frame_index)
        copy_bytes(self.page, pages.HEADER_SIZE + self.n_frames * self.frame_bytes,
                   samples, 2 * slot_base, self.frame_bytes)
        self.n_frames += 1
        self.next_frame = frame_index + 1
        if self.n_frames == self.max_frames or \
                self.n_frames - self.c_frames >= self.commit_frames:
            self.commit()

    def add_event(self, frame, kind, source, value):
        self.flush()  # the frames before an event are in a page first
        if self.is_open and self.n_events + self.claimed >= pages.MAX_EVENTS:
            self.close_page()  # the stream has claimed every free slot
        if not self.is_open:
            self._open(self.next_frame)
        pages.put_event(self.page, self.n_events, frame, kind, source, value)
        self.n_events += 1
        if self.n_events + self.claimed >= pages.MAX_EVENTS:
            self.close_page()

    def _gap(self, frame_index):
        missing = frame_index - self.next_frame
        self.add_event(self.next_frame, pages.EV_GAP, 0, missing)
        self.close_page()  # frames inside a page are consecutive
        self.next_frame = frame_index

    # --- rice: blocks of pending frames ----------------------------------------------
    def flush(self):
        """Put the pending frames into pages, committing each page they go into."""
        m = self.n_pend
        s = 0
        for _ in range(3 * m + 3):  # every pass places frames, closes or retags a page
            if s >= m:
                break
            if not self.is_open:
                self._open(self.next_frame - (m - s))
            if self.enc == ENC_ARICE:
                s = self._put_arice(s, m)
            elif self.enc == pages.ENC_PLAIN:
                s = self._put_plain(s, m)
            else:
                s = self._put_rice(s, m)
        else:
            raise RuntimeError("flush did not progress")
        self.n_pend = 0

    def _put_plain(self, s, m):
        if self.n_frames == self.max_frames:
            self.close_page()
            return s
        cnt = min(m - s, self.max_frames - self.n_frames)
        fb = self.frame_bytes
        copy_bytes(self.page, pages.HEADER_SIZE + self.n_frames * fb, self.pend, s * fb,
                   cnt * fb)
        self.n_frames += cnt
        self.plen = self.n_frames * fb
        self.commit()
        return s + cnt

    def _put_rice(self, s, m):
        fb = self.frame_bytes
        coder = self.coder
        if self.n_frames == 0:
            if self.commits == 0 and not self._pays_alone(s, m):
                self._retag(pages.ENC_PLAIN)
                return s
            copy_bytes(self.page, pages.HEADER_SIZE, self.pend, s * fb, fb)  # raw frame
            coder.restart(self.pend, s)
            self.n_frames = 1
            self.plen = fb
            s += 1
        n = m - s
        while n > 0:
            size = self.plen + coder.plan(self.pend, s, n)
            if size <= pages.PAYLOAD_SIZE and size <= fb * (self.n_frames + n):
                break
            n -= 1
        if n > 0:
            self.plen = coder.emit(self.page, pages.HEADER_SIZE + self.plen, self.pend, s,
                                   n) - pages.HEADER_SIZE
            self.n_frames += n
            s += n
        self.commit()
        if s < m:
            self.close_page()  # full, or the rest would not pay here
        return s

    # --- arice: one adaptive stream per page -------------------------------------------
    def _put_arice(self, s, m):
        coder = self.acoder
        page = self.page
        got = 0
        if self.n_frames == 0:
            if not coder.start(page, self.pend, s):  # not 12-bit counts
                if self.commits == 0:
                    self._retag(pages.ENC_PLAIN)
                else:
                    self.close_page()  # committed events only: the frames need a new page
                return s
            got = 1
        # the payload, then the event slots the events leave free
        got += coder.put(page, self.pend, s + got, m - s - got, pages.PAGE_SIZE
                         + pages.EVENT_SIZE * (pages.MAX_EVENTS - self.n_events))
        self.n_frames += got
        s += got
        bs = coder.bs
        self.plen = bs[0] - pages.HEADER_SIZE
        nb = bs[2]
        self.tail_bits = nb
        self.tail = (bs[1] << (8 - nb)) & 255
        end = bs[0] + (nb > 0)  # one past the stream's last byte, in the buffer
        if end > pages.PAGE_SIZE:
            self.claimed = (end - pages.PAGE_SIZE + pages.EVENT_SIZE - 1) // pages.EVENT_SIZE
            slots.spill(page, end)
        self.commit()
        if s < m:
            self.close_page()  # full, or the next frame is not 12-bit counts
        return s

    def _pays_alone(self, s, m):
        """Would a fresh compressed page holding frames s..m-1 cost no more than plain?"""
        if m - s < 2:
            return True
        self.coder.restart(self.pend, s)
        size = self.frame_bytes + self.coder.plan(self.pend, s + 1, m - s - 1)
        return size <= self.frame_bytes * (m - s)

    def _retag(self, enc):
        """Change the open page's encoding (before its first commit only)."""
        self.enc = enc
        self.page[6] = enc
        self.memory.write(self.addr + 6, self.mv_enc)

    # --- pages ---------------------------------------------------------------------
    def _claim(self, kind):
        if not self.overwrite and self.ring.full():
            raise RingFull()
        return self.ring.claim(self.flight, kind)

    def _open(self, first_frame):
        self.seq = self._claim(pages.KIND_DATA)
        self.enc = self.encoding
        pages.init_header(self.page, pages.KIND_DATA, self.enc, self.n_channels,
                          self.logger_id, self.flight, self.seq, first_frame)
        self.addr = page_address(self.seq)
        # a clean payload: commits write whole chunks, so what lies past the commit is
        # zeros, not the previous page's bytes
        slots.zero(self.page, pages.HEADER_SIZE, len(self.page))
        self.memory.write(self.addr + 4, self.mv_head)
        self.first_frame = first_frame
        self.n_frames = 0
        self.plen = 0  # payload bytes (rice pages; plain ones use n_frames)
        self.tail_bits = 0
        self.tail = 0
        self.n_events = 0
        self.claimed = 0
        self.commits = 0
        self.c_frames = 0  # frames covered by the last commit
        self.c_plen = 0
        self.c_events = 0
        self.is_open = True

    def commit(self):
        """Write what is new since the last commit, then the next commit slot."""
        if not self.is_open:
            return
        if self.enc == pages.ENC_PLAIN:
            self.plen = self.n_frames * self.frame_bytes
        memory = self.memory
        addr = self.addr
        a = pages.HEADER_SIZE + self.c_plen
        b = pages.HEADER_SIZE + self.plen
        spilt = b > pages.PAGE_SIZE and b > a  # new stream bytes in event slots
        if b > pages.PAGE_SIZE:
            b = pages.PAGE_SIZE
        if b > a:
            # whole chunks: bytes before `a` are rewritten with what they hold, bytes
            # after `b` are not covered by any commit yet
            chunks = self.chunks
            for i in range(a // CHUNK, (b + CHUNK - 1) // CHUNK):
                memory.write(addr + CHUNK * i, chunks[i])
        if self.n_events > self.c_events or spilt:
            # the whole table: what no commit covers yet is ignored, the rest unchanged
            memory.write(addr + pages.EVENTS_AT, self.mv_events)
        at = slots.fill_slot(self.page, self.commits, self.n_frames, self.plen,
                             self.n_events, self.tail_bits, self.tail)
        memory.write(addr + at, self.mv_slots[self.commits & 1])
        if self.commits == 0:
            memory.write(addr, self.mv_magic)  # the page exists from now on
        self.commits += 1
        self.c_frames = self.n_frames
        self.c_plen = self.plen
        self.c_events = self.n_events
        self.committed_end = self.first_frame + self.n_frames

    def close_page(self):
        if self.is_open:
            if self.n_frames > self.c_frames or self.n_events > self.c_events \
                    or self.commits == 0:
                self.commit()
            self.is_open = False
