"""Manoeuvres + an axis's model -> the problem an engine solves, and what it found.

Shared across manoeuvres: the aerodynamic parameters (derivatives, C.0, lags). Per
manoeuvre: the initial state and the output biases. `estimate` (estimator.py) drives the
engines; this module holds what both engines share: the segments, the parameter layout,
one manoeuvre's model at a parameter vector, and the output-error problem.
"""
from dataclasses import dataclass, field
import math

import numpy as np

from . import EstimateError
from . import model as m
from . import oe
from .model import R

MIN_SAMPLES = 40
# the controls' timing against the responses is known only to within half the logger's
# ADC tick (5 ms: 200 Hz, 10 samples a frame at 20 Hz; where within its tick a deflection
# acts is not recorded, and the flight model holds each control over its tick): uniform
# over +-2.5 ms, a standard deviation of 2.5 / sqrt(3) ms. What it moves goes into the
# corrected output-error bounds (oe.considered); it matters where they are a few ms
# (tau_a from still-air aileron doublets: 1 ms, the estimate 3 ms late)
CONTROL_TIMING_S = 0.0025 / math.sqrt(3)


@dataclass
class Segment:
    label: str
    time: np.ndarray              # s
    u: np.ndarray                 # (n, n_inputs) control deflections, rad
    z: np.ndarray                 # (n, ny) measured outputs, model units
    cond: m.Condition
    lags: np.ndarray              # (ny,) output filter time constants to apply, s
    record_filter: float = 0.0    # the recording filter's time constant on the inputs, s

    @property
    def dt(self):
        return float(np.median(np.diff(self.time)))


@dataclass
class Estimate:
    axis: str                     # "lateral" or "longitudinal"
    kind: str                     # "lag" or "rigid"
    outputs: list
    segments: list
    values: dict                  # every AERO name and bias: value used (estimate/prior)
    free: list                    # names estimated (shared and per-manoeuvre biases)
    unidentified: list            # names asked for but not identified (held at prior)
    priors: dict
    fit: oe.Fit                   # the model parameters' fit (either engine)
    per_segment: list             # [{name: (estimate, corrected bound, plain bound)}]
    shared: dict                  # name -> (estimate, corrected bound, plain bound)
    model_outputs: list           # [(n, ny)] the model's own outputs per segment
    output_filter: str
    aircraft: m.Aircraft = None
    notes: list = field(default_factory=list)
    method: str = "output-error"
    method_reason: str = ""
    noise: dict = field(default_factory=dict)       # filter error: q and Rm estimates
    active_inputs: tuple = ()


def segments(flight, wins, aircraft, axis, outputs=None, output_filter="auto",
             active_inputs=None):
    """Cut the flight into Segments for an axis; outputs default to the axis's default
    outputs for the inputs the manoeuvres move, those that are recorded."""
    sig = flight.signals
    default = axis.default_outputs(active_inputs if active_inputs is not None
                                   else axis.INPUTS)
    outs = [o for o in (outputs or default) if o in sig and o in axis.OUTPUTS]
    missing = [o for o in (outputs or ()) if o in axis.OUTPUTS and o not in sig]
    if missing:
        raise EstimateError(f"{flight.path}: no channel for output(s) {', '.join(missing)}")
    if not outs:
        raise EstimateError(f"{flight.path}: none of the {axis.NAME} outputs "
                            f"{', '.join(axis.OUTPUTS)} is recorded in engineering units")
    t = flight.time
    out = []
    for label, a, b in wins:
        sel = np.flatnonzero((t >= a - 1e-9) & (t <= b + 1e-9))
        if sel.size < MIN_SAMPLES:
            raise EstimateError(f"{label} ({a:.2f}-{b:.2f} s): {sel.size} samples, "
                                f"need at least {MIN_SAMPLES}")
        u = np.column_stack([sig[c][sel] if c in sig else np.zeros(sel.size)
                             for c in axis.INPUTS])
        z = np.column_stack([sig[o][sel] for o in outs])
        if not (np.isfinite(u).all() and np.isfinite(z).all()):
            raise EstimateError(f"{label} ({a:.2f}-{b:.2f} s) has missing samples "
                                "(a gap): pick another window")
        trim = sel[:_lead_in(u)]          # linearised about the trim before the inputs
        V = np.mean(sig["airspeed"][trim]) if "airspeed" in sig else None
        a0 = np.mean(sig["alpha"][trim]) if "alpha" in sig else None
        if V is not None and not V > 0:
            raise EstimateError(f"{label}: mean airspeed {V:.2f} m/s: not flying")
        cond = m.condition(aircraft, V, a0)
        lags = np.array([_lag(flight, o, output_filter, axis.INPUTS[0]) for o in outs])
        out.append(Segment(label, t[sel], u / R, z, cond, lags,
                           flight.filters.get(axis.INPUTS[0], 0.0)))
    return out, outs


