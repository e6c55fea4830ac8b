"""Manoeuvres + an axis's model -> a filter-error problem (fem.Problem).

The model is the output-error one plus the axis's gust states (lateral: the roll gust;
longitudinal: the vertical gust), process noise where the axis says turbulence enters
(`axis.noise`) and on the tail gauge's own lag state (the boom's bending between fin and
gauge, which gusts excite and a first-order lag only approximates).

The recording filter. The logger's single-pole 5 Hz filter is in every channel: a
deterministic model driven by the recorded controls needs no more (the filter commutes),
but the gusts reach the outputs through it too, and a filter that treats the recorded
outputs as the states themselves would read the filter's smoothing as dynamics. So the
inputs and outputs are both passed through the filter's inverse (a two-tap FIR,
x[k] = (y[k] - a y[k-1]) / (1 - a), a = exp(-dt / T) for the channel's filter_delay_s
T): the same linear operation on both sides of a linear model changes nothing
deterministic and leaves the sensors' noise white.
"""
import math

import numpy as np

from . import fem
from . import problem as pb

# process noise on the tail gauge's lag state: (N m)^2/s, a few N m of unmodelled
# bending per second in calm air
GAUGE_NOISE = 10.0


def unfiltered(segs):
    """Copies of the segments with inputs and outputs through the recording filter's
    inverse (its time constant: the segment's record_filter; 0 leaves them)."""
    out = []
    for seg in segs:
        T = seg.record_filter
        u, z = seg.u.copy(), seg.z.copy()
        if T > 0:
            a = math.exp(-seg.dt / T)
            for x in (u, z):
                x[1:] = (x[1:] - a * x[:-1]) / (1.0 - a)
        out.append(pb.Segment(seg.label, seg.time, u, z, seg.cond, seg.lags,
                              seg.record_filter))
    return out


def build(axis, kind, segs, outputs, ac, free, values, start=None, q0=None, rm0=None):
    """(fem.Problem, Layout). start: parameter values to begin from (name -> value);
    q0, rm0: starting noise intensities and measurement variances (None: typical ones,
    and the white-noise level of each output)."""
    lay = pb.Layout(axis, kind, outputs, segs, free, values)
    theta0 = lay.start.copy()
    for j, n in enumerate(lay.names):
        if start and n in start:
            theta0[j] = start[n]
    owner = lay.owners()
    spec = axis.noise(kind, True, ac, segs[0].cond)
    gauge = "tail_side" in outputs and "tail_lag" in lay.shared
    names = [s[0] for s in spec] + (["tail_gauge"] if gauge else [])
    typical = np.array([s[2] for s in spec] + ([GAUGE_NOISE] if gauge else []), float)
    cache = {}

    def systems(theta, which=None):
        which = range(len(segs)) if which is None else which
        th, per = lay.unpack(theta, values)
        key0 = tuple(theta[:lay.n_shared])
        out = []
        for i in which:
            seg = segs[i]
            x0, b = per[i]
            key = (i, key0)
            if key not in cache:
                if len(cache) > 4 * len(segs) + 200:
                    cache.clear()
                cache[key] = pb.segment_model(axis, kind, th, ac, seg, outputs, gusts=True)
            sm = cache[key]
            n = sm.filtered.A.shape[0]
            G = np.zeros((n, len(names)))
            for j, (_, state, _) in enumerate(spec):
                G[state, j] = 1.0
            ts = outputs.index("tail_side") if gauge else None
            if gauge and sm.lags[ts] > 0:   # the gauge's lag state: its output filter
                G[sm.raw.A.shape[0] + int(np.sum(sm.lags[:ts] > 0)), len(spec)] = 1.0
            out.append(fem.System(sm.dm, pb.full_state(axis, kind, sm, seg, x0),
                                  pb.bias_vector(axis, outputs, b, values), G))
        return out

    lower, upper = lay.bounds()
    problem = fem.Problem(
        names=lay.names, theta0=theta0, scale=lay.scale, lower=lower, upper=upper,
        owner=owner, linear=owner >= 0, systems=systems,
        data=[(s.u, s.z) for s in segs], outputs=list(outputs), noise_names=names,
        q0=typical.copy() if q0 is None else np.asarray(q0, float), q_scale=typical,
        rm0=white_level(segs) if rm0 is None else np.asarray(rm0, float),
        dts=[s.dt for s in segs], rm_white=white_level(segs))
    return problem, lay


def white_level(segs):
    """Per output: the variance of its white part, from first differences (half their
    mean square), floored so that no sensor is taken as perfect."""
    d = np.vstack([np.diff(s.z, axis=0) for s in segs])
    v = 0.5 * np.mean(d ** 2, axis=0)
    return np.maximum(v, 1e-12 * max(float(v.max()), 1e-30))
