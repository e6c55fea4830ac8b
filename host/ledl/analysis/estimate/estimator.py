"""Fit an axis's model to manoeuvres: output error, then filter error where the air was
not still; parameters the manoeuvres do not identify are held at prior.

    estimate(segs, outputs, axis, kind, aircraft, ...) -> problem.Estimate

Output error always runs first (it is cheap, and the filter-error fit starts from it).
Its residuals say whether the air was still. Where the controls have not moved yet (the
lead-in before a manoeuvre's inputs) still air leaves residuals close to white (sensor
noise through the recording filter) whatever the model misses of the response, while
gusts leave a slow wander. `residual_colour` measures that (how much more a residual
varies than its sample-to-sample part says) on the vane that sees the gusts (sideslip,
angle of attack); above COLOURED the filter-error method is used (method "auto"), or
either method when asked for.
"""
import numpy as np

from . import EstimateError
from . import fem, filtered, oe
from . import problem as pb
from .model import R

CORRELATION_WINDOW_S = 1.0   # at least this many seconds of residual lags in the correction
# the vane residual's variance over its white part in the lead-in, above which the air
# is taken as turbulent: measured on the flight model's rudder doublets, still air
# 0.9-2.1 and calm dawn air (sigma_w 0.1 m/s) 5-28 (docs/ESTIMATION.md "Choosing")
COLOURED = 3.5
LEAD_MIN_SAMPLES = 20        # fewer quiet samples than this: judge the whole record
QUIET_DEG = 0.5              # controls within this of their first value: not moved yet
# a filter-error bound is wide where turbulence masks a derivative (a roll gust hides
# the sideslip's rolling moment): such a derivative is reported, with its wide bound
# and a warning, up to this many typical sizes (output error: one)
FEM_UNIDENTIFIED = 2.0
METHODS = ("auto", "output-error", "filter-error")
# filter error estimates the axis's FEM_ADDS (the roll gyro's wing bending) where they
# raise ln L by more than this: the likelihood-ratio test for two more parameters at
# 95 % (chi-square(2) / 2 = 3.0). Measured on rudder doublets (docs/ESTIMATION.md): 0-1.2
# in calm dawn air, 5-39 at three times its turbulence
WORTH_ESTIMATING = 3.0
# relaxations of R in the output-error fit that starts the filter-error one (and tests
# the air): the filter's own likelihood takes it from there (docs/ESTIMATION.md, timing)
START_RELAXATIONS = 1


def residual_colour(residuals):
    """Per output: mean square of the residuals over half the mean square of their first
    differences (1 for white residuals, ~1.3 for white noise through the 5 Hz recording
    filter at 20 Hz, large for a slow wander)."""
    e = np.vstack(residuals)
    d = np.vstack([np.diff(r, axis=0) for r in residuals])
    white = 0.5 * np.mean(d ** 2, axis=0)
    return np.mean(e ** 2, axis=0) / np.maximum(white, 1e-300)


def air_colour(axis, segs, residuals, outputs):
    """(colour, where, output): the residual colour of the gust-seeing vane (or the
    median over outputs without one) in the segments' lead-ins, or over the whole
    records when the lead-ins are too short."""
    parts = []
    for seg, r in zip(segs, residuals):
        moved = np.flatnonzero(np.max(np.abs(seg.u - seg.u[0]), axis=1) > QUIET_DEG / R)
        parts.append(r[:moved[0] if moved.size else len(r)])
    where = "the lead-in before the inputs"
    if sum(len(p) for p in parts) < LEAD_MIN_SAMPLES or min(len(p) for p in parts) < 3:
        parts, where = residuals, "the whole record"
    colour = residual_colour([p for p in parts if len(p) >= 3])
    if axis.GUST_OUTPUT in outputs:
        return float(colour[outputs.index(axis.GUST_OUTPUT)]), where, axis.GUST_OUTPUT
    return float(np.median(colour)), where, "median of the outputs"


def starting_values(axis, aircraft, outputs, priors):
    values = axis.priors(aircraft)
    values.update({f"bias_{o}": 0.0 for o in axis.OUTPUTS})
    unknown = [n for n in (priors or {}) if n not in values]
    if unknown:
        raise EstimateError(f"unknown {axis.NAME} parameter(s): {', '.join(unknown)}")
    values.update(priors or {})
    return values


