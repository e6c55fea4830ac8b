"""The spectral-fit pass of `ledl modes` (mlfit.py on one channel group): started from
the SSI passes' clusters, kept or not, it fits all of them at once to the group's
spectral matrix with background poles for the load's colour, drops the poles the fit
does not need, and gives each pole left its Cramer-Rao bounds (mlfit.fit) and its
share of the spectra; rejection() says which are modes.

Its modes are oma.IdentifiedMode, so evidence.py's rules decide which are reported and
evidence.distinct joins them with SSI's (modes._modes_of_group).
"""
from dataclasses import replace
from typing import NamedTuple

import numpy as np

from . import evidence, mlfit
from .oma import IdentifiedMode

BACKGROUND = (((0.08, 0.45), (0.35, 0.95), 0.3, 0.6),   # below the band: the high-pass
              ((4.5, 9.5), (0.3, 0.95), 6.0, 0.5))      # above: the recording filter
#             (frequency limits Hz, damping limits, start Hz, start damping)
FIT_BAND_HZ = (0.3, 6.0)   # fitted bins: the band and some of the background either side
FREQ_FREEDOM = 0.12        # a candidate's frequency may move this much from its start
DAMPING_LIMITS = (0.005, 0.45)
CANDIDATE_GAP = 0.04       # candidates closer than this (relative) are one start
PINNED = 0.95              # a pole this near its frequency limit (share of the freedom)
MAX_CANDIDATES = 8         # per group, the best-supported first


class PassResult(NamedTuple):
    modes: list            # IdentifiedMode
    starts: list           # (freq, damping) of the SSI cluster each mode started from
    fit: mlfit.Fit         # the whole record's fit (candidates left, then background)


def candidates(ssi_results, lines, s):
    """(freq, damping) starts: every cluster of the SSI passes in the band, not a
    pedalling line, the kept ones and then the best-supported first, one per
    CANDIDATE_GAP."""
    pool = []
    for res in ssi_results:
        if res is None:
            continue
        pool += [(0, m) for m in res.modes] + [(1, m) for m in res.rejected]
    pool.sort(key=lambda km: (km[0], -km[1].support))
    out = []
    for _, m in pool:
        f = m.freq_hz
        if not (s.band_hz[0] <= f <= s.band_hz[1]) or not (0 < m.damping <= s.max_damping):
            continue
        if any(abs(f - h.freq_hz) <= s.harmonic_band_hz for h in lines):
            continue
        if any(abs(f / g - 1) <= CANDIDATE_GAP for g, _ in out):
            continue
        out.append((f, m.damping))
        if len(out) >= MAX_CANDIDATES:
            break
    return sorted(out)


def _limits(origins):
    fl = [(f * (1 - FREQ_FREEDOM), f * (1 + FREQ_FREEDOM)) for f, _ in origins]
    zl = [DAMPING_LIMITS] * len(origins)
    return fl + [b[0] for b in BACKGROUND], zl + [b[1] for b in BACKGROUND]


def _fit(sp, data, starts, origins, weighted=None):
    """The fit of these starts (and the background), then again with the first fit's
    model weights (mlfit.model_weights); with `weighted`, one fit with those."""
    fl, zl = _limits(origins)
    f0 = [f for f, _ in starts] + [b[2] for b in BACKGROUND]
    z0 = [z for _, z in starts] + [b[3] for b in BACKGROUND]
    if weighted is None:
        first = mlfit.fit(sp, data, f0, z0, fl, zl)
        weighted = mlfit.model_weights(sp, data, first.model)
        f0, z0 = first.freq_hz, first.damping
    return mlfit.fit(sp, weighted, f0, z0, fl, zl), weighted


def identify(Y, rate_hz, ssi_results, lines, s):
    """The PassResult of the group's columns Y (n, l), zero-mean, unit variance. BLAS
    on one thread (the matrices are narrow: threads only cost, as in oma.identify)."""
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1):
        return _identify(Y, rate_hz, ssi_results, lines, s)


