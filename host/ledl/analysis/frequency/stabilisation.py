"""The stabilisation diagram and its clusters, on the poles of every model order
(ssi.poles per order): which poles are physical (they stay put as the order grows) and
which are the model's (they wander), grouped into modes.

A pole of order n is *stable* when order n - 2 has one within the settings' frequency,
damping and shape (1 - MAC) tolerances (ModalSettings: 2 %, 20 %, 5 %; looser than
pyOMA2's 1 %, 5 %, 2 %, which left the simulator's modes of 10-25 % damping unstable).
Stable poles within the cluster frequency tolerance whose shapes agree (MAC >=
CLUSTER_MAC) are one mode: its frequency and damping are the cluster's medians, their
spread over the orders a part of the uncertainty.
"""
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .settings import MODAL
from .ssi import mac

CLUSTER_MAC = 0.8       # shapes of one mode at different orders agree at least this well


@dataclass(frozen=True)
class DiagramPole:
    order: int
    freq_hz: float
    damping: float
    shape: np.ndarray
    stable: bool
    share: float = 0.0            # of the correlations (ssi.Poles.share)


@dataclass
class Cluster:
    """Stable poles of one mode; its statistics are computed once, on first use (the
    poles are all in by then)."""
    poles: list                   # DiagramPole, stable ones

    @cached_property
    def freq_hz(self):
        return float(np.median([p.freq_hz for p in self.poles]))

    @cached_property
    def damping(self):
        return float(np.median([p.damping for p in self.poles]))

    @cached_property
    def freq_spread(self):
        return float(np.std([p.freq_hz for p in self.poles]))

    @cached_property
    def damping_spread(self):
        return float(np.std([p.damping for p in self.poles]))

    @cached_property
    def share(self):
        return float(np.median([p.share for p in self.poles]))

    @cached_property
    def orders(self):
        return sorted({p.order for p in self.poles})

    @cached_property
    def shape(self):
        """The shape of the pole nearest the median frequency."""
        p = min(self.poles, key=lambda q: abs(q.freq_hz - self.freq_hz))
        return p.shape


def _in_band(P, s):
    lo, hi = s.band_hz
    ok = (P.freq_hz >= lo) & (P.freq_hz <= hi) & (P.damping > 0) & \
         (P.damping <= s.max_damping)
    return np.flatnonzero(ok)


def diagram(all_poles, s=MODAL):
    """Every in-band pole of every order, marked stable or not (the diagram's dots)."""
    out, prev = [], None
    for P in all_poles:
        idx = _in_band(P, s)
        for k in idx:
            f, z, sh = P.freq_hz[k], P.damping[k], P.shapes[k]
            stable = False
            if prev is not None and len(prev[0]):
                pf, pz, psh = prev
                df = np.abs(pf - f) / f
                dz = np.abs(pz - z) <= np.maximum(s.stable_damping * z, 0.005)
                dm = 1.0 - mac(sh, psh)[0]
                stable = bool(np.any((df <= s.stable_freq) & dz & (dm <= s.stable_mac)))
            out.append(DiagramPole(P.order, float(f), float(z), sh, stable,
                                   float(P.share[k])))
        prev = (P.freq_hz[idx], P.damping[idx], P.shapes[idx])
    return out


def clusters(points, s=MODAL):
    """Stable poles grouped into modes, lowest frequency first; each seen at >=
    min_stable orders."""
    stable = sorted((p for p in points if p.stable), key=lambda p: p.freq_hz)
    groups, seeds = [], []           # seeds: (first pole's frequency, shape, orders)
    for p in stable:
        home = None
        for g, (f, shape, orders) in zip(groups, seeds):
            if abs(p.freq_hz - f) <= s.cluster_freq * f and p.order not in orders and \
                    mac(p.shape, shape)[0, 0] >= CLUSTER_MAC:
                home = g
                orders.add(p.order)
                break
        if home is None:
            groups.append(Cluster([p]))
            seeds.append((p.freq_hz, p.shape, {p.order}))
        else:
            home.poles.append(p)
    groups = _merged(sorted(groups, key=lambda g: g.freq_hz), s)
    found = [g for g in groups if len(g.orders) >= s.min_stable]
    return sorted(found, key=lambda g: g.freq_hz)


def _merged(groups, s):
    """Neighbouring clusters of one mode joined: within the cluster tolerance of each
    other with agreeing shapes (noise splits a damped mode's poles over two seeds).
    At an order both hold, the pole nearer the joint median stays."""
    out = []
    for g in groups:
        if out and abs(g.freq_hz - out[-1].freq_hz) <= s.cluster_freq * out[-1].freq_hz \
                and mac(g.shape, out[-1].shape)[0, 0] >= CLUSTER_MAC:
            both = out[-1].poles + g.poles
            f = float(np.median([p.freq_hz for p in both]))
            keep = {}
            for p in both:
                if p.order not in keep or abs(p.freq_hz - f) < abs(keep[p.order].freq_hz - f):
                    keep[p.order] = p
            out[-1] = Cluster(sorted(keep.values(), key=lambda p: p.order))
        else:
            out.append(g)
    return out
