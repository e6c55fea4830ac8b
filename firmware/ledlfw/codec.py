# The compressed data-page encoding (encoding 2, "rice"; docs/FORMAT.md, "Data page
# payload, encoding 2"): per channel and block, a fixed polynomial predictor of order
# 0..3 and a Rice parameter k, residuals split into a stream of k-bit low parts and a
# stream of unary high parts.
#
# The recorder keeps the frames of the block being filled in a buffer (int16,
# frame-major, as the frame queue gives them); at a commit it asks `plan` how many bytes
# a block of those frames takes, then `emit` writes it into the page buffer. Both run in
# viper on preallocated arrays: nothing here allocates (tests/firmware/test_codec.py
# proves it under heap_lock). The rules for choosing order and k are part of the
# contract with the host's reference encoder (host/ledl/codec.py), which must produce the
# same bytes.
import array
import micropython
from micropython import const

ENC_RICE = const(2)
MAX_K = const(14)
K_ZERO = const(15)  # the k field of a channel whose residuals are all zero: no bits
MAX_BLOCK_FRAMES = const(255)


@micropython.viper
def _analyse(frames: ptr16, start: int, n: int, nch: int, hist: ptr16, u: ptr32,
             params: ptr8) -> int:
    # Choose order and k per channel for frames[start : start + n]; the zigzag residuals
    # of the chosen order go to u[c * n + j]. Returns the block's size in bits.
    bits = 8 + 6 * nch
    for c in range(nch):
        h1 = int(hist[3 * c])
        h2 = int(hist[3 * c + 1])
        h3 = int(hist[3 * c + 2])
        if h1 & 0x8000:
            h1 -= 0x10000
        if h2 & 0x8000:
            h2 -= 0x10000
        if h3 & 0x8000:
            h3 -= 0x10000
        # pass 1: sum of zigzag residuals for every order
        x1 = h1
        x2 = h2
        x3 = h3
        s0 = 0
        s1 = 0
        s2 = 0
        s3 = 0
        i = start * nch + c
        for j in range(n):
            x = int(frames[i])
            if x & 0x8000:
                x -= 0x10000
            e = x
            s0 += (e + e) if e >= 0 else (-e - e - 1)
            e = x - x1
            s1 += (e + e) if e >= 0 else (-e - e - 1)
            e = x - 2 * x1 + x2
            s2 += (e + e) if e >= 0 else (-e - e - 1)
            e = x - 3 * x1 + 3 * x2 - x3
            s3 += (e + e) if e >= 0 else (-e - e - 1)
            x3 = x2
            x2 = x1
            x1 = x
            i += nch
        p = 0
        s = s0
        if s1 < s:
            p = 1
            s = s1
        if s2 < s:
            p = 2
            s = s2
        if s3 < s:
            p = 3
            s = s3
        if s == 0:
            params[c] = (p << 4) | K_ZERO
            continue
        # pass 2: the chosen order's residuals
        x1 = h1
        x2 = h2
        x3 = h3
        i = start * nch + c
        o = c * n
        for j in range(n):
            x = int(frames[i])
            if x & 0x8000:
                x -= 0x10000
            if p == 0:
                e = x
            elif p == 1:
                e = x - x1
            elif p == 2:
                e = x - 2 * x1 + x2
            else:
                e = x - 3 * x1 + 3 * x2 - x3
            u[o + j] = (e + e) if e >= 0 else (-e - e - 1)
            x3 = x2
            x2 = x1
            x1 = x
            i += nch
        # k: the largest k with n * 2**k <= s, then the cheapest of k-1, k, k+1
        k = 0
        while k < MAX_K and (n << (k + 1)) <= s:
            k += 1
        lo = k - 1 if k > 0 else 0
        hi = k + 1 if k < MAX_K else MAX_K
        t_lo = 0
        t_k = 0
        t_hi = 0
        for j in range(n):
            v = int(u[o + j])
            t_lo += v >> lo
            t_k += v >> k
            t_hi += v >> hi
        best = lo
        cost = n * (lo + 1) + t_lo
        if n * (k + 1) + t_k < cost:
            best = k
            cost = n * (k + 1) + t_k
        if n * (hi + 1) + t_hi < cost:
            best = hi
            cost = n * (hi + 1) + t_hi
        params[c] = (p << 4) | best
        bits += cost
    return bits


