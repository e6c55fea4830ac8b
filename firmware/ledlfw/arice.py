# The adaptive compressed data-page encoding (encoding 3, "arice"; docs/FORMAT.md "Data
# page payload, encoding 3"). The payload is one bit stream, MSB first: the page's first
# frame in 12 bits a sample, then every further frame, sample by sample: the residual of
# a fixed predictor of order 0..3, Rice-coded with a parameter k, both chosen from the
# channel's past samples in the page alone (no side information): the order whose recent
# residuals were smallest, k from the running mean of the residuals (LOCO-I / JPEG-LS).
# A sample is stored raw (12 bits) when k would be >= K_RAW, and for the rest of the
# page once its samples have cost more than 12 bits each (beyond a credit of
# CREDIT_BITS): a page never costs more than 12 bits a sample plus CREDIT_BITS + 12.
# The stream is bit-exact: a commit covers the whole bytes, and its last 0..7 bits ride
# in the commit slot's reserved bytes, so no block pays for padding or a header.
#
# All here is viper on preallocated arrays and allocates nothing; the state of every
# channel lives twice (ping-pong by frame), so a frame that does not fit the page is
# undone for free. host/ledl/codec_arice.py is the reference that must give the same bytes.
import array
import micropython
from micropython import const

MAX_SAMPLE = const(4095)
CREDIT_BITS = const(256)
K_RAW = const(11)  # k >= K_RAW: the sample is stored raw, 12 bits
Q_LIMIT = const(12)  # Q_LIMIT zeros: an escape, the sample follows raw in 12 bits
N_HALVE = const(16)  # the running counts halve when N reaches this
A_INIT = const(8)
ORDER_DECAY = const(5)  # order statistics: s += u - (s >> ORDER_DECAY)
OFS = const(0x10000)  # signed words are stored + OFS: viper reads ptr32 unsigned
EX_OFS = const(0x10000000)  # the same for the excess, which can reach -12 a sample
STW = const(9)  # state words per channel: x, d1, d2, A, N, s0, s1, s2, s3
# stream state `bs`: [0] next byte index in `out`, [1] pending bits, [2] their count,
# [3] which copy of the channel state is current, [4] the page's excess: bits its
# coded samples took beyond 12 each, minus CREDIT_BITS (> 0: the rest is raw)


@micropython.viper
def _start(frames: ptr16, start: int, nch: int, st: ptr32, bs: ptr32, out: ptr8,
           at: int) -> int:
    # A page's first frame, raw, 12 bits a sample; the state restarts from it. Returns
    # 0 if a sample is not a 12-bit count (nothing written).
    i = start * nch
    for c in range(nch):
        if int(frames[i + c]) > MAX_SAMPLE:
            return 0
    pos = at
    acc = 0
    nb = 0
    for c in range(nch):
        x = int(frames[i + c])
        b = c * STW
        st[b] = x
        st[b + 1] = OFS
        st[b + 2] = OFS
        st[b + 3] = A_INIT
        st[b + 4] = 1
        st[b + 5] = 0
        st[b + 6] = 0
        st[b + 7] = 0
        st[b + 8] = 0
        acc = (acc << 12) | x
        nb += 12
        while nb >= 8:
            nb -= 8
            out[pos] = acc >> nb
            pos += 1
            acc &= (1 << nb) - 1
    out[pos] = acc << (8 - nb)
    bs[0] = pos
    bs[1] = acc
    bs[2] = nb
    bs[3] = 0
    bs[4] = EX_OFS - CREDIT_BITS
    return 1


