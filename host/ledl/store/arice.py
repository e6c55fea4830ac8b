"""The adaptive compressed data-page encoding (encoding 3, "arice"; docs/FORMAT.md
"Data page payload, encoding 3"): a numpy decoder and the reference encoder.

Decoding: the Rice parameter and the predictor of every sample follow from the samples
before it in the page, so a page is inherently sequential, but pages are independent.
`decode_many` therefore decodes all the pages of a dump at once, one numpy step per
sample position *within* a page, every page a lane of the vectors: a full dump (254
pages) takes as many steps as its fullest page has samples (~3000 for a flight).

The reference encoder (`encode_pages`) is the firmware's (firmware/ledlfw/arice.py and
the recorder's page rules) in plain Python: the same choices, byte for byte; the tests
hold the two to each other.
"""
import dataclasses

import numpy as np

from .. import formats as f
from ..errors import FormatError

ENC_ARICE = int(f.Encoding.ARICE)
MAX_SAMPLE = 4095
CREDIT_BITS = 256
K_RAW = 11
Q_LIMIT = 12
N_HALVE = 16
A_INIT = 8
ORDER_DECAY = 5
SAMPLE_BITS = 12
PAD = 64  # zero bits appended to every lane, so that reads past a stream stay in bounds
SPILL_MAX = f.EVENT_SIZE * f.N_EVENT_SLOTS  # stream bytes the event table can take (80)
STREAM_MAX = f.PAYLOAD_SIZE + SPILL_MAX  # a page's stream, at most (2000 bytes)


