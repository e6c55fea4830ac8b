"""What an estimate looks like to people and programs: a Table-6-like text, JSON with
plain-language warnings, and an HDF5 group next to the flight's data (fit plots:
plots.py)."""
import json

import numpy as np

from ...store import atomic, guard
from . import AXES

# a bound wider than this share of its estimate is worth a word in the debrief
WIDE_BOUND = 0.3
HIGH_CORRELATION = 0.9


def result_key(axis, kind):
    """The name a result is saved under: the lateral model's name as before issue 22
    ("lag", "rigid"), "longitudinal-lag" etc. for the others."""
    return kind if axis == "lateral" else f"{axis}-{kind}"


def _num(x):
    return None if x is None or not np.isfinite(x) else float(x)


def parameters(est):
    """name -> {estimate, cr_bound, cr_bound_plain, fixed, identified, prior, units}."""
    ax = AXES[est.axis]
    out = {}
    names = list(ax.SEED_NAMES) + [n for n in ax.AERO if n not in ax.SEED_NAMES]
    for n in names:
        if n in ax.LAGS and est.kind == "rigid":
            out[n] = dict(estimate=0.0, cr_bound=None, cr_bound_plain=None, fixed=True,
                          identified=True, prior=0.0, units="s",
                          note="rigid model: no lag")
            continue
        entry = dict(prior=float(est.priors[n]), units=ax.UNITS[n])
        if n in est.shared:
            v, c, p = est.shared[n]
            entry.update(estimate=v, cr_bound=_num(c), cr_bound_plain=_num(p), fixed=False,
                         identified=True)
        elif n in est.unidentified:
            entry.update(estimate=None, cr_bound=None, cr_bound_plain=None, fixed=True,
                         identified=False, note="not identified by these manoeuvres; "
                         "held at its prior for the fit")
        else:
            entry.update(estimate=float(est.values[n]), cr_bound=None, cr_bound_plain=None,
                         fixed=True, identified=True)
        out[n] = entry
    for o in est.outputs:
        n = f"bias_{o}"
        per = [s.get(n) for s in est.per_segment]
        entry = dict(prior=float(est.priors[n]), units=ax.BIAS_UNITS[o])
        if n in est.unidentified:
            entry.update(estimate=None, cr_bound=None, fixed=True, identified=False,
                         note="not identified; held at its prior")
        elif all(p is not None for p in per):
            v = np.array([p[0] for p in per])
            c = np.array([p[1] for p in per])
            entry.update(estimate=float(v.mean()),
                         cr_bound=_num(float(np.sqrt(np.sum(c ** 2))) / len(c)),
                         fixed=False, identified=True)
            if len(per) > 1:
                entry["per_manoeuvre"] = [dict(estimate=float(a), cr_bound=_num(b))
                                          for a, b in zip(v, c)]
        else:
            entry.update(estimate=float(est.values[n]), cr_bound=None, fixed=True,
                         identified=True)
        out[n] = entry
    return out


def residual_stats(est):
    """Per output: rms, cost (1/2 mean square, output units squared), noise variance R
    (filter error: the measurement noise; the residuals are the innovations)."""
    ax = AXES[est.axis]
    res = np.vstack(est.fit.residuals)
    out = {}
    for j, o in enumerate(est.outputs):
        r = res[:, j]
        out[o] = dict(units=ax.OUTPUT_UNITS[o], rms=float(np.sqrt(np.mean(r ** 2))),
                      cost=float(0.5 * np.mean(r ** 2)), mean=float(np.mean(r)),
                      R=float(est.fit.R[j]),
                      lag1_autocorrelation=float(_acf1(est.fit.residuals, j)))
    return out


def _acf1(parts, j):
    num = sum(float(np.dot(p[1:, j] - p[:, j].mean(), p[:-1, j] - p[:, j].mean()))
              for p in parts)
    den = sum(float(np.sum((p[:, j] - p[:, j].mean()) ** 2)) for p in parts)
    return num / den if den > 0 else 0.0