def estimate(segs, outputs, axis, kind, ac, free=None, priors=None, output_filter="auto",
             method="auto", active_inputs=(), outputs_given=False, filter_adds=None):
    """Fit; parameters not identified are held at their prior and the fit repeated.
    outputs_given: the outputs were asked for (filter error then keeps them all);
    filter_adds: what filter error estimates besides `free` (None: the axis's FEM_ADDS
    with the default set, nothing with one asked for)."""
    if kind not in axis.MODELS:
        raise EstimateError(f"unknown model {kind!r} ({' or '.join(axis.MODELS)})")
    if method not in METHODS:
        raise EstimateError(f"unknown method {method!r} ({', '.join(METHODS)})")
    values = starting_values(axis, ac, outputs, priors)
    if filter_adds is None:
        filter_adds = getattr(axis, "FEM_ADDS", ()) if free is None else ()
    free = set(axis.free_set(kind, active_inputs) if free is None else free)
    bad = [n for n in free if n not in values]
    if bad:
        raise EstimateError(f"unknown {axis.NAME} parameter(s): {', '.join(sorted(bad))}")
    if kind == "rigid":
        free -= set(axis.LAGS)
        values.update({n: 0.0 for n in axis.LAGS})
    free = _for_outputs(axis, free, outputs)
    common = dict(axis=axis, kind=kind, outputs=outputs, segs=segs, ac=ac, values=values,
                  output_filter=output_filter, active_inputs=tuple(active_inputs))
    # output error to the end where it is the answer; where filter error follows (asked
    # for, or the air turns out turbulent) it is only that fit's start and the test of
    # the air, and one relaxation of R does for both
    first = _output_error(free=set(free), max_relax=None if method == "output-error"
                          else START_RELAXATIONS, **common)
    level, where, which = air_colour(axis, segs, first.fit.residuals, outputs)
    said = (f"{which} residual variance {level:.1f} times its white part in {where}")
    if method == "output-error" or (method == "auto" and level < COLOURED):
        if method == "auto":                 # the still air's own fit, to the end
            first = _output_error(free=set(free), **common)
        first.method_reason = ("asked for" if method == "output-error" else
                               f"still air: {said} (< {COLOURED})")
        return first
    why = ("asked for" if method == "filter-error" else
           f"turbulence: {said} (>= {COLOURED})")
    keep = [o for o in outputs if outputs_given or o not in axis.FEM_LEAVES_OUT]
    everything, free_all = dict(common), set(free)
    if keep != list(outputs):
        common.update(segs=[_with_outputs(s, outputs, keep) for s in segs], outputs=keep)
        free = _for_outputs(axis, free, keep)
    adds = _for_outputs(axis, set(filter_adds), keep) - free
    try:
        est = _filter_error(free=set(free), start=first, **common)
        if adds:
            est = _with_more(est, adds, free, first, common)
    except (np.linalg.LinAlgError, FloatingPointError) as e:
        first = _output_error(free=free_all, **everything)   # its answer, to the end
        first.method_reason = why + f"; the filter-error fit failed ({e}): output error"
        first.notes.append("filter error failed; these are output-error estimates")
        return first
    est.method_reason = why
    if keep != list(outputs):
        est.notes.append(f"filter error leaves out {', '.join(o for o in outputs if o not in keep)}"
                         " (turbulence excites what the model does not have; --outputs "
                         "keeps it)")
    return est


def _with_more(est, adds, free, first, common):
    """The filter-error fit with `adds` estimated too, where the likelihood-ratio test
    says they are worth it (and they stay identified), else est."""
    more = _filter_error(free=free | adds, start=first, **common)
    gain = est.noise["neg_log_likelihood"] - more.noise["neg_log_likelihood"]
    if gain <= WORTH_ESTIMATING or not adds & set(more.free):
        return est
    more.notes.append(f"estimated {', '.join(sorted(adds & set(more.free)))} as well: ln L "
                      f"{gain:.1f} higher with them (likelihood-ratio test, > "
                      f"{WORTH_ESTIMATING})")
    return more


def _for_outputs(axis, free, outputs):
    """free without the biases and parameters of outputs not fitted."""
    free = {n for n in free if not n.startswith("bias_") or n[5:] in outputs}
    return free - {n for o, names in axis.OUTPUT_PARAMS.items() if o not in outputs
                   for n in names}


def _with_outputs(seg, outputs, keep):
    idx = [outputs.index(o) for o in keep]
    return pb.Segment(seg.label, seg.time, seg.u, seg.z[:, idx], seg.cond, seg.lags[idx],
                      seg.record_filter)