def _identify(Y, rate_hz, ssi_results, lines, s):
    starts = candidates(ssi_results, lines, s)
    if not starts:
        return PassResult([], [], None)
    sp = mlfit.segment_spectra(Y, rate_hz, s.ml_segment_s)
    excluded = [(h.freq_hz - s.harmonic_band_hz, h.freq_hz + s.harmonic_band_hz)
                for h in lines]
    data = mlfit.fit_data(sp, FIT_BAND_HZ, excluded)
    origins = list(starts)
    res, weighted = _fit(sp, data, starts, origins)
    nm = len(starts)
    # poles the fit does not need: at a damping limit, or merged into a neighbour
    keep = [k for k in range(nm) if DAMPING_LIMITS[0] * 1.05 < res.damping[k] <
            s.max_damping and not any(abs(res.freq_hz[k] / res.freq_hz[j] - 1) <
                                      CANDIDATE_GAP / 2 for j in range(k))]
    if len(keep) < nm:
        starts = [(res.freq_hz[k], res.damping[k]) for k in keep]
        origins = [origins[k] for k in keep]
        if not starts:
            return PassResult([], [], res)
        res, _ = _fit(sp, data, starts, origins, weighted)
        nm = len(starts)
    modes = []
    for k in range(nm):
        f, z = float(res.freq_hz[k]), float(res.damping[k])
        # one fit of the whole record: its support is 1 and it reproduces itself; what
        # decides is rejection() below (evidence.rejection passes it on these)
        modes.append(IdentifiedMode(f, z, float(res.freq_bound[k]), float(res.damping_bound[k]),
                                    _shape(res.linear, k, Y.shape[1]), (), 1.0,
                                    float(res.share[k]), (f, z)))
    return PassResult(modes, origins, res)


def _shape(linear, k, nch):
    """Pole k's shape: the leading left singular vector of its residue C - i D (rows:
    the channels the correlation is of; a mode's residue is its shape times a row)."""
    per = nch * nch
    C = linear[2 * k * per:(2 * k + 1) * per].reshape(nch, nch)
    D = linear[(2 * k + 1) * per:(2 * k + 2) * per].reshape(nch, nch)
    u = np.linalg.svd(C - 1j * D)[0][:, 0]
    return u / np.linalg.norm(u)


def reported(result, s):
    """The fit's modes that rejection() passes, each with bounds that hold what the two
    estimators disagree by: the fit's Cramer-Rao bounds (the model's noise only) combined
    with its distance from the SSI cluster it started at (the Cramer-Rao bounds alone held
    a third of the simulator's modes within 2 of them: the model's misfit -- coloured loads,
    modes no candidate started -- biases a heavily damped mode's frequency 5-10 %)."""
    out = []
    for m, (f0, z0) in zip(result.modes, result.starts):
        m = replace(m, freq_bound=float(np.hypot(m.freq_bound, m.freq_hz - f0)),
                    damping_bound=float(np.hypot(m.damping_bound, m.damping - z0)))
        if abs(m.freq_hz / f0 - 1) >= PINNED * FREQ_FREEDOM:
            continue                      # at its frequency limit: not an estimate
        if not rejection(m, s):
            out.append(m)
    return out


def rejection(m, s):
    """Why a pole of the fit is not reported as a mode; "" when it is: it must carry
    s.ml_min_share of the group's spectra (the fit's poles for noise bumps and the
    load's colour carry 0.1-6 %) with a damping bound under s.ml_max_damping_cv of its
    damping, and pass evidence.py's rules."""
    if not m.share >= s.ml_min_share:
        return f"carries {m.share:.1%} of the spectra"
    if not m.damping_bound <= s.ml_max_damping_cv * m.damping:
        return "damping not determined by the fit"
    return evidence.rejection(m)