def warnings(params, correlations):
    """Plain-language warnings for a debrief: bounds wide against their estimate, pairs
    the manoeuvres cannot tell apart, parameters the manoeuvres did not identify."""
    out = []
    for n, p in params.items():
        if n.startswith("bias_"):
            continue
        if not p["identified"]:
            out.append(f"{n}: these manoeuvres do not determine it; it was held at its "
                       f"prior {p['prior']:.4g}")
        elif p["cr_bound"] and p["estimate"] and \
                p["cr_bound"] > WIDE_BOUND * abs(p["estimate"]):
            out.append(f"{n}: the bound is {100 * p['cr_bound'] / abs(p['estimate']):.0f} % "
                       "of the estimate; treat the value as a rough one (fly more "
                       "manoeuvres, or larger inputs)")
    for c in correlations:
        if not (c["a"].startswith(("bias_", "beta0", "p0", "r0", "phi0", "u0", "alpha0",
                                   "q0", "theta0"))
                or c["b"].startswith(("bias_",))):
            out.append(f"{c['a']} and {c['b']} move together (correlation {c['r']:+.2f}): "
                       "the manoeuvres tell their combination better than either one")
    return out


def to_dict(est, flight_paths=()):
    ax = AXES[est.axis]
    fit = est.fit
    stats = residual_stats(est)
    params = parameters(est)
    corr = [dict(a=a, b=b, r=r) for a, b, r in fit.high_correlations(HIGH_CORRELATION)]
    out = {
        "axis": est.axis,
        "model": est.kind,
        "method": est.method,             # "output-error" or "filter-error"
        "method_why": est.method_reason,
        "flights": [str(p) for p in flight_paths],
        "manoeuvres": [dict(label=s.label, start=float(s.time[0]), end=float(s.time[-1]),
                            samples=int(len(s.time)), speed=float(s.cond.speed),
                            alpha0_deg=float(np.degrees(s.cond.alpha0)),
                            initial_state={k: dict(estimate=v[0], cr_bound=_num(v[1]))
                                           for k, v in est.per_segment[i].items()})
                       for i, s in enumerate(est.segments)],
        "inputs": list(est.active_inputs),
        "outputs": list(est.outputs),
        "parameters": params,
        "cost": {o: s["cost"] for o, s in stats.items()},
        "residuals": stats,
        "high_correlations": corr,
        "unidentified": list(est.unidentified),
        "warnings": warnings(params, corr),
        "converged": bool(fit.converged),
        "convergence": fit.reason,
        "relaxations": fit.relaxations,
        "evaluations": fit.evaluations,
        "output_filter": est.output_filter,
        "conventions": ax.CONVENTIONS + "; cr_bound is the Cramer-Rao bound corrected "
                       "for coloured residuals (Morelli & Klein 1995), 1 sigma",
        "notes": list(est.notes),
    }
    if est.noise:
        out["process_noise"] = est.noise["process"]
        out["measurement_noise"] = est.noise["measurement"]
    return out


def write_json(data, path):
    """The estimate's JSON, whole or not at all; it may replace an older estimate, never
    another kind of file (store/guard.py)."""
    atomic.write_text(path, json.dumps(data, indent=1) + "\n", force=True,
                      replaces=(guard.ESTIMATE,))


def _fmt(v):
    if v is None:
        return "-"
    return f"{v:.4g}" if abs(v) >= 1e-3 or v == 0 else f"{v:.4e}"


ALWAYS = ("Cy0", "Cl0", "Cn0", "Cl_p", "tau", "Cm0", "tau_e")


def table(results, priors_label="prior"):
    """results: {key: dict from to_dict}. Table 6 layout, one block per axis:
    prior | each model."""
    blocks = []
    for axis in AXES:
        mine = {k: d for k, d in results.items() if d.get("axis", "lateral") == axis}
        if mine:
            blocks.append(_table(mine, priors_label))
    return "\n\n".join(blocks)


