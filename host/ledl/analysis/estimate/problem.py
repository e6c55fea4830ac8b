"""Manoeuvres + the lateral model -> an output-error problem, and its solution.

Shared across manoeuvres: the aerodynamic parameters (derivatives, C.0, tau). Per
manoeuvre: the initial state (beta, p, r, phi; the lag starts at the recorded rudder)
and the output biases. Estimated parameters whose corrected bound exceeds their typical
size are reported as not identified and the fit is repeated with them held at prior.
"""
from dataclasses import dataclass, field

import numpy as np

from . import EstimateError
from . import model as m
from . import oe

INITIAL = ("beta0", "p0", "r0", "phi0")
MIN_SAMPLES = 40
CORRELATION_WINDOW_S = 1.0   # at least this many seconds of residual lags in the correction


@dataclass
class Segment:
    label: str
    time: np.ndarray              # s
    u: np.ndarray                 # (n, 2) rudder, aileron, rad
    z: np.ndarray                 # (n, ny) measured outputs, model units
    cond: m.Condition
    lags: np.ndarray              # (ny,) output filter time constants to apply, s


@dataclass
class Estimate:
    kind: str
    outputs: list
    segments: list
    values: dict                  # every AERO name and bias: value used (estimate/prior)
    free: list                    # names estimated (shared and per-manoeuvre biases)
    unidentified: list            # names asked for but not identified (held at prior)
    priors: dict
    fit: oe.Fit
    per_segment: list             # [{name: (estimate, corrected bound, plain bound)}]
    shared: dict                  # name -> (estimate, corrected bound, plain bound)
    model_outputs: list           # [(n, ny)] fitted model outputs per segment
    output_filter: str
    aircraft: m.Aircraft = None
    notes: list = field(default_factory=list)


def segments(flight, wins, aircraft, outputs=None, output_filter="auto"):
    """Cut the flight into Segments; outputs default to every model output recorded."""
    sig = flight.signals
    outs = [o for o in (outputs or m.OUTPUTS) if o in sig]
    missing = [o for o in (outputs or ()) if o not in sig]
    if missing:
        raise EstimateError(f"{flight.path}: no channel for output(s) {', '.join(missing)}")
    if not outs:
        raise EstimateError(f"{flight.path}: none of the outputs {', '.join(m.OUTPUTS)} "
                            "is recorded in engineering units")
    t = flight.time
    out = []
    for label, a, b in wins:
        sel = np.flatnonzero((t >= a - 1e-9) & (t <= b + 1e-9))
        if sel.size < MIN_SAMPLES:
            raise EstimateError(f"{label} ({a:.2f}-{b:.2f} s): {sel.size} samples, "
                                f"need at least {MIN_SAMPLES}")
        u = np.column_stack([sig["rudder"][sel],
                             sig["aileron"][sel] if "aileron" in sig else np.zeros(sel.size)])
        z = np.column_stack([sig[o][sel] for o in outs])
        if not (np.isfinite(u).all() and np.isfinite(z).all()):
            raise EstimateError(f"{label} ({a:.2f}-{b:.2f} s) has missing samples "
                                "(a gap): pick another window")
        V = np.mean(sig["airspeed"][sel]) if "airspeed" in sig else None
        a0 = np.mean(sig["alpha"][sel]) if "alpha" in sig else None
        cond = m.condition(aircraft, V, a0)
        lags = np.array([_lag(flight, o, output_filter) for o in outs])
        out.append(Segment(label, t[sel], u / m.R, z, cond, lags))
    return out, outs


def _lag(flight, output, mode):
    """The recording filter still to be applied to a model output.

    The model is driven by the recorded rudder, which went through the logger's filter
    like every response; for a linear model the filter commutes, so only the part of an
    output's filter that the input did not have is applied ("auto"). "on" applies the
    output's full recorded filter, "off" none.
    """
    d_out = flight.filters.get(output, 0.0)
    if mode == "off":
        return 0.0
    if mode == "on":
        return d_out
    return max(d_out - flight.filters.get("rudder", 0.0), 0.0)


