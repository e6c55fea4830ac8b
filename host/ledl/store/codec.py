"""The compressed data-page encoding (encoding 2, docs/FORMAT.md "Data page payload,
encoding 2"): decoding with numpy, and a reference encoder.

`decode_payload` turns a page's payload into its frames: one Python step per block
(a block is at most 255 frames, usually 10), everything inside a block vectorised.
`encode_pages` is the reference for the firmware (firmware/ledlfw/codec.py and the
recorder's page rules): the same choices, byte for byte, written with numpy; the tests
hold the two to each other. `measure` is what `ledl codec` prints.
"""
import dataclasses
import functools

import numpy as np

from .. import formats as f
from ..errors import FormatError

ENC_RICE = f.Encoding.RICE
MAX_K = 14
K_ZERO = 15  # k field of a channel whose residuals are all zero in the block
PARAM_BITS = 6  # order (2 bits) then k (4 bits), per channel
_J = np.arange(16)


# --- decoding ----------------------------------------------------------------------
def decode_payload(payload, n_frames, n_channels):
    """The frames (n_frames, n_channels) int16 of an encoding-2 payload; FormatError if
    the payload does not hold exactly that many frames."""
    buf = np.frombuffer(bytes(payload), np.uint8)
    out = np.empty((n_frames, n_channels), np.int64)
    raw = 2 * n_channels
    if n_frames == 0:
        if len(buf):
            raise FormatError("compressed page: payload without frames")
        return out.astype(np.int16)
    if len(buf) < raw:
        raise FormatError("compressed page: payload shorter than its first frame")
    out[0] = buf[:raw].view("<i2")
    hist = np.repeat(out[0][:, None], 3, axis=1)  # x[-1], x[-2], x[-3] per channel
    bits = np.unpackbits(buf[raw:])
    ones = np.flatnonzero(bits)
    pos, frame = 0, 1
    while frame < n_frames:
        n, x, pos = _block(bits, ones, pos, n_channels, hist)
        if frame + n > n_frames:
            raise FormatError("compressed page: blocks hold more frames than the page")
        out[frame:frame + n] = x.T
        hist = np.concatenate([hist[:, ::-1], x], axis=1)[:, :-4:-1]
        frame += n
    if pos != len(bits):
        raise FormatError("compressed page: bytes after the last block")
    if out.min() < -32768 or out.max() > 32767:
        raise FormatError("compressed page: a sample outside int16")
    return out.astype(np.int16)


@functools.lru_cache(maxsize=512)
def decode_cached(payload, n_frames, n_channels):
    """decode_payload for `bytes`, remembered: the page checker decodes every compressed
    page to validate it, and the flight decoder then gets the same frames for free.
    The array is shared: do not modify it."""
    frames = decode_payload(payload, n_frames, n_channels)
    frames.flags.writeable = False
    return frames


def _field(bits, starts, widths):
    """Unsigned big-endian fields of `widths` bits at bit offsets `starts` (vectorised)."""
    w = widths[:, None]
    j = _J[None, :MAX_K + 1]
    idx = np.minimum(starts[:, None] + j, len(bits) - 1)
    take = (j < w) & (bits[idx] == 1)
    return (take.astype(np.int64) << np.maximum(w - 1 - j, 0)).sum(axis=1)


def _block(bits, ones, pos, nch, hist):
    """Decode the block at bit `pos`: (n, samples (nch, n), bit position after it)."""
    head = pos + 8 + PARAM_BITS * nch
    if head > len(bits):
        raise FormatError("compressed page: block header cut short")
    n = int(_field(bits, np.array([pos]), np.array([8]))[0])
    params = _field(bits, pos + 8 + PARAM_BITS * np.arange(nch), np.full(nch, PARAM_BITS))
    if n == 0:
        raise FormatError("compressed page: empty block")
    order, k = params >> 4, params & 15
    coded = k != K_ZERO
    widths = np.repeat(k[coded], n)  # channel-major: every residual of a channel, in turn
    ends = np.cumsum(widths)
    low_end = head + (int(ends[-1]) if len(ends) else 0)
    if low_end > len(bits):
        raise FormatError("compressed page: block cut short")
    low = _field(bits, head + ends - widths, widths)
    first = np.searchsorted(ones, low_end)
    stops = ones[first:first + len(widths)]
    if len(stops) < len(widths):
        raise FormatError("compressed page: block cut short")
    q = np.diff(stops, prepend=low_end - 1) - 1
    u = (q << widths) | low
    e = np.zeros((nch, n), np.int64)
    e[coded] = ((u >> 1) ^ -(u & 1)).reshape(-1, n)
    end = int(stops[-1]) + 1 if len(stops) else low_end
    return n, _integrate(e, order, hist), (end + 7) // 8 * 8