def _output_error(axis, kind, outputs, segs, ac, values, free, output_filter,
                  active_inputs, max_relax=None):
    unidentified, notes = [], []
    min_lag = int(round(CORRELATION_WINDOW_S / segs[0].dt))
    relax = {} if max_relax is None else {"max_relax": max_relax}
    for _ in range(len(free) + 1):
        prob, lay, outputs_of = pb.build(axis, kind, segs, outputs, ac, free, values)
        fit = oe.fit(prob, min_lag=min_lag, **relax)
        newly = _worst(fit.unidentified, free)
        if not newly:
            break
        unidentified += newly
        free -= set(newly)
        notes.append(_held_note(newly))
    if not fit.converged:
        notes.append(f"did not converge: {fit.reason}")
    return _result(axis, kind, outputs, segs, ac, values, free, unidentified, notes, fit,
                   lay, outputs_of(fit.theta), output_filter, active_inputs,
                   "output-error")


def _filter_error(axis, kind, outputs, segs, ac, values, free, output_filter,
                  active_inputs, start):
    """Filter error from the output-error estimate `start` (its shared values, initial
    states and biases); its own identifiability loop, warm-started."""
    segs_w = filtered.unfiltered(segs)
    begin = dict(zip(start.fit.names, start.fit.theta))
    q = rm = None
    unidentified, notes = [], []
    min_lag = int(round(CORRELATION_WINDOW_S / segs[0].dt))
    for _ in range(len(free) + 1):
        prob, lay = filtered.build(axis, kind, segs_w, outputs, ac, free, values,
                                   start=begin, q0=q, rm0=rm)
        ff = fem.fit(prob, min_lag=min_lag)
        nt = len(lay.names)
        ratio = np.maximum(ff.cr[:nt], ff.cr_corrected[:nt]) / lay.scale
        order = np.argsort(-ratio)
        worst = [lay.names[i] for i in order
                 if not np.isfinite(ratio[i]) or ratio[i] > FEM_UNIDENTIFIED]
        newly = _worst(worst, free)
        begin = dict(zip(lay.names, ff.theta[:nt]))
        q, rm = ff.q, ff.rm
        if not newly:
            break
        unidentified += newly
        free -= set(newly)
        notes.append(_held_note(newly))
    fit = _as_fit(ff, nt, prob.outputs)
    if not fit.converged:
        notes.append(f"did not converge: {fit.reason}")
    _, _, outputs_of = pb.build(axis, kind, segs, outputs, ac, free, values)
    est = _result(axis, kind, outputs, segs, ac, values, free, unidentified, notes, fit,
                  lay, outputs_of(fit.theta), output_filter, active_inputs,
                  "filter-error")
    est.noise = {"process": dict(zip(prob.noise_names, map(float, ff.q))),
                 "measurement": dict(zip(outputs, map(float, ff.rm))),
                 "neg_log_likelihood": ff.neg_log_likelihood}
    return est


def _worst(names, free):
    """The worst not-identified parameter still free, alone: parameters that only their
    ratios identify (Cl_beta, Cl_r, Cl_p from a doublet) must not all go together."""
    return [n.split("[")[0] for n in names if n.split("[")[0] in free][:1]


def _held_note(names):
    return ("not identified by these manoeuvres (corrected bound larger than the "
            f"parameter's typical size), held at prior: {', '.join(names)}")


def _as_fit(ff, nt, outputs):
    """The model parameters' part of a filter-error fit, as an oe.Fit."""
    res = ff.residuals
    allr = np.vstack(res)
    d = np.sqrt(np.maximum(np.diag(ff.correlation)[:nt], 1e-300))
    corr = ff.correlation[:nt, :nt] / d[:, None] / d[None, :]
    return oe.Fit(names=list(ff.names[:nt]), theta=ff.theta[:nt], cr=ff.cr[:nt],
                  cr_corrected=ff.cr_corrected[:nt], correlation=corr, R=ff.rm,
                  rms=np.sqrt(np.mean(allr ** 2, axis=0)),
                  cost=float(ff.neg_log_likelihood), relaxations=ff.iterations,
                  evaluations=ff.evaluations, converged=ff.converged, reason=ff.reason,
                  residuals=res)


def _result(axis, kind, outputs, segs, ac, values, free, unidentified, notes, fit, lay,
            model_outputs, output_filter, active_inputs, method):
    th, _ = lay.unpack(fit.theta, values)
    used = {n: th[n] for n in axis.AERO}
    used.update({f"bias_{o}": values[f"bias_{o}"] for o in axis.OUTPUTS})
    shared, per_segment = pb.split(fit, len(segs))
    return pb.Estimate(axis=axis.NAME, kind=kind, outputs=list(outputs), segments=segs,
                       values=used, free=sorted(free), unidentified=unidentified,
                       priors=values, fit=fit, per_segment=per_segment, shared=shared,
                       model_outputs=model_outputs, output_filter=output_filter,
                       aircraft=ac, notes=notes, method=method,
                       active_inputs=active_inputs)