class Layout:
    """The parameter vector: shared free aero names, then per segment initial states
    and free biases."""

    def __init__(self, kind, outputs, nseg, free, values, z0):
        self.kind, self.outputs, self.nseg = kind, outputs, nseg
        self.shared = [n for n in m.AERO if n in free and (n != "tau" or kind == "lag")]
        self.biases = [o for o in outputs if f"bias_{o}" in free]
        self.names, start, scale, self.slots = [], [], [], []
        for n in self.shared:
            self.names.append(n)
            # a lag is started off its bound of 0, where its sensitivity is one-sided
            start.append(max(values[n], 0.05) if n in ("tau", "tail_lag") else values[n])
            scale.append(m.AERO[n][1])
        for i in range(nseg):
            for j, n in enumerate(INITIAL):
                self.names.append(f"{n}[{i}]")
                start.append(z0[i][j])
                scale.append(m.INITIAL_TYPICAL)
            for o in self.biases:
                self.names.append(f"bias_{o}[{i}]")
                start.append(values[f"bias_{o}"])
                scale.append(m.BIAS_TYPICAL[o])
        self.start, self.scale = np.array(start, float), np.array(scale, float)
        self.n_shared = len(self.shared)
        self.per = len(INITIAL) + len(self.biases)

    def unpack(self, theta, values):
        th = dict(values)
        th.update(zip(self.shared, theta[:self.n_shared]))
        segs = []
        for i in range(self.nseg):
            k = self.n_shared + i * self.per
            x0 = theta[k:k + len(INITIAL)]
            bias = dict(zip(self.biases, theta[k + len(INITIAL):k + self.per]))
            segs.append((x0, bias))
        return th, segs

    def segment_columns(self, i):
        k = self.n_shared + i * self.per
        return range(k, k + self.per)


def _bias_vector(outputs, bias, values):
    out = np.zeros(len(outputs))
    for j, o in enumerate(outputs):
        b = bias.get(o, values.get(f"bias_{o}", 0.0))
        out[j] = b * (m.G0 if o == "ay" else 1.0)
    return out


def _simulate(kind, th, ac, seg, outputs, x0, bias_vec):
    ss = m.matrices(kind, th, ac, seg.cond, outputs)
    xs = np.zeros(ss.A.shape[0])
    xs[:4] = x0
    if kind == "lag":
        xs[4] = seg.u[0, 0]
    y0 = ss.C @ xs + ss.D @ seg.u[0] + ss.k
    lags = seg.lags.copy()
    if "tail_side" in outputs and th.get("tail_lag", 0.0) > 0:
        lags[outputs.index("tail_side")] += th["tail_lag"]
    filtered = m.with_output_filter(ss, lags)
    x_full = np.concatenate([xs, y0[lags > 0]])
    dm = m.discretize(filtered, float(np.median(np.diff(seg.time))))
    return m.simulate(dm, x_full, seg.u) + bias_vec


def build(kind, segs, outputs, ac, free, values):
    """The oe.Problem and its Layout."""
    z0 = [np.array([seg.z[0, outputs.index("beta")] / m.R if "beta" in outputs else 0.0,
                    seg.z[0, outputs.index("p")] / m.R if "p" in outputs else 0.0,
                    seg.z[0, outputs.index("r")] / m.R if "r" in outputs else 0.0, 0.0])
          for seg in segs]
    lay = Layout(kind, outputs, len(segs), free, values, z0)

    def outputs_of(theta):
        th, per = lay.unpack(theta, values)
        return [_simulate(kind, th, ac, seg, outputs, x0, _bias_vector(outputs, b, values))
                for seg, (x0, b) in zip(segs, per)]

    def residuals(theta):
        return [seg.z - y for seg, y in zip(segs, outputs_of(theta))]

    def sensitivities(theta):
        n_p = len(theta)
        sens = [np.zeros(seg.z.shape + (n_p,)) for seg in segs]
        for j in range(lay.n_shared):               # central differences, all segments
            h = 1e-3 * lay.scale[j]
            tp, tm = theta.copy(), theta.copy()
            tp[j] += h
            tm[j] -= h
            for s, yp, ym in zip(sens, outputs_of(tp), outputs_of(tm)):
                s[..., j] = -(yp - ym) / (2 * h)
        th, per = lay.unpack(theta, values)
        for i, (seg, (x0, b)) in enumerate(zip(segs, per)):
            bias_vec = _bias_vector(outputs, b, values)
            y = _simulate(kind, th, ac, seg, outputs, x0, bias_vec)
            cols = list(lay.segment_columns(i))
            for c, j in enumerate(cols[:len(INITIAL)]):   # linear in x0: one step exact
                x1 = np.array(x0, float)
                x1[c] += lay.scale[j]
                y1 = _simulate(kind, th, ac, seg, outputs, x1, bias_vec)
                sens[i][..., j] = -(y1 - y) / lay.scale[j]
            for o, j in zip(lay.biases, cols[len(INITIAL):]):
                sens[i][:, outputs.index(o), j] = -(m.G0 if o == "ay" else 1.0)
        return sens

    lower = np.full(len(lay.start), -np.inf)
    upper = np.full(len(lay.start), np.inf)
    if "tau" in lay.shared:
        j = lay.shared.index("tau")
        lower[j], upper[j] = 0.005, 3.0
    if "tail_lag" in lay.shared:
        j = lay.shared.index("tail_lag")
        lower[j], upper[j] = 0.0, 3.0
    prob = oe.Problem(lay.names, lay.start, lay.scale, residuals, sensitivities,
                      list(outputs), lower, upper)
    return prob, lay, outputs_of