@micropython.viper
def _encode(frames: ptr16, start: int, n: int, nch: int, st: ptr32, bs: ptr32,
            out: ptr8, limit: int) -> int:
    # Code frames[start : start + n] after the stream in `bs`; stops before the first
    # frame that would end past byte `limit` (or holds a sample that is not a 12-bit
    # count). Returns the frames coded.
    pos = int(bs[0])
    acc = int(bs[1])
    nb = int(bs[2])
    par = int(bs[3])
    ex = int(bs[4]) - EX_OFS
    half = nch * STW
    done = 0
    i = start * nch
    while done < n:
        pos0 = pos
        acc0 = acc
        nb0 = nb
        ex0 = ex
        cur = par * half
        nxt = half - cur
        bad = 0
        for c in range(nch):
            x = int(frames[i])
            i += 1
            if x > MAX_SAMPLE:
                bad = 1
                break
            b = cur + c * STW
            h = int(st[b])
            d1 = int(st[b + 1]) - OFS
            d2 = int(st[b + 2]) - OFS
            a = int(st[b + 3])
            m = int(st[b + 4])
            s0 = int(st[b + 5])
            s1 = int(st[b + 6])
            s2 = int(st[b + 7])
            s3 = int(st[b + 8])
            e0 = x
            e1 = x - h
            e2 = e1 - d1
            e3 = e2 - d2
            u0 = (e0 + e0) ^ (e0 >> 31)  # zigzag (|e| < 2**31)
            u1 = (e1 + e1) ^ (e1 >> 31)  # zigzag (|e| < 2**31)
            u2 = (e2 + e2) ^ (e2 >> 31)  # zigzag (|e| < 2**31)
            u3 = (e3 + e3) ^ (e3 >> 31)  # zigzag (|e| < 2**31)
            u = u1
            s = s1
            if s2 < s:
                u = u2
                s = s2
            if s3 < s:
                u = u3
                s = s3
            if s0 < s:
                u = u0
            k = 0
            while (m << (k + 1)) < a:
                k += 1
            if k >= K_RAW or ex > 0:
                acc = (acc << 12) | x
                nb += 12
            else:
                q = u >> k
                if q < Q_LIMIT:
                    ex += q + k - 11
                    acc <<= q
                    nb += q
                    while nb >= 8:
                        nb -= 8
                        out[pos] = acc >> nb
                        pos += 1
                        acc &= (1 << nb) - 1
                    acc = (acc << (k + 1)) | (1 << k) | (u & ((1 << k) - 1))
                    nb += k + 1
                else:
                    ex += Q_LIMIT
                    acc <<= Q_LIMIT
                    nb += Q_LIMIT
                    while nb >= 8:
                        nb -= 8
                        out[pos] = acc >> nb
                        pos += 1
                        acc &= (1 << nb) - 1
                    acc = (acc << 12) | x
                    nb += 12
            while nb >= 8:
                nb -= 8
                out[pos] = acc >> nb
                pos += 1
                acc &= (1 << nb) - 1
            a += u
            m += 1
            if m >= N_HALVE:
                a >>= 1
                m >>= 1
            b = nxt + c * STW
            st[b] = x
            st[b + 1] = e1 + OFS
            st[b + 2] = e2 + OFS
            st[b + 3] = a
            st[b + 4] = m
            st[b + 5] = s0 + u0 - (s0 >> ORDER_DECAY)
            st[b + 6] = s1 + u1 - (s1 >> ORDER_DECAY)
            st[b + 7] = s2 + u2 - (s2 >> ORDER_DECAY)
            st[b + 8] = s3 + u3 - (s3 >> ORDER_DECAY)
        if bad or pos > limit or (pos == limit and nb > 0):
            pos = pos0
            acc = acc0
            nb = nb0
            ex = ex0
            break
        par = 1 - par
        done += 1
    out[pos] = acc << (8 - nb)
    bs[0] = pos
    bs[1] = acc
    bs[2] = nb
    bs[3] = par
    bs[4] = ex + EX_OFS
    return done


class Coder:
    """Encoding-3 stream writer into a page buffer whose payload starts at `base`.
    `frames` arguments are uint16 (or int16) arrays, frame-major, `n_channels` wide."""

    def __init__(self, n_channels, base):
        self.nch = n_channels
        self.base = base
        self.st = array.array("i", bytes(8 * STW * n_channels))
        self.bs = array.array("i", bytes(20))

    def start(self, out, frames, start):
        """A new page from frame `start`; False if it is not 12-bit counts."""
        return _start(frames, start, self.nch, self.st, self.bs, out, self.base) == 1

    def put(self, out, frames, start, n, end):
        """Code up to n frames from frames[start], ending by buffer byte `end`; returns
        how many fitted (the rest start another page)."""
        return _encode(frames, start, n, self.nch, self.st, self.bs, out, end)

    def bits(self):
        """Payload bits so far."""
        return 8 * (self.bs[0] - self.base) + self.bs[2]

    def whole(self):
        """Payload bytes complete so far (what a commit's payload_len covers)."""
        return self.bs[0] - self.base

    def tail(self):
        """(count, bits) of the stream's last incomplete byte, MSB-aligned."""
        nb = self.bs[2]
        return nb, (self.bs[1] << (8 - nb)) & 255 if nb else 0
