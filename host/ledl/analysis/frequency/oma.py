"""Operational modal analysis on arrays: SSI-COV over every model order, the
stabilisation diagram, its clusters, and a bootstrap over blocks of the record that gives
each mode its uncertainty and says whether it is real.

A mode the data hold comes back in most resamples of the record's blocks, at the same
frequency and shape; a pole the noise made does not (it moves or vanishes). So each
cluster is re-identified in `bootstrap` resamples of the blocks' correlations (at the
orders it was stable at); its support is the share of resamples that find it, and its
bounds are the spread of their frequencies and dampings combined with the spread over
model orders. Which clusters are modes: evidence.py (support, share, damping bound,
the damping reproduced by the resamples).
"""
from dataclasses import dataclass

import numpy as np

from . import evidence, ssi
from .settings import MODAL
from .stabilisation import clusters, diagram

MATCH_FREQ = 0.05       # a resample's pole is the mode's within 5 % ...
MATCH_MAC = 0.8         # ... and this shape agreement; the nearest of those in
MATCH_DAMPING_LOG = np.log(2.0)  # frequency (in units of 5 %) and damping (of a factor 2)
ORDERS_PER_CHECK = 3    # orders the bootstrap re-identifies a mode at
CHECK_STEP = 8          # ... preferably multiples of this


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
    resampled: tuple = (np.nan, np.nan)  # median (freq, damping) over the resamples


@dataclass(frozen=True)
class OmaResult:
    points: list                  # stabilisation.DiagramPole: every in-band pole
    modes: list                   # IdentifiedMode, lowest frequency first
    rejected: list                # IdentifiedMode: clusters evidence.py did not accept


def _check_orders(cluster):
    """Up to ORDERS_PER_CHECK of the cluster's orders, spread over them, taken from the
    multiples of CHECK_STEP where it has enough (the clusters then share their orders
    and a resample's poles are computed at a few orders, not at every cluster's own)."""
    orders = [o for o in cluster.orders if o % CHECK_STEP == 0]
    if len(orders) < ORDERS_PER_CHECK:
        orders = cluster.orders
    pick = np.linspace(0, len(orders) - 1, min(ORDERS_PER_CHECK, len(orders)))
    return sorted({orders[int(round(k))] for k in pick})


def _match(P, freq, damping, shape):
    """(freq, damping) of the pole of P that is this mode, or None: among the poles
    within MATCH_FREQ whose shapes agree, the nearest in frequency and damping together
    (a single channel's shapes all agree: the nearest pole, not the first)."""
    if not len(P.freq_hz):
        return None
    near = np.flatnonzero((np.abs(P.freq_hz - freq) <= MATCH_FREQ * freq) &
                          (ssi.mac(shape, P.shapes)[0] >= MATCH_MAC))
    if not near.size:
        return None
    z = np.maximum(P.damping[near], 1e-4)
    gap = np.abs(P.freq_hz[near] / freq - 1) / MATCH_FREQ + \
        np.abs(np.log(z / max(damping, 1e-4))) / MATCH_DAMPING_LOG
    k = near[int(np.argmin(gap))]
    return P.freq_hz[k], P.damping[k]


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
            hits = [h for h in (_match(P[n], c.freq_hz, c.damping, c.shape)
                                for n in checks[k]) if h]
            if hits:
                draws[k].append(np.median(np.array(hits), axis=0))
    candidates = []
    for k, c in enumerate(found):
        got = np.array(draws[k]) if draws[k] else np.zeros((0, 2))
        support = len(got) / s.bootstrap if nb > 1 else 1.0
        fb = np.std(got[:, 0]) if len(got) > 1 else np.nan
        zb = np.std(got[:, 1]) if len(got) > 1 else np.nan
        # one resample set (nb == 1): the record's own estimate stands for the resamples
        resampled = tuple(np.median(got, axis=0)) if len(got) else \
            ((c.freq_hz, c.damping) if nb == 1 else (np.nan, np.nan))
        candidates.append(IdentifiedMode(
            c.freq_hz, c.damping, float(np.hypot(fb, c.freq_spread)),
            float(np.hypot(zb, c.damping_spread)), c.shape, tuple(c.orders),
            float(support), c.share, resampled))
    modes = evidence.distinct([m for m in candidates if not evidence.rejection(m)])
    kept = {id(m) for m in modes}
    return OmaResult(points, modes, [m for m in candidates if id(m) not in kept])