def estimate(segs, outputs, kind, ac, free=None, priors=None, output_filter="auto"):
    """Fit; parameters not identified are held at their prior and the fit repeated."""
    if kind not in m.MODELS:
        raise EstimateError(f"unknown model {kind!r} (lag or rigid)")
    values = {n: v[0] for n, v in m.AERO.items()}
    values["vane_x"] = ac.vane_x
    values.update({f"bias_{o}": 0.0 for o in m.OUTPUTS})
    unknown = [n for n in (priors or {}) if n not in values]
    if unknown:
        raise EstimateError(f"unknown parameter(s): {', '.join(unknown)}")
    values.update(priors or {})
    free = set(m.FREE[kind] if free is None else free)
    bad = [n for n in free if n not in values]
    if bad:
        raise EstimateError(f"unknown parameter(s): {', '.join(sorted(bad))}")
    if kind == "rigid":
        free.discard("tau")
        values["tau"] = 0.0
    free = {n for n in free if not n.startswith("bias_") or n[5:] in outputs}
    unidentified, notes = [], []
    for _ in range(len(free) + 1):
        prob, lay, outputs_of = build(kind, segs, outputs, ac, free, values)
        dt = float(np.median(np.diff(segs[0].time)))
        fit = oe.fit(prob, min_lag=int(round(CORRELATION_WINDOW_S / dt)))
        # worst first, one at a time: parameters that only their ratios identify
        # (Cl_beta, Cl_r, Cl_p from a doublet) must not all be dropped together
        newly = [n.split("[")[0] for n in fit.unidentified if n.split("[")[0] in free][:1]
        if not newly:
            break
        unidentified += newly
        free -= set(newly)
        notes.append(f"not identified by these manoeuvres (corrected bound larger than "
                     f"the parameter's typical size), held at prior: {', '.join(newly)}")
    th, per = lay.unpack(fit.theta, values)
    used = {n: th[n] for n in m.AERO}
    used.update({f"bias_{o}": values[f"bias_{o}"] for o in m.OUTPUTS})
    shared, per_segment = {}, [{} for _ in segs]
    for j, name in enumerate(fit.names):
        entry = (float(fit.theta[j]), float(fit.cr_corrected[j]), float(fit.cr[j]))
        if "[" in name:
            base, i = name[:-1].split("[")
            per_segment[int(i)][base] = entry
        else:
            shared[name] = entry
    if not fit.converged:
        notes.append(f"did not converge: {fit.reason}")
    return Estimate(kind=kind, outputs=list(outputs), segments=segs, values=used,
                    free=sorted(free), unidentified=unidentified, priors=values, fit=fit,
                    per_segment=per_segment, shared=shared,
                    model_outputs=outputs_of(fit.theta), output_filter=output_filter,
                    aircraft=ac, notes=notes)