def _integrate(e, order, hist):
    """Samples from order-p residuals (p per channel) and the history before them."""
    x = e.copy()
    h1, h2, h3 = hist[:, 0], hist[:, 1], hist[:, 2]
    start = (h1, h1 - h2, h1 - 2 * h2 + h3)  # x, its 1st and 2nd difference at t = -1
    for p in (1, 2, 3):
        rows = order == p
        if rows.any():
            d = e[rows]
            for level in range(p - 1, -1, -1):
                d = start[level][rows, None] + np.cumsum(d, axis=1)
            x[rows] = d
    return x


# --- the reference encoder ---------------------------------------------------------
def _zigzag(e):
    return np.where(e >= 0, 2 * e, -2 * e - 1)


def plan_block(frames, hist):
    """Order and k per channel for `frames` (n, nch) after `hist` (nch, 3), as the
    firmware chooses them. Returns (params (nch,), u (nch, n), bits)."""
    x = np.asarray(frames, np.int64).T
    nch, n = x.shape
    seq = np.concatenate([hist[:, ::-1], x], axis=1)
    z = np.stack([_zigzag(np.diff(seq, p, axis=1)[:, 3 - p:]) for p in range(4)])
    sums = z.sum(axis=2)  # (order, channel)
    order = np.argmin(sums, axis=0)  # ties: the lowest order
    rows = np.arange(nch)
    s, u = sums[order, rows], z[order, rows]
    k = sum((n << kk) <= s for kk in range(1, MAX_K + 1)).astype(np.int64)
    cands = np.stack([np.maximum(k - 1, 0), k, np.minimum(k + 1, MAX_K)])  # (3, nch)
    costs = n * (cands + 1) + (u[None] >> cands[:, :, None]).sum(axis=2)
    pick = np.argmin(costs, axis=0)  # ties: the first of k-1, k, k+1
    best = cands[pick, rows]
    cost = np.where(s == 0, 0, costs[pick, rows])
    kcode = np.where(s == 0, K_ZERO, best)
    return (order << 4) | kcode, u, 8 + PARAM_BITS * nch + int(cost.sum())


def emit_block(params, u):
    """The bytes of a planned block (MSB first, zero-padded to a byte)."""
    nch, n = u.shape
    k = params & 15
    coded = k != K_ZERO
    head = [(n, 8)] + [(int(p), PARAM_BITS) for p in params]
    vals = np.array([v for v, _ in head], np.int64)
    wids = np.array([w for _, w in head], np.int64)
    cu, ck = u[coded].ravel(), np.repeat(k[coded], n)
    parts = [_bits(vals, wids), _bits(cu & ((1 << ck) - 1), ck)]
    q = cu >> ck
    unary = np.zeros(int((q + 1).sum()), np.uint8)
    unary[np.cumsum(q + 1) - 1] = 1
    parts.append(unary)
    return np.packbits(np.concatenate(parts)).tobytes()


def _bits(values, widths):
    j = _J[None, :]
    w = widths[:, None]
    shift = np.maximum(w - 1 - j, 0)
    b = ((values[:, None] >> shift) & 1).astype(np.uint8)
    return b[j < w]


@dataclasses.dataclass
class EncodedPage:
    encoding: int  # formats.Encoding.PLAIN or ENC_RICE
    first_frame: int
    n_frames: int = 0
    payload: bytearray = dataclasses.field(default_factory=bytearray)
    committed: bool = False  # a commit slot would be written by now
    closed: bool = False
    hist: np.ndarray = None  # predictor history (nch, 3) of a compressed page


def encode_pages(samples, block_frames=10, compress=True):
    """Pages of one uninterrupted flight stretch, `samples` (frames, nch) int16, exactly
    as the recorder fills them: blocks of `block_frames` frames, each placed (and
    committed) whole or split at a page's end; a page starts compressed only if its
    first block pays, a compressed page takes a block only if it still pays and fits."""
    x = np.asarray(samples, np.int64)
    nch = x.shape[1]
    pages = []
    for b0 in range(0, len(x), block_frames):
        _flush(pages, x, b0, min(b0 + block_frames, len(x)), nch, compress)
    return pages


def _flush(pages, x, s, m, nch, compress):
    for _ in range(3 * (m - s) + 3):  # every pass places frames or closes a page
        if s >= m:
            return
        page = pages[-1] if pages and not pages[-1].closed else None
        if page is None:
            enc = ENC_RICE if compress else int(f.Encoding.PLAIN)
            page = EncodedPage(enc, s)
            pages.append(page)
        s = (_put_rice if page.encoding == ENC_RICE else _put_plain)(page, x, s, m, nch)
    raise AssertionError("flush did not progress")


def _close(page):
    page.closed = True  # the next frames need a new page


def _put_plain(page, x, s, m, nch):
    room = f.frames_per_page(nch) - page.n_frames
    if room == 0:
        _close(page)
        return s
    cnt = min(m - s, room)
    page.payload += x[s:s + cnt].astype("<i2").tobytes()
    page.n_frames += cnt
    page.committed = True
    return s + cnt