def _lead_in(u, quiet_deg=0.5, least=10):
    """Samples before the controls first move by quiet_deg (at least `least`, or all of
    them for a record that never moves)."""
    moved = np.flatnonzero(np.max(np.abs(u - u[0]), axis=1) > quiet_deg)
    return max(int(moved[0]) if moved.size else len(u), least)


def _lag(flight, output, mode, reference="rudder"):
    """The recording filter still to be applied to a model output.

    The model is driven by the recorded controls, which went through the logger's filter
    like every response; for a linear model the filter commutes, so only the part of an
    output's filter that the input did not have is applied ("auto"). "on" applies the
    output's full recorded filter, "off" none.
    """
    d_out = flight.filters.get(output, 0.0)
    if mode == "off":
        return 0.0
    if mode == "on":
        return d_out
    return max(d_out - flight.filters.get(reference, 0.0), 0.0)


def initial_names(axis):
    return tuple(f"{s}0" for s in axis.STATES)


class Layout:
    """The parameter vector: shared free aero names, then per segment initial states
    and free biases."""

    def __init__(self, axis, kind, outputs, segs, free, values):
        self.axis, self.kind, self.outputs, self.nseg = axis, kind, outputs, len(segs)
        self.initial = initial_names(axis)
        self.shared = [n for n in axis.AERO if n in free]
        self.biases = [o for o in outputs if f"bias_{o}" in free]
        self.names, start, scale = [], [], []
        for n in self.shared:
            self.names.append(n)
            # a lag is started off its bound of 0, where its sensitivity is one-sided
            v = max(values[n], 0.05) if n in axis.LAGS else values[n]
            if n in axis.START_AT_TYPICAL and v == 0:
                v = axis.AERO[n][1]
            start.append(v)
            scale.append(axis.AERO[n][1])
        for i, seg in enumerate(segs):
            x0 = axis.initial_state(seg.z[0], outputs)
            for j, n in enumerate(self.initial):
                self.names.append(f"{n}[{i}]")
                start.append(x0[j])
                scale.append(1.0 / R)      # a degree, a degree per second (or 1 m/s)
            for o in self.biases:
                self.names.append(f"bias_{o}[{i}]")
                start.append(values[f"bias_{o}"] if f"bias_{o}" in values else 0.0)
                scale.append(axis.BIAS_TYPICAL[o])
        self.start, self.scale = np.array(start, float), np.array(scale, float)
        self.n_shared = len(self.shared)
        self.per = len(self.initial) + len(self.biases)

    def unpack(self, theta, values):
        th = dict(values)
        th.update(zip(self.shared, theta[:self.n_shared]))
        segs = []
        for i in range(self.nseg):
            k = self.n_shared + i * self.per
            x0 = theta[k:k + len(self.initial)]
            bias = dict(zip(self.biases, theta[k + len(self.initial):k + self.per]))
            segs.append((x0, bias))
        return th, segs

    def segment_columns(self, i):
        k = self.n_shared + i * self.per
        return range(k, k + self.per)

    def owners(self):
        """Per parameter: -1 shared, i: segment i's own (initial state or bias)."""
        out = np.full(len(self.names), -1)
        for i in range(self.nseg):
            out[list(self.segment_columns(i))] = i
        return out

    def bounds(self):
        lower = np.full(len(self.start), -np.inf)
        upper = np.full(len(self.start), np.inf)
        for j, n in enumerate(self.shared):
            if n in self.axis.BOUNDS:
                lower[j], upper[j] = self.axis.BOUNDS[n]
        return lower, upper


def bias_vector(axis, outputs, bias, values):
    out = np.zeros(len(outputs))
    for j, o in enumerate(outputs):
        b = bias.get(o, values.get(f"bias_{o}", 0.0))
        out[j] = b * axis.BIAS_FACTOR.get(o, 1.0)
    return out


@dataclass
class SegmentModel:
    """One manoeuvre's model at a parameter vector: continuous (without and with its
    output filters), discrete, and the output lags it applies."""
    raw: m.StateSpace
    filtered: m.StateSpace
    dm: m.Discrete
    lags: np.ndarray
    theta: dict = None           # the parameters it was made with
    gusts: bool = False


def segment_model(axis, kind, th, ac, seg, outputs, gusts=False):
    raw = axis.matrices(kind, th, ac, seg.cond, outputs, gusts=gusts)
    lags = seg.lags + axis.output_lags(th, outputs)
    filtered = m.with_output_filter(raw, lags)
    return SegmentModel(raw, filtered, m.discretize(filtered, seg.dt), lags, th, gusts)