# --- event slots a stream claims (FORMAT.md) ----------------------------------------
def claimed_slots(n_bytes):
    """Event slots a stream of `n_bytes` bytes (its incomplete last byte included) uses:
    the bytes past the payload, 8 a slot, from slot 9 downward."""
    return max(0, -(-(n_bytes - f.PAYLOAD_SIZE) // f.EVENT_SIZE))


def spill_offsets(n_bytes):
    """Page offsets of stream bytes 1920 .. n_bytes-1: stream byte 1920 + 8j + i is byte
    i of event slot 9 - j."""
    r = np.arange(max(0, n_bytes - f.PAYLOAD_SIZE))
    return f.EVENTS_OFFSET + f.EVENT_SIZE * (f.N_EVENT_SLOTS - 1 - r // f.EVENT_SIZE) \
        + r % f.EVENT_SIZE


def stream_bytes(raw, n_bytes):
    """The first `n_bytes` bytes of a page's stream, from the payload and then from the
    event slots it claims."""
    head = bytes(raw[f.HEADER_SIZE:f.HEADER_SIZE + min(n_bytes, f.PAYLOAD_SIZE)])
    spill = n_bytes - f.PAYLOAD_SIZE
    if spill <= 0:
        return head
    last = f.EVENTS_OFFSET + f.EVENT_SIZE * (f.N_EVENT_SLOTS - 1)  # entry 9
    claimed = b"".join(raw[last - f.EVENT_SIZE * j:last - f.EVENT_SIZE * (j - 1)]
                       for j in range(claimed_slots(n_bytes)))
    return head + bytes(claimed[:spill])


def page_image(stream, n_events=0):
    """Where a stream's bytes lie in a page: (payload bytes, {page offset: byte}) for
    the bytes past the payload; checks they leave room for `n_events` events."""
    if claimed_slots(len(stream)) + n_events > f.N_EVENT_SLOTS:
        raise FormatError("compressed page: stream and events overlap")
    spill = stream[f.PAYLOAD_SIZE:]
    return bytes(stream[:f.PAYLOAD_SIZE]), dict(zip(spill_offsets(len(stream)).tolist(), spill))


# --- decoding ----------------------------------------------------------------------
def decode_many(pages, n_channels):
    """Frames of several encoding-3 pages with `n_channels` channels each.

    `pages`: (payload, n_bits, n_frames) per page: the payload with its tail byte
    appended, and the number of bits that are the stream. Returns one entry per page:
    an int16 array (n_frames, n_channels), or a FormatError saying what is wrong."""
    out = [None] * len(pages)
    coded = []
    for i, (_payload, n_bits, n_frames) in enumerate(pages):
        if n_frames == 0:
            out[i] = (np.zeros((0, n_channels), np.int16) if n_bits == 0 else
                      FormatError("compressed page: payload without frames"))
        elif n_bits < SAMPLE_BITS * n_channels:
            out[i] = FormatError("compressed page: payload shorter than its first frame")
        else:
            coded.append(i)
    if coded:
        decoded = _decode_streams([pages[i] for i in coded], n_channels)
        for i, got in zip(coded, decoded):
            out[i] = got
    return out


def decode_payload(payload, n_bits, n_frames, n_channels):
    """One page's frames (n_frames, n_channels) int16; FormatError if it is not sound."""
    got = decode_many([(payload, n_bits, n_frames)], n_channels)[0]
    if isinstance(got, FormatError):
        raise got
    return got


def _windows(pages):
    """All the pages' bytes in one row, and for every byte the 40 bits starting there
    (int64): the (at most 25) bits of any one sample's code are one gather, a shift and
    a mask. Returns (windows, first byte of every page)."""
    sizes = [len(payload) + PAD // 8 for payload, _b, _n in pages]
    starts = np.concatenate(([0], np.cumsum(sizes)))
    raw = np.zeros(starts[-1] + 4, np.int64)
    for at, (payload, _b, _n) in zip(starts, pages):
        raw[at:at + len(payload)] = np.frombuffer(bytes(payload), np.uint8)
    win = raw[:-4] << 32
    for j in range(1, 5):
        win |= raw[j:len(raw) - 4 + j] << (32 - 8 * j)
    return win, starts[:-1]


# leading zeros of a 12-bit value (12 for 0): the unary part, or an escape
_LZ12 = (SAMPLE_BITS - np.frexp(np.arange(1 << SAMPLE_BITS))[1]).astype(np.int64)
_ORDER_OF = np.array([1, 2, 3, 0])  # order statistics are kept in this order (ties)


def _decode_streams(pages, nch):
    win, starts = _windows(pages)
    lanes = len(pages)
    n_frames = np.array([n for _p, _b, n in pages])
    n_bits = np.array([b for _p, b, _n in pages])
    begin = 8 * starts  # every lane's stream, in bits of the one row
    limit = begin + n_bits  # reads past a stream's end stay in its padding

    def read32(gpos):
        """The 32 bits starting at global bit position gpos."""
        return (win[gpos >> 3] >> (8 - (gpos & 7))) & 0xFFFFFFFF

    frames = int(n_frames.max())
    out = np.zeros((frames, nch, lanes), np.int64)
    for c in range(nch):
        out[0, c] = read32(begin + SAMPLE_BITS * c) >> 20
    h = out[0].copy()
    d1 = np.zeros((nch, lanes), np.int64)
    d2 = np.zeros((nch, lanes), np.int64)
    acc = np.full((nch, lanes), A_INIT, np.int64)
    cnt = np.ones((nch, lanes), np.int64)
    stats = np.zeros((nch, 4, lanes), np.int64)  # orders 1, 2, 3, 0
    gpos = begin + SAMPLE_BITS * nch
    excess = np.full(lanes, -CREDIT_BITS, np.int64)
    lane = np.arange(lanes)
    res = np.empty((4, lanes), np.int64)
    end = gpos.copy()  # where each lane's last frame ended
    ending = {}
    for i, n in enumerate(n_frames):
        ending.setdefault(int(n), []).append(i)
    for t in range(1, frames):
        if t in ending:  # lanes whose frames are all decoded: note where they ended
            done = ending[t]
            end[done] = gpos[done]
        for c in range(nch):
            # lanes past their frames run on harmlessly (their reads stay in bounds)
            bits = read32(np.minimum(gpos, limit))
            s = stats[c]
            pick = np.argmin(s, axis=0)  # the first smallest: ties go 1, 2, 3, 0
            order = _ORDER_OF[pick]
            a, m = acc[c], cnt[c]
            k = np.maximum(np.frexp((a + m - 1) // m - 1)[1] - 1, 0)
            raw = (k >= K_RAW) | (excess > 0)
            k[raw] = 0
            head = bits >> 20
            q = _LZ12[head]
            esc = q >= Q_LIMIT
            second = (bits >> (20 - np.where(esc, Q_LIMIT, q + 1))) & 0xFFF
            u = (q << k) | (second >> (SAMPLE_BITS - k))
            hc, d1c, d2c = h[c], d1[c], d2[c]
            x = hc * (order > 0) + d1c * (order > 1) + d2c * (order > 2) \
                + ((u >> 1) ^ -(u & 1))
            step = q + 1 + k
            x[esc] = second[esc]
            step[esc] = Q_LIMIT + SAMPLE_BITS
            x[raw] = head[raw]
            step[raw] = SAMPLE_BITS
            gpos += step
            excess += step - SAMPLE_BITS
            e1 = x - hc
            e2 = e1 - d1c
            res[0], res[1], res[2], res[3] = e1, e2, e2 - d2c, x
            us = (res << 1) ^ (res >> 63)  # zigzag
            a = a + us[pick, lane]
            m = m + 1
            full = m >= N_HALVE
            acc[c] = a >> full
            cnt[c] = m >> full
            s += us - (s >> ORDER_DECAY)
            h[c], d1[c], d2[c] = x, e1, e2
            out[t, c] = x
    if frames in ending:
        done = ending[frames]
        end[done] = gpos[done]
    pos = end - begin
    result = []
    for i in range(lanes):
        n = int(n_frames[i])
        if pos[i] > n_bits[i]:
            result.append(FormatError("compressed page: stream shorter than its frames"))
        elif n_bits[i] - pos[i] >= 8:
            result.append(FormatError("compressed page: bytes after the last frame"))
        else:
            x = out[:n, :, i]
            if x.min() < 0 or x.max() > MAX_SAMPLE:
                result.append(FormatError("compressed page: a sample outside 12 bits"))
            else:
                result.append(x.astype(np.int16))
    return result


def _zigzag(e):
    return np.where(e >= 0, 2 * e, -2 * e - 1)


# --- the reference encoder ---------------------------------------------------------
class _Writer:
    """MSB-first bit writer over a page payload, as the firmware's (pos, acc, nb)."""

    def __init__(self):
        self.buf = bytearray()
        self.acc = 0
        self.nb = 0

    def put(self, value, width):
        self.acc = (self.acc << width) | value
        self.nb += width
        while self.nb >= 8:
            self.nb -= 8
            self.buf.append(self.acc >> self.nb)
            self.acc &= (1 << self.nb) - 1

    @property
    def bits(self):
        return 8 * len(self.buf) + self.nb

    def mark(self):
        return len(self.buf), self.acc, self.nb

    def back(self, mark):
        n, self.acc, self.nb = mark
        del self.buf[n:]

    def tail(self):
        return self.nb, (self.acc << (8 - self.nb)) & 255 if self.nb else 0


def _code(w, st, x, raw):
    """Code sample x of a channel with state st = [h, d1, d2, A, N, s0..s3]; `raw`: the
    page's excess says raw. Returns the bits it took beyond 12."""
    h, d1, d2, a, m = st[:5]
    s = st[5:]
    e1 = x - h
    e2 = e1 - d1
    us = [2 * e if e >= 0 else -2 * e - 1 for e in (x, e1, e2, e2 - d2)]
    order, best = 1, s[1]
    for p in (2, 3, 0):
        if s[p] < best:
            order, best = p, s[p]
    u = us[order]
    k = 0
    while (m << (k + 1)) < a:
        k += 1
    extra = 0
    if k >= K_RAW or raw:
        w.put(x, SAMPLE_BITS)
    else:
        q = u >> k
        if q < Q_LIMIT:
            w.put(0, q)
            w.put((1 << k) | (u & ((1 << k) - 1)), k + 1)
            extra = q + k - 11
        else:
            w.put(0, Q_LIMIT)
            w.put(x, SAMPLE_BITS)
            extra = Q_LIMIT
    a += u
    m += 1
    if m >= N_HALVE:
        a >>= 1
        m >>= 1
    st[:] = [x, e1, e2, a, m] + [s[p] + us[p] - (s[p] >> ORDER_DECAY) for p in range(4)]
    return extra


@dataclasses.dataclass
class EncodedPage:
    encoding: int  # ENC_ARICE or formats.Encoding.PLAIN
    first_frame: int
    n_frames: int = 0
    payload: bytearray = dataclasses.field(default_factory=bytearray)  # whole bytes
    tail_bits: int = 0
    tail: int = 0
    committed: bool = False
    closed: bool = False
    writer: _Writer = None
    state: list = None
    excess: int = 0


def _fits12(frame):
    return bool(np.all((frame >= 0) & (frame <= MAX_SAMPLE)))


def encode_pages(samples, block_frames=10):
    """Pages of one uninterrupted flight stretch (frames, nch), exactly as the recorder
    fills them with encoding 3: blocks of `block_frames` frames, each committed."""
    x = np.asarray(samples, np.int64)
    nch = x.shape[1]
    pages = []
    for b0 in range(0, len(x), block_frames):
        _flush(pages, x, b0, min(b0 + block_frames, len(x)), nch)
    for p in pages:
        if p.encoding == ENC_ARICE:
            p.payload = bytearray(p.writer.buf)
            p.tail_bits, p.tail = p.writer.tail()
    return pages


def _flush(pages, x, s, m, nch):
    for _ in range(3 * (m - s) + 3):
        if s >= m:
            return
        page = pages[-1] if pages and not pages[-1].closed else None
        if page is None:
            page = EncodedPage(ENC_ARICE, s)
            pages.append(page)
        if page.encoding == ENC_ARICE:
            s = _put_arice(page, x, s, m, nch)
        else:
            s = _put_plain(page, x, s, m, nch)
    raise AssertionError("flush did not progress")


def _put_plain(page, x, s, m, nch):
    room = f.frames_per_page(nch) - page.n_frames
    if room == 0:
        page.closed = True
        return s
    cnt = min(m - s, room)
    page.payload += x[s:s + cnt].astype("<i2").tobytes()
    page.n_frames += cnt
    page.committed = True
    return s + cnt


def _put_frames(page, x, s, n, nch, limit_bits):
    """Frames x[s:s+n] into the page's stream while they fit; returns how many did."""
    w = page.writer
    done = 0
    for j in range(s, s + n):
        if not _fits12(x[j]):
            break
        mark = w.mark()
        saved = [list(st) for st in page.state], page.excess
        for c in range(nch):
            page.excess += _code(w, page.state[c], int(x[j, c]), page.excess > 0)
        if w.bits > limit_bits:
            w.back(mark)
            page.state, page.excess = saved
            break
        done += 1
    return done


def _put_arice(page, x, s, m, nch):
    got = 0
    if page.n_frames == 0:
        if not _fits12(x[s]):
            if not page.committed:
                page.encoding = int(f.Encoding.PLAIN)
            else:
                page.closed = True
            return s
        page.writer = _Writer()
        for v in x[s]:
            page.writer.put(int(v), SAMPLE_BITS)
        page.state = [[int(v), 0, 0, A_INIT, 1, 0, 0, 0, 0] for v in x[s]]
        page.excess = -CREDIT_BITS
        got = 1
    got += _put_frames(page, x, s + got, m - s - got, nch, 8 * STREAM_MAX)
    page.n_frames += got
    page.committed = True
    if s + got < m:
        page.closed = True
    return s + got


def page_bits(page):
    """(payload with its tail byte, stream bits) of an encoded page, as a decoder gets it."""
    payload = bytes(page.payload) + (bytes([page.tail]) if page.tail_bits else b"")
    return payload, 8 * len(page.payload) + page.tail_bits
