"""Which clusters of a stabilisation diagram are reported as modes: the evidence the
record itself gives (never the aircraft's expected frequencies), per cluster after the
bootstrap (oma.py):

    support       the share of the resamples of the record's blocks that find it again
    share         of the output correlations it carries (a noise pole carries ~0.3 %)
    damping bound the resamples' spread with the spread over orders, against the damping
    reproduced    the resamples' median damping against the whole record's: a mode has
                  one damping in every part of the record, a noise pole whatever it draws

and, within one channel group, two kept clusters closer than SAME_MODE_FREQ, or whose
frequencies agree within their bounds, are one mode: split over two seeds of the
clustering, or found by both SSI passes (Table 4's closest pair, 3 % apart, lies in two
families, so in two groups).

Measured on the simulator's five-minute powered cruise, seeds 0-15
(bench/modes_evidence.py; docs/FREQUENCY.md "Measured"): support, share and the damping
bound alone, at any thresholds, trade recall for false modes about one for one; of the
clusters they pass, the damping's reproduction keeps 51 of the 56 true modes and drops
14 of the 25 that are no mode at all (matched 50, not true 6 with it; 54 and 16
without).
"""
import numpy as np

MIN_SUPPORT = 0.85        # found in fewer resamples than this: not reported (0.9 before
#                           the damping's reproduction was checked: measured, seeds 0-4)
MIN_SHARE = 0.01          # of the correlations (measured: the synthetic modes 0.04-0.5,
#                           the simulator's 0.01-0.8, noise poles 0.003)
MAX_DAMPING_CV = 0.75     # a damping bound above 75 % of the damping: not a mode (the
#                           simulator's modes came with 30-70 %, noise poles 80-100 %)
DAMPING_REPRODUCED = (0.6, 1.6)   # the resamples' median damping within this factor of
#                           the record's (0.5-2 and 0.7-1.4 measured: no better)
SAME_MODE_FREQ = 0.025    # one group's modes this close are one (the clustering's 2 %
#                           tolerance splits a 10-25 % damped mode's poles over two seeds)


def rejection(m):
    """Why an oma.IdentifiedMode is not reported as a mode; "" when it is."""
    if not m.support >= MIN_SUPPORT:
        return f"found in {m.support:.0%} of the resamples"
    if m.share < MIN_SHARE:
        return f"carries {m.share:.1%} of the correlations"
    if not m.damping_bound < MAX_DAMPING_CV * m.damping:
        return "damping hardly told from zero"
    ratio = m.resampled[1] / m.damping if m.damping > 0 else np.nan
    if not DAMPING_REPRODUCED[0] <= ratio <= DAMPING_REPRODUCED[1]:
        return f"damping not reproduced by the resamples ({ratio:.2f} x)"
    return ""


def distinct(modes):
    """One group's kept modes, one per mode: of two closer than SAME_MODE_FREQ, or whose
    frequencies agree within their bounds (the two passes' estimates of one mode), the
    one with the smaller frequency bound stays."""
    out = []
    for m in sorted(modes, key=lambda r: r.freq_hz):
        if out and _same(m, out[-1]):
            if _tighter(m, out[-1]):
                out[-1] = m
            continue
        out.append(m)
    return out


def _same(a, b):
    bounds = sum(x.freq_bound for x in (a, b) if np.isfinite(x.freq_bound))
    return abs(a.freq_hz - b.freq_hz) <= max(SAME_MODE_FREQ * b.freq_hz, bounds)


def _tighter(a, b):
    fa = a.freq_bound if np.isfinite(a.freq_bound) else np.inf
    fb = b.freq_bound if np.isfinite(b.freq_bound) else np.inf
    return fa < fb
