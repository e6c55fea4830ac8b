"""Operational modal analysis on arrays: SSI-COV over every model order, the
stabilisation diagram, its clusters, and a bootstrap over blocks of the record that gives
each mode its uncertainty and says whether it is real.

A mode the data hold comes back in most resamples of the record's blocks, at the same
frequency and shape; a pole the noise made does not (it moves or vanishes). So each
cluster is re-identified in `bootstrap` resamples of the blocks' correlations (at the
orders it was stable at); its support is the share of resamples that find it, and its
bounds are the spread of their frequencies and dampings combined with the spread over
model orders. Modes supported by fewer than MIN_SUPPORT of the resamples are dropped.
"""
from dataclasses import dataclass

import numpy as np

from . import ssi
from .settings import MODAL
from .stabilisation import clusters, diagram

MIN_SUPPORT = 0.9       # a mode found in fewer resamples than this is not reported
MATCH_FREQ = 0.05       # a resample's pole is the mode's within 5 % ...
MATCH_MAC = 0.8         # ... and this shape agreement
ORDERS_PER_CHECK = 3    # orders the bootstrap re-identifies a mode at
CHECK_STEP = 8          # ... preferably multiples of this
MIN_SHARE = 0.01        # of the correlations a mode must carry (measured: the synthetic
#                         modes 0.04-0.5, the simulator's 0.01-0.8, noise poles 0.003)
MAX_DAMPING_CV = 0.75   # a damping bound above 75 % of the damping: not a mode (measured:
#                         the simulator's modes came with 30-70 %, noise poles 80-100 %)


@dataclass(frozen=True)
class IdentifiedMode:
    freq_hz: float
    damping: float
    freq_bound: float             # 1 sigma
    damping_bound: float
    shape: np.ndarray             # complex, per channel, unit norm
    orders: tuple                 # where it was stable
    support: float                # share of the bootstrap resamples that found it
    share: float                  # of the output correlations it carries (median)


@dataclass(frozen=True)
class OmaResult:
    points: list                  # stabilisation.DiagramPole: every in-band pole
    modes: list                   # IdentifiedMode, lowest frequency first
    rejected: list                # clusters the bootstrap did not support


def _check_orders(cluster):
    """Up to ORDERS_PER_CHECK of the cluster's orders, spread over them, taken from the
    multiples of CHECK_STEP where it has enough (the clusters then share their orders
    and a resample's poles are computed at a few orders, not at every cluster's own)."""
    orders = [o for o in cluster.orders if o % CHECK_STEP == 0]
    if len(orders) < ORDERS_PER_CHECK:
        orders = cluster.orders
    pick = np.linspace(0, len(orders) - 1, min(ORDERS_PER_CHECK, len(orders)))
    return sorted({orders[int(round(k))] for k in pick})


def _match(P, freq, shape):
    """(freq, damping) of the pole of P that is this mode, or None."""
    if not len(P.freq_hz):
        return None
    near = np.abs(P.freq_hz - freq) <= MATCH_FREQ * freq
    if not near.any():
        return None
    m = ssi.mac(shape, P.shapes[near])[0]
    k = int(np.argmax(m))
    if m[k] < MATCH_MAC:
        return None
    return P.freq_hz[near][k], P.damping[near][k]


def identify(Y, rate_hz, block, s=MODAL, seed=0):
    """Modes of the outputs Y (n, channels): zero-mean, comparably scaled. block: the
    bootstrap's block length in samples. BLAS on one thread: the matrices are a few
    hundred wide, and threaded OpenBLAS on a loaded two-core machine made each SVD
    ~30x slower (measured, as the estimator's oe.py)."""
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1):
        return _identify(Y, rate_hz, block, s, seed)


def _identify(Y, rate_hz, block, s, seed):
    i = s.block_rows
    Rb = ssi.block_correlations(Y, 2 * i, block)
    R = Rb.mean(axis=0)
    basis = ssi.decompose(R, i, max(s.orders))
    all_poles = [ssi.poles(basis, n, rate_hz) for n in s.orders if n <= basis.max_order]
    points = diagram(all_poles, s)
    found = clusters(points, s)
    rng = np.random.default_rng(seed)
    checks = [_check_orders(c) for c in found]
    needed = sorted({n for orders in checks for n in orders}) or [min(s.orders)]
    draws = {k: [] for k in range(len(found))}
    nb = len(Rb)
    for _ in range(s.bootstrap if nb > 1 else 0):
        Rs = Rb[rng.integers(0, nb, nb)].mean(axis=0)
        bs = ssi.decompose(Rs, i, max(needed))
        P = {n: ssi.poles(bs, n, rate_hz, shares=False) for n in needed}
        for k, c in enumerate(found):
            hits = [h for h in (_match(P[n], c.freq_hz, c.shape) for n in checks[k]) if h]
            if hits:
                draws[k].append(np.median(np.array(hits), axis=0))
    modes, rejected = [], []
    for k, c in enumerate(found):
        got = np.array(draws[k]) if draws[k] else np.zeros((0, 2))
        support = len(got) / s.bootstrap if nb > 1 else 1.0
        fb = np.std(got[:, 0]) if len(got) > 1 else np.nan
        zb = np.std(got[:, 1]) if len(got) > 1 else np.nan
        # not found again, or its damping hardly told from zero: the noise's, not a mode
        if support < MIN_SUPPORT or c.share < MIN_SHARE or \
                not np.hypot(zb, c.damping_spread) < MAX_DAMPING_CV * c.damping:
            rejected.append(c)
            continue
        modes.append(IdentifiedMode(
            c.freq_hz, c.damping, float(np.hypot(fb, c.freq_spread)),
            float(np.hypot(zb, c.damping_spread)), c.shape, tuple(c.orders),
            float(support), c.share))
    return OmaResult(points, modes, rejected)
