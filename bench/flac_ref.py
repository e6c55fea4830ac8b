"""A FLAC-style reference coder for bench_codec.py (issue 16): what a plain lossless audio
coder would store, to judge ours against.

Every channel is coded on its own as one stream: its first sample raw (12 bits), then
blocks of 64 samples, each with its own fixed polynomial predictor of order 0-3 and its
own Rice parameter, both chosen exhaustively for the fewest bits; 2 bits of order and
4 bits of parameter per block, parameter 15 meaning "verbatim: 12 bits a sample" (FLAC's
verbatim subframe). The predictor's history runs on across blocks (kinder to the
reference than FLAC, which restarts every block with warm-up samples). There is no
container: no page headers, no commits, no frame headers; `bits_per_sample` counts
everything above.
"""
import numpy as np

BLOCK = 64
ORDER_BITS, PARAM_BITS, RAW_BITS = 2, 4, 12
MAX_K = 14


def _zigzag(e):
    return np.where(e >= 0, 2 * e, -2 * e - 1)


def channel_bits(x, block=BLOCK):
    """Bits the reference takes for one channel `x` (1-d int array)."""
    x = np.asarray(x, np.int64)
    if len(x) == 0:
        return 0
    seq = np.concatenate([np.repeat(x[:1], 3), x[1:]])  # x[-1..-3] = x[0]
    res = np.stack([_zigzag(np.diff(seq, p)[3 - p:]) if p else _zigzag(seq[3:])
                    for p in range(4)])  # (order, samples 1..)
    total = RAW_BITS
    n = res.shape[1]
    ks = np.arange(MAX_K + 1)
    for b0 in range(0, n, block):
        u = res[:, b0:b0 + block]  # (4, m)
        m = u.shape[1]
        cost = m * (ks[None, :] + 1) + (u[:, :, None] >> ks[None, None, :]).sum(axis=1)
        best = min(int(cost.min()), RAW_BITS * m)
        total += ORDER_BITS + PARAM_BITS + best
    return total


def bits_per_sample(samples, block=BLOCK):
    """Bits a sample of `samples` (frames, channels) with every overhead of the reference."""
    x = np.asarray(samples)
    return sum(channel_bits(x[:, c], block) for c in range(x.shape[1])) / x.size


def flac_channel_bits(x, block=BLOCK):
    """Bits of one channel as FLAC's own fixed-predictor subframes store it: per block an
    8-bit subframe header, `order` warm-up samples verbatim, then the residual with a
    2-bit coding method, a 4-bit partition order (one partition) and a 4-bit Rice
    parameter; or a verbatim subframe (8 + 12 bits a sample) when cheaper. FLAC's frame
    headers and CRCs (~64 bits a block, shared by the channels) are not counted."""
    x = np.asarray(x, np.int64)
    total = 0
    ks = np.arange(MAX_K + 1)
    for b0 in range(0, len(x), block):
        seg = x[b0:b0 + block]
        m = len(seg)
        best = 8 + RAW_BITS * m
        for p in range(min(4, m)):
            u = _zigzag(np.diff(seg, p)) if p else _zigzag(seg)
            rice = int((len(u) * (ks + 1) + (u[:, None] >> ks[None, :]).sum(axis=0)).min()) \
                if len(u) else 0
            best = min(best, 8 + RAW_BITS * p + 10 + rice)
        total += best
    return total


def flac_bits_per_sample(samples, block=BLOCK):
    """`flac_channel_bits` over every channel of `samples` (frames, channels), per sample."""
    x = np.asarray(samples)
    return sum(flac_channel_bits(x[:, c], block) for c in range(x.shape[1])) / x.size
