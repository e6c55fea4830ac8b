"""The stability derivatives `ledl estimate` saved with the flight, one block per axis:
the method and why, Table 6's layout, plain-language warnings where a bound is wide or
parameters move together, the fit plot (like the seed's Figs. 8-9), and the ailerons'
adverse yaw beside the rudder's (Fig. 6) when both were estimated."""
import shutil

from ....store.atomic import atomic_path
from ..markup import e
from ..section import Section

GROUP = "estimate"   # the flight file's group estimate.results.write_hdf5 fills
TITLES = {"lateral": "Lateral-directional (rudder, ailerons)",
          "longitudinal": "Longitudinal (short period)"}
METHODS = {"output-error": "output error (still air)",
           "filter-error": "filter error (turbulence: a Kalman filter follows the gusts)"}


def section(ctx):
    if not _has_estimates(ctx.h5_path):
        return None
    # the estimator (and the scipy it needs) only for a flight that was estimated
    from ...estimate.results import read_hdf5, table

    saved = read_hdf5(ctx.h5_path)
    if not saved:
        return None
    parts, files = ["<h2>Stability derivatives (ledl estimate)</h2>"], []
    stem = ctx.h5_path.with_suffix("")
    for axis, title in TITLES.items():
        mine = {k: d for k, d in saved.items() if d.get("axis", "lateral") == axis}
        if not mine:
            continue
        order = sorted(mine, key=lambda k: {"rigid": 0, "lag": 1}.get(
            mine[k].get("model", k), 2))
        main = mine[order[-1]]
        method = main.get("method", "output-error")
        parts += [f"<h3>{e(title)}</h3>",
                  f"<p>Method: {e(METHODS.get(method, method))} — "
                  f"{e(main.get('method_why', ''))}.</p>",
                  f"<pre>{e(table({k: mine[k] for k in order}))}</pre>"]
        parts += _warnings(main)
        if axis == "lateral":
            parts += _adverse_yaw(main["parameters"])
        for key in order:
            plot = stem.parent / f"{stem.name}-estimate-{key}.png"
            if not plot.exists():
                continue
            copy = ctx.img_dir / plot.name
            with atomic_path(copy, force=True) as tmp:
                shutil.copyfile(plot, tmp)
            files.append(copy)
            parts.append(f'<img src="{e(ctx.src(copy))}" alt="{e(axis)}: measured and '
                         'fitted outputs">')
    return Section(parts, files=files)


def _warnings(data):
    said = list(data.get("warnings", []))
    if not data.get("converged", True):
        said.insert(0, "the fit did not converge: do not use these numbers")
    if not said:
        return ["<p>No warnings: every estimated bound is under 30 % of its value and no "
                "pair of parameters moves together.</p>"]
    return ["<p><b>Read with care:</b></p><ul>"
            + "".join(f"<li>{e(w)}</li>" for w in said) + "</ul>"]


def _value(p, name):
    q = p.get(name) or {}
    if q.get("fixed") or q.get("estimate") is None:
        return None
    return q["estimate"], q.get("cr_bound")


def _adverse_yaw(p):
    """The seed's Fig. 6 in numbers: yaw moment per roll moment of the ailerons (adverse:
    against the roll) beside the rudder's yaw per its roll (the coordinated turn)."""
    cl, cn = _value(p, "Cl_da"), _value(p, "Cn_da")
    if cl is None or cn is None or not cl[0]:
        return []
    text = (f"Ailerons: Cl_da {_pm(cl)} and Cn_da {_pm(cn)} per degree, "
            f"{abs(cn[0] / cl[0]):.2f} of yawing moment per unit of rolling moment, "
            + ("adverse: the nose swings against the roll (seed Fig. 6)" if cn[0] * cl[0] < 0
               else "proverse: the nose swings into the roll"))
    dr = _value(p, "Cn_dr")
    if dr is not None and dr[0]:
        text += (f". The rudder's Cn_dr {_pm(dr)} per degree: one degree of rudder cancels "
                 f"the yaw of {abs(dr[0] / cn[0]):.1f} degrees of aileron")
    return [f"<p>{e(text)}.</p>"]


def _pm(v):
    return f"{v[0]:.4g}" + (f" ± {v[1]:.2g}" if v[1] else "")


def _has_estimates(path):
    import h5py

    with h5py.File(path, "r") as h5:
        return GROUP in h5
