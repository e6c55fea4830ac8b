"""What an estimate looks like to people and programs: a Table-6-like text, JSON, an
HDF5 group next to the flight's data, and fit plots like the seed's Figs. 8-9."""
import json

import numpy as np

from ..figures import new_figure, save
from . import model as m

SEED_NAMES = ("Cy0", "Cy_beta", "Cy_p", "Cy_r", "Cy_dr", "Cl0", "Cl_beta", "Cl_p", "Cl_r",
              "Cl_dr", "Cn0", "Cn_beta", "Cn_p", "Cn_r", "Cn_dr", "tau")
UNITS = {n: ("per degree" if n.endswith(("_beta", "_dr", "_da")) else
             "per rad of pb/2V" if n.endswith(("_p", "_r")) else "1") for n in m.AERO}
UNITS["tau"] = UNITS["tail_lag"] = "s"
UNITS["vane_x"] = "m"
UNITS.update({f"bias_{o}": u for o, u in m.BIAS_UNITS.items()})
MAX_COLUMNS = 4                   # manoeuvres per fit plot
OUTPUT_LABEL = {"beta": "sideslip", "p": "roll rate", "r": "yaw rate",
                "ay": "lateral acceleration", "tail_side": "tail side bending"}


def _num(x):
    return None if x is None or not np.isfinite(x) else float(x)


def parameters(est):
    """name -> {estimate, cr_bound, cr_bound_plain, fixed, identified, prior, units}."""
    out = {}
    names = list(SEED_NAMES) + [n for n in m.AERO if n not in SEED_NAMES]
    for n in names:
        if n == "tau" and est.kind == "rigid":
            out[n] = dict(estimate=0.0, cr_bound=None, cr_bound_plain=None, fixed=True,
                          identified=True, prior=0.0, units="s",
                          note="rigid model: no lag")
            continue
        entry = dict(prior=float(est.priors[n]), units=UNITS[n])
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
        entry = dict(prior=float(est.priors[n]), units=UNITS[n])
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
    """Per output: rms, cost (1/2 mean square, output units squared), noise variance R."""
    res = np.vstack(est.fit.residuals)
    out = {}
    for j, o in enumerate(est.outputs):
        r = res[:, j]
        out[o] = dict(units=m.OUTPUT_UNITS[o], rms=float(np.sqrt(np.mean(r ** 2))),
                      cost=float(0.5 * np.mean(r ** 2)), mean=float(np.mean(r)),
                      R=float(est.fit.R[j]),
                      lag1_autocorrelation=float(_acf1(est.fit.residuals, j)))
    return out


def _acf1(parts, j):
    num = sum(float(np.dot(p[1:, j] - p[:, j].mean(), p[:-1, j] - p[:, j].mean()))
              for p in parts)
    den = sum(float(np.sum((p[:, j] - p[:, j].mean()) ** 2)) for p in parts)
    return num / den if den > 0 else 0.0


def to_dict(est, flight_paths=()):
    fit = est.fit
    stats = residual_stats(est)
    return {
        "model": est.kind,
        "flights": [str(p) for p in flight_paths],
        "manoeuvres": [dict(label=s.label, start=float(s.time[0]), end=float(s.time[-1]),
                            samples=int(len(s.time)), speed=float(s.cond.speed),
                            alpha0_deg=float(s.cond.alpha0 * m.R),
                            initial_state={k: dict(estimate=v[0], cr_bound=_num(v[1]))
                                           for k, v in est.per_segment[i].items()})
                       for i, s in enumerate(est.segments)],
        "outputs": list(est.outputs),
        "parameters": parameters(est),
        "cost": {o: s["cost"] for o, s in stats.items()},
        "residuals": stats,
        "high_correlations": [dict(a=a, b=b, r=r) for a, b, r in fit.high_correlations()],
        "unidentified": list(est.unidentified),
        "converged": bool(fit.converged),
        "convergence": fit.reason,
        "relaxations": fit.relaxations,
        "evaluations": fit.evaluations,
        "output_filter": est.output_filter,
        "conventions": "beta and rudder derivatives per degree, rate derivatives per "
                       "radian of pb/2V (R = 57.3 deg/rad, as pEst); tau in s; bias_ay in "
                       "g; cr_bound is the Cramer-Rao bound corrected for coloured "
                       "residuals (Morelli & Klein 1995), 1 sigma",
        "notes": list(est.notes),
    }