def _table(results, priors_label):
    models = list(results)
    first = results[models[-1]]["parameters"]   # the lag model's priors include tau
    some = results[models[0]]
    head = f"{'parameter':<16}{priors_label:>12}" + "".join(
        f"{results[k].get('model', k):>26}" for k in models)
    lines = [f"{some.get('axis', 'lateral')} ({some.get('method', 'output-error')})",
             head, "-" * len(head)]
    for n, p0 in first.items():
        cells = []
        shown = False
        for k in models:
            p = results[k]["parameters"].get(n)
            if p is None:
                cells.append(f"{'':>26}")
                continue
            if not p["identified"]:
                cell = "not identified"
            elif p["fixed"]:
                cell = f"{_fmt(p['estimate'])} (fixed)"
            else:
                cell = f"{_fmt(p['estimate'])} ± {_fmt(p['cr_bound'])}"
                shown = True
            cells.append(f"{cell:>26}")
        if not shown and all(results[k]["parameters"].get(n, {}).get("estimate")
                             == p0["prior"] for k in models) and not n.startswith("bias"):
            if n not in ALWAYS:
                continue              # untouched, like the seed's table leaves them out
        lines.append(f"{n:<16}{_fmt(p0['prior']):>12}" + "".join(cells))
    lines.append("")
    lines.append("± : corrected Cramer-Rao bound (1 sigma). Residual rms per output:")
    for k in models:
        r = results[k]["residuals"]
        lines.append(f"  {k:<6} " + "  ".join(
            f"{o} {s['rms']:.3g} {s['units']}" for o, s in r.items()))
    for k in models:
        why = results[k].get("method_why")
        if why:
            lines.append(f"  {k}: {results[k]['method']}: {why}")
        hc = results[k]["high_correlations"]
        if hc:
            lines.append(f"  {k}: correlations above {HIGH_CORRELATION}: " + ", ".join(
                f"{c['a']}/{c['b']} {c['r']:+.3f}" for c in hc[:8]))
        for note in results[k]["notes"]:
            lines.append(f"  {k}: {note}")
        if not results[k]["converged"]:
            lines.append(f"  {k}: NOT CONVERGED ({results[k]['convergence']})")
    return "\n".join(lines)


def write_hdf5(path, results):
    """Store each result in group estimate/<key> of the flight file (the channels are
    untouched; the JSON text and a table of parameters)."""
    import h5py

    with h5py.File(path, "a") as h5:
        top = h5.require_group("estimate")
        for key, data in results.items():
            if key in top:
                del top[key]
            g = top.create_group(key)
            g.attrs["json"] = json.dumps(data)
            g.attrs["model"] = data.get("model", key)
            g.attrs["axis"] = data.get("axis", "lateral")
            g.attrs["converged"] = int(data["converged"])
            names = list(data["parameters"])
            est = [data["parameters"][n]["estimate"] for n in names]
            crb = [data["parameters"][n]["cr_bound"] for n in names]
            g.create_dataset("parameter", data=np.array(names, dtype=object),
                             dtype=h5py.string_dtype())
            d = g.create_dataset("estimate", data=np.array(
                [np.nan if v is None else v for v in est], float))
            d.attrs["long_name"] = "estimate (NaN: not identified)"
            d = g.create_dataset("cr_bound", data=np.array(
                [np.nan if v is None else v for v in crb], float))
            d.attrs["long_name"] = "corrected Cramer-Rao bound, 1 sigma (NaN: fixed)"
            g.create_dataset("fixed", data=np.array(
                [data["parameters"][n]["fixed"] for n in names], np.int8))


def read_hdf5(path):
    """{key: dict} of the estimates saved in a flight file's estimate/ group (write_hdf5);
    empty when the flight has none."""
    import h5py

    with h5py.File(path, "r") as h5:
        top = h5.get("estimate")
        if top is None:
            return {}
        return {kind: json.loads(g.attrs["json"]) for kind, g in top.items()
                if "json" in g.attrs}