def full_state(axis, kind, sm, seg, x0):
    """The initial state of sm's states: the physical ones x0, the control lags at the
    recorded controls, structural modes at rest where the axis says so, output filters
    at their first output, gust states at 0."""
    xs = np.zeros(sm.raw.A.shape[0])
    xs[:len(axis.STATES)] = x0
    for si, ui in axis.input_lags(kind):
        xs[si] = seg.u[0, ui]
    if hasattr(axis, "settle_modes"):
        axis.settle_modes(kind, sm.theta, sm.gusts, sm.raw.A, sm.raw.B, xs, seg.u[0])
    y0 = sm.raw.C @ xs + sm.raw.D @ seg.u[0] + sm.raw.k
    return np.concatenate([xs, y0[sm.lags > 0]])


def simulate(axis, kind, th, ac, seg, outputs, x0, bias_vec):
    sm = segment_model(axis, kind, th, ac, seg, outputs)
    return m.simulate(sm.dm, full_state(axis, kind, sm, seg, x0), seg.u) + bias_vec


def build(axis, kind, segs, outputs, ac, free, values):
    """The output-error oe.Problem, its Layout and the model-outputs function."""
    lay = Layout(axis, kind, outputs, segs, free, values)
    n_init = len(lay.initial)
    last = {}                # the latest evaluation: least_squares asks f, then J, at x

    def outputs_of(theta):
        key = theta.tobytes()
        if key not in last:
            th, per = lay.unpack(theta, values)
            last.clear()
            last[key] = [simulate(axis, kind, th, ac, seg, outputs, x0,
                                  bias_vector(axis, outputs, b, values))
                         for seg, (x0, b) in zip(segs, per)]
        return last[key]

    def residuals(theta):
        return [seg.z - y for seg, y in zip(segs, outputs_of(theta))]

    def sensitivities(theta, central=True):
        """Central differences for the shared parameters (forward ones with
        central=False: the iterations need only a direction); the initial states
        and biases enter linearly: exact."""
        n_p = len(theta)
        sens = [np.zeros(seg.z.shape + (n_p,)) for seg in segs]
        base = outputs_of(theta)
        for j in range(lay.n_shared):
            h = 1e-3 * lay.scale[j]
            tp = theta.copy()
            tp[j] += h
            plus = outputs_of(tp)
            if central:
                tm = theta.copy()
                tm[j] -= h
                minus, span = outputs_of(tm), 2 * h
            else:
                minus, span = base, h
            for s, yp, ym in zip(sens, plus, minus):
                s[..., j] = -(yp - ym) / span
        th, per = lay.unpack(theta, values)
        for i, (seg, (x0, b)) in enumerate(zip(segs, per)):
            sm = segment_model(axis, kind, th, ac, seg, outputs)
            xs = full_state(axis, kind, sm, seg, x0)
            cols = list(lay.segment_columns(i))
            for c, j in enumerate(cols[:n_init]):     # linear in x0: its free response
                x1 = np.array(x0, float)
                x1[c] += lay.scale[j]
                dx = full_state(axis, kind, sm, seg, x1) - xs
                free = m.run_states(sm.dm.Ad, dx, np.zeros((len(seg.u) - 1, len(dx))))
                sens[i][..., j] = -(free @ sm.dm.C.T) / lay.scale[j]
            for o, j in zip(lay.biases, cols[n_init:]):
                sens[i][:, outputs.index(o), j] = -axis.BIAS_FACTOR.get(o, 1.0)
        return sens

    def timing(theta):
        """d(residual)/d(delay of every control): the response to -u'."""
        th, per = lay.unpack(theta, values)
        h = CONTROL_TIMING_S
        out = []
        for seg, (x0, b), y in zip(segs, per, outputs_of(theta)):
            late = Segment(seg.label, seg.time, seg.u - h * np.gradient(seg.u, seg.dt, axis=0),
                           seg.z, seg.cond, seg.lags, seg.record_filter)
            y_late = simulate(axis, kind, th, ac, late, outputs, x0,
                              bias_vector(axis, outputs, b, values))
            out.append(-(y_late - y) / h)
        return out

    lower, upper = lay.bounds()
    prob = oe.Problem(lay.names, lay.start, lay.scale, residuals, sensitivities,
                      list(outputs), lower, upper,
                      rough_sensitivities=lambda theta: sensitivities(theta, False),
                      consider=[("control timing", CONTROL_TIMING_S, timing)])
    return prob, lay, outputs_of


def split(fit, nseg):
    """(shared, per_segment) dicts of (estimate, corrected bound, plain bound)."""
    shared, per_segment = {}, [{} for _ in range(nseg)]
    for j, name in enumerate(fit.names):
        entry = (float(fit.theta[j]), float(fit.cr_corrected[j]), float(fit.cr[j]))
        if "[" in name:
            base, i = name[:-1].split("[")
            per_segment[int(i)][base] = entry
        else:
            shared[name] = entry
    return shared, per_segment