def write_json(data, path):
    with open(path, "w") as f:
        json.dump(data, f, indent=1)
        f.write("\n")


def _fmt(v):
    if v is None:
        return "-"
    return f"{v:.4g}" if abs(v) >= 1e-3 or v == 0 else f"{v:.4e}"


def table(results, priors_label="prior"):
    """results: {model: dict from to_dict}. Table 6 layout: prior | each model."""
    models = list(results)
    first = results[models[-1]]["parameters"]   # the lag model's priors include tau
    head = f"{'parameter':<16}{priors_label:>12}" + "".join(
        f"{k:>26}" for k in models)
    lines = [head, "-" * len(head)]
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
            if n not in ("Cy0", "Cl0", "Cn0", "Cl_p", "tau"):
                continue              # untouched, like the seed's table leaves them out
        lines.append(f"{n:<16}{_fmt(p0['prior']):>12}" + "".join(cells))
    lines.append("")
    lines.append("± : corrected Cramer-Rao bound (1 sigma). Residual rms per output:")
    for k in models:
        r = results[k]["residuals"]
        lines.append(f"  {k:<6} " + "  ".join(
            f"{o} {s['rms']:.3g} {s['units']}" for o, s in r.items()))
    for k in models:
        hc = results[k]["high_correlations"]
        if hc:
            lines.append(f"  {k}: correlations above 0.9: " + ", ".join(
                f"{c['a']}/{c['b']} {c['r']:+.3f}" for c in hc[:8]))
        for note in results[k]["notes"]:
            lines.append(f"  {k}: {note}")
        if not results[k]["converged"]:
            lines.append(f"  {k}: NOT CONVERGED ({results[k]['convergence']})")
    return "\n".join(lines)


def write_hdf5(path, results):
    """Store each model's result in group estimate/<model> of the flight file (the
    channels are untouched; the JSON text and a table of parameters)."""
    import h5py

    with h5py.File(path, "a") as h5:
        top = h5.require_group("estimate")
        for kind, data in results.items():
            if kind in top:
                del top[kind]
            g = top.create_group(kind)
            g.attrs["json"] = json.dumps(data)
            g.attrs["model"] = kind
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
    """{model: dict} of the estimates saved in a flight file's estimate/ group (write_hdf5);
    empty when the flight has none."""
    import h5py

    with h5py.File(path, "r") as h5:
        top = h5.get("estimate")
        if top is None:
            return {}
        return {kind: json.loads(g.attrs["json"]) for kind, g in top.items()
                if "json" in g.attrs}


def plot_fit(path, ests, title=""):
    """Measured vs model per output and the rudder on top, one column per manoeuvre
    (the seed's Figs. 8-9); ests: {model: Estimate} sharing segments."""
    first = next(iter(ests.values()))
    outs, segs = first.outputs, first.segments[:MAX_COLUMNS]
    ns = len(segs)
    if len(first.segments) > ns:
        title = f"{title} (first {ns} of {len(first.segments)} manoeuvres)".strip()
    fig = new_figure(4.2 * ns + 1.5, 1.7 * (len(outs) + 1) + 0.8)
    axes = fig.subplots(len(outs) + 1, ns, sharex="col", squeeze=False)
    styles = {"rigid": dict(color="tab:red", ls="--"), "lag": dict(color="tab:blue")}
    for i, seg in enumerate(segs):
        t = seg.time
        ax = axes[0, i]
        ax.plot(t, seg.u[:, 0] * m.R, color="k", lw=1)
        ax.set_ylabel("rudder\n(degree)" if i == 0 else "")
        ax.set_title(seg.label, fontsize=9)
        for j, o in enumerate(outs):
            ax = axes[j + 1, i]
            z = seg.z[:, j] / (m.G0 if o == "ay" else 1.0)
            ax.plot(t, z, color="0.35", lw=1.4, label="measured")
            for kind, est in ests.items():
                y = est.model_outputs[i][:, j] / (m.G0 if o == "ay" else 1.0)
                ax.plot(t, y, lw=1.1, label=f"{kind} model", **styles.get(kind, {}))
            unit = "g" if o == "ay" else m.OUTPUT_UNITS[o]
            if i == 0:
                ax.set_ylabel(f"{OUTPUT_LABEL[o]}\n({unit})", fontsize=9)
            ax.grid(alpha=0.3)
        axes[-1, i].set_xlabel("time (s)")
    axes[1, 0].legend(fontsize=8, loc="best")
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return save(fig, path, dpi=90)