def _put_rice(page, x, s, m, nch):
    raw = 2 * nch
    if page.n_frames == 0:
        if not page.committed and not _pays_alone(x, s, m, nch):
            page.encoding = int(f.Encoding.PLAIN)
            return s
        page.payload += x[s].astype("<i2").tobytes()
        page.hist = np.repeat(x[s][:, None], 3, axis=1)
        page.n_frames, s = 1, s + 1
    n = m - s
    while n > 0:
        params, u, bits = plan_block(x[s:s + n], page.hist)
        size = len(page.payload) + (bits + 7) // 8
        if size <= f.PAYLOAD_SIZE and size <= raw * (page.n_frames + n):
            break
        n -= 1
    if n == 0:
        if s < m:
            _close(page)
        page.committed = True
        return s
    page.payload += emit_block(params, u)
    seq = np.concatenate([page.hist[:, ::-1], x[s:s + n].T], axis=1)
    page.hist = seq[:, :-4:-1]
    page.n_frames += n
    page.committed = True
    if s + n < m:
        _close(page)  # full, or the rest would not pay here
    return s + n


def _pays_alone(x, s, m, nch):
    """Does a fresh compressed page holding frames s..m-1 cost no more than plain?"""
    if m - s < 2:
        return True
    hist = np.repeat(x[s][:, None], 3, axis=1)
    _params, _u, bits = plan_block(x[s + 1:m], hist)
    return 2 * nch + (bits + 7) // 8 <= 2 * nch * (m - s)


# --- what `ledl codec` prints ------------------------------------------------------
ENCODINGS = ("arice", "rice")  # `ledl codec --encoding`; arice is the firmware's default


def measure(samples, block_frames=10, encoding="arice"):
    """Figures for `samples` (frames, nch) int16 recorded as one flight stretch with
    `encoding` ("arice": encoding 3, "rice": encoding 2): pages as the firmware fills
    them, and the bits per sample with every overhead (page headers, first frames, block
    headers, padding, unused page tails; the last page is counted as far as it is
    filled). Checks that decoding gives the samples back."""
    from . import arice

    x = np.asarray(samples)
    nch = x.shape[1]
    if encoding == "arice":
        pages = arice.encode_pages(x, block_frames)
        sizes = [len(arice.page_bits(p)[0]) if p.encoding == arice.ENC_ARICE
                 else len(p.payload) for p in pages]
        compressed = arice.ENC_ARICE
        got = [arice.decode_payload(*arice.page_bits(p), p.n_frames, nch)
               if p.encoding == compressed else _plain(p, nch) for p in pages]
    elif encoding == "rice":
        pages = encode_pages(x, block_frames)
        sizes = [len(p.payload) for p in pages]
        compressed = ENC_RICE
        got = [_decode(p, nch) for p in pages]
    else:
        raise FormatError(f"unknown encoding {encoding!r}: {' or '.join(ENCODINGS)}")
    got = np.concatenate(got) if got else x[:0]
    if not np.array_equal(got, x):
        raise FormatError("codec round trip failed")
    # the last page as far as it is filled (an arice stream may run into its event slots)
    last = min(f.PAGE_SIZE, f.HEADER_SIZE + sizes[-1]) if pages else 0
    total = f.PAGE_SIZE * max(len(pages) - 1, 0) + last
    n = x.size
    return dict(encoding=encoding, samples=n, pages=len(pages),
                compressed_pages=sum(p.encoding == compressed for p in pages),
                payload_bits=8 * sum(sizes) / n if n else 0.0,
                bits_per_sample=8 * total / n if n else 0.0)


def _plain(page, nch):
    return np.frombuffer(bytes(page.payload), "<i2").reshape(page.n_frames, nch)


def _decode(page, nch):
    if page.encoding == ENC_RICE:
        return decode_payload(page.payload, page.n_frames, nch)
    return _plain(page, nch)


def measure_file(path, block_frames=10, encoding="arice"):
    """`measure` of a .npy file holding int16 channels x samples."""
    try:
        x = np.load(path, allow_pickle=False)
    except (OSError, ValueError, EOFError) as exc:
        raise FormatError(f"{path}: not a .npy array ({exc})") from None
    if x.dtype != np.int16:
        raise FormatError(f"{path}: expected int16 samples, got {x.dtype}")
    if x.ndim != 2 or not 0 < x.shape[0] <= 255:
        raise FormatError(f"{path}: expected an array of channels x samples (1-255 "
                          f"channels), got shape {x.shape}")
    return measure(x.T, block_frames, encoding)


def report(m):
    """The lines `ledl codec` prints; the last is the bits per sample, all overheads."""
    return [f"{m['samples']} samples in {m['pages']} pages ({m['compressed_pages']} "
            f"compressed, encoding {m['encoding']})",
            f"payload only: {m['payload_bits']:.3f} bits/sample",
            f"{m['bits_per_sample']:.3f} bits/sample with every overhead (page headers, "
            "first frames, block headers, padding, unused page space)"]