@micropython.viper
def _emit(out: ptr8, pos: int, u: ptr32, params: ptr8, n: int, nch: int) -> int:
    # Write the planned block at out[pos:], MSB first; returns the position after it.
    acc = n
    nb = 8
    for c in range(nch):
        acc = (acc << 6) | int(params[c])
        nb += 6
        while nb >= 8:
            nb -= 8
            out[pos] = acc >> nb
            pos += 1
            acc &= (1 << nb) - 1
    for c in range(nch):  # the low k bits of every residual
        k = int(params[c]) & 15
        if k == K_ZERO or k == 0:
            continue
        mask = (1 << k) - 1
        o = c * n
        for j in range(n):
            acc = (acc << k) | (int(u[o + j]) & mask)
            nb += k
            while nb >= 8:
                nb -= 8
                out[pos] = acc >> nb
                pos += 1
                acc &= (1 << nb) - 1
    for c in range(nch):  # the high parts in unary: q zeros, then a one
        k = int(params[c]) & 15
        if k == K_ZERO:
            continue
        o = c * n
        for j in range(n):
            q = int(u[o + j]) >> k
            while q >= 8:
                acc <<= 8
                out[pos] = acc >> nb
                pos += 1
                acc &= (1 << nb) - 1
                q -= 8
            acc = (acc << (q + 1)) | 1
            nb += q + 1
            while nb >= 8:
                nb -= 8
                out[pos] = acc >> nb
                pos += 1
                acc &= (1 << nb) - 1
    if nb > 0:
        out[pos] = acc << (8 - nb)
        pos += 1
    return pos


@micropython.viper
def _restart(hist: ptr16, frames: ptr16, start: int, nch: int):
    # A page's first frame: the predictor history is that frame, three times.
    i = start * nch
    for c in range(nch):
        x = frames[i + c]
        hist[3 * c] = x
        hist[3 * c + 1] = x
        hist[3 * c + 2] = x


@micropython.viper
def _advance(hist: ptr16, frames: ptr16, start: int, n: int, nch: int):
    # After a block: the history is its last three samples (fewer from the block if short).
    j0 = n - 3 if n > 3 else 0
    for c in range(nch):
        for j in range(j0, n):
            hist[3 * c + 2] = hist[3 * c + 1]
            hist[3 * c + 1] = hist[3 * c]
            hist[3 * c] = frames[(start + j) * nch + c]


class Coder:
    """Block encoder for one page at a time, `n_channels` wide, blocks of at most
    `max_frames` frames. `frames` arguments are int16 (or uint16) arrays, frame-major."""

    def __init__(self, n_channels, max_frames):
        self.nch = n_channels
        self.hist = array.array("h", bytes(6 * n_channels))
        self.u = array.array("i", bytes(4 * n_channels * max_frames))
        self.params = bytearray(n_channels)

    def restart(self, frames, start):
        """Frame `start` of `frames` is the page's first (raw) frame."""
        _restart(self.hist, frames, start, self.nch)

    def plan(self, frames, start, n):
        """Bytes a block of frames[start : start + n] takes; `emit` writes that block."""
        return (_analyse(frames, start, n, self.nch, self.hist, self.u, self.params)
                + 7) >> 3

    def emit(self, out, pos, frames, start, n):
        """Write the block last planned (same frames) at out[pos:]; returns the new end."""
        end = _emit(out, pos, self.u, self.params, n, self.nch)
        _advance(self.hist, frames, start, n, self.nch)
        return end
