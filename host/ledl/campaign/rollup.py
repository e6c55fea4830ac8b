"""The campaign's Table 6: each derivative's estimates across flights, rolled up with
honest statistics (REFERENCE.md §11; Maine & Iliff, Morelli & Klein):

    mean        inverse-variance mean  sum(th_i / s_i^2) / sum(1 / s_i^2)
    mean_bound  its bound              (sum 1 / s_i^2)^-1/2
    scatter     the sample standard deviation of the th_i
    ratio       scatter / rms(s_i): ~1 when the per-flight bounds are honest; above
                RATIO_FLAG the bounds lie (or the flights differ: look at the plot)

One estimate per flight and model (the flight file's estimate/<model> group); a
parameter held fixed or not identified on a flight does not count.
"""
import dataclasses

import numpy as np

RATIO_FLAG = 2.0
# Seed Table 6, QUADPAN column (the prediction), and pEst with lag terms (the seed's own
# estimate), in the estimator's names and units. Cl_r: Table 6 prints -0.211; the seed's
# text needs Cl_r > 0 (docs/ESTIMATION.md, docs/FLIGHTMODEL.md), so +0.211 as predicted.
QUADPAN = {"Cy0": 0.0, "Cy_beta": -0.0070, "Cy_dr": 0.0053, "Cl0": 0.0, "Cl_beta": -0.0017,
           "Cl_p": -0.79, "Cl_r": 0.211, "Cn0": 0.0, "Cn_beta": 0.00065, "Cn_dr": -0.00095,
           "bias_ay": 0.0}
SEED_LAG = {"Cy0": 0.03315, "Cy_beta": -0.004048, "Cy_dr": 0.003210, "Cl0": -0.001294,
            "Cl_beta": -0.001501, "Cl_p": -0.79, "Cl_r": -0.1456, "Cn0": 0.00001651,
            "Cn_beta": 0.0001996, "Cn_dr": -0.001197, "bias_ay": -0.003343, "tau": 0.017}
TABLE6_ORDER = ("Cy0", "Cy_beta", "Cy_p", "Cy_r", "Cy_dr", "Cl0", "Cl_beta", "Cl_p", "Cl_r",
                "Cl_dr", "Cn0", "Cn_beta", "Cn_p", "Cn_r", "Cn_dr", "bias_ay", "tau",
                # the ailerons, then the short period (not in the seed's Table 6)
                "Cl_da", "Cn_da", "tau_a", "CL_alpha", "CL_q", "CL_de", "Cm0", "Cm_alpha",
                "Cm_q", "Cm_de", "tau_e")


@dataclasses.dataclass
class Derivative:
    name: str
    units: str
    n: int
    mean: float
    mean_bound: float
    scatter: float                # None below two estimates
    scatter_over_bound: float
    per_flight: list              # dicts: flight, estimate, bound, speed

    @property
    def flagged(self):
        return self.scatter_over_bound is not None and self.scatter_over_bound > RATIO_FLAG

    @property
    def prediction(self):
        return QUADPAN.get(self.name)

    def to_dict(self):
        return dict(n=self.n, mean=self.mean, mean_bound=self.mean_bound,
                    scatter=self.scatter, scatter_over_bound=self.scatter_over_bound,
                    flagged=self.flagged, units=self.units, quadpan=self.prediction,
                    seed_pest_lag=SEED_LAG.get(self.name), per_flight=self.per_flight)


def combine(values, bounds):
    """(mean, mean_bound, scatter, scatter_over_bound) of estimates with 1-sigma bounds."""
    th = np.asarray(values, float)
    s = np.asarray(bounds, float)
    w = 1.0 / s ** 2
    mean = float(np.sum(w * th) / np.sum(w))
    bound = float(np.sum(w) ** -0.5)
    if th.size < 2:
        return mean, bound, None, None
    scatter = float(np.std(th, ddof=1))
    return mean, bound, scatter, float(scatter / np.sqrt(np.mean(s ** 2)))


def _rolled(name):
    return not name.startswith("bias_") or name == "bias_ay"


def _order(name):
    return (TABLE6_ORDER.index(name) if name in TABLE6_ORDER else len(TABLE6_ORDER), name)


def derivatives(rows):
    """[Derivative] from estimate rows (dicts: flight, parameter, estimate, bound,
    identified, fixed, units, speed), one model's; Table 6's order first."""
    by_name = {}
    for r in rows:
        usable = r["identified"] and not r["fixed"] and r["estimate"] is not None \
            and r["bound"] is not None and r["bound"] > 0 and _rolled(r["parameter"])
        if usable:
            by_name.setdefault(r["parameter"], []).append(r)
    out = []
    for name in sorted(by_name, key=_order):
        rs = sorted(by_name[name], key=lambda r: r["flight"])
        mean, bound, scatter, ratio = combine([r["estimate"] for r in rs],
                                              [r["bound"] for r in rs])
        per = [dict(flight=r["flight"], estimate=r["estimate"], bound=r["bound"],
                    speed=r["speed"]) for r in rs]
        out.append(Derivative(name, rs[0]["units"] or "", len(rs), mean, bound, scatter,
                              ratio, per))
    return out


def _fmt(v):
    if v is None:
        return "-"
    return f"{v:.4g}" if v == 0 or abs(v) >= 1e-3 else f"{v:.3e}"


def table_rows(ders):
    """Rows for Table 6 across flights: name, n, mean ± bound, scatter, ratio, QUADPAN,
    seed pEst (lag), flag."""
    return [(d.name, d.n, f"{_fmt(d.mean)} ± {_fmt(d.mean_bound)}", _fmt(d.scatter),
             "-" if d.scatter_over_bound is None else f"{d.scatter_over_bound:.2f}",
             _fmt(d.prediction), _fmt(SEED_LAG.get(d.name)),
             "bounds too small?" if d.flagged else "") for d in ders]


ENVELOPE = (6.6, 9.1)      # m/s, the Light Eagle's speed range [seed II]: the x axis at least


def _scale(values):
    """(factor, label suffix) so the tick labels read 1-999 (no offset text over the
    title)."""
    big = float(np.nanmax(np.abs(values))) if np.isfinite(values).any() else 0.0
    if big == 0 or 1e-2 <= big < 1e3:
        return 1.0, ""
    k = int(np.floor(np.log10(big)))
    return 10.0 ** -k, f" ×1e{k}"


def figure(ders, title=""):
    """Each derivative against trim airspeed, ±2 sigma bars, the QUADPAN prediction and
    the campaign mean's ±2 sigma band; None when nothing to plot."""
    from ..analysis.figures import new_figure

    ders = [d for d in ders if d.per_flight]
    if not ders:
        return None
    cols = min(3, len(ders))
    rows = -(-len(ders) // cols)
    width, height = 4.0 * cols + 0.6, 2.5 * rows + 1.1
    fig = new_figure(width, height)
    fig.subplots_adjust(wspace=0.4, hspace=0.6, left=0.9 / width, top=1 - 1.0 / height)
    axes = fig.subplots(rows, cols, squeeze=False)
    for ax in axes.flat[len(ders):]:
        ax.set_visible(False)
    speeds = [p["speed"] for d in ders for p in d.per_flight if p["speed"] is not None]
    lo = min([ENVELOPE[0]] + speeds) - 0.2
    hi = max([ENVELOPE[1]] + speeds) + 0.2
    for ax, d in zip(axes.flat, ders):
        v = np.array([p["speed"] if p["speed"] is not None else np.nan for p in d.per_flight])
        y = np.array([p["estimate"] for p in d.per_flight])
        e = 2 * np.array([p["bound"] for p in d.per_flight])
        k, suffix = _scale(np.r_[y, d.mean, d.prediction if d.prediction is not None else 0])
        ax.axhspan(k * (d.mean - 2 * d.mean_bound), k * (d.mean + 2 * d.mean_bound),
                   color="tab:blue", alpha=0.15, lw=0, label="campaign mean ±2σ")
        ax.axhline(k * d.mean, color="tab:blue", lw=1)
        if d.prediction is not None:
            ax.axhline(k * d.prediction, color="tab:red", ls="--", lw=1.2, label="QUADPAN")
        ax.errorbar(v, k * y, yerr=k * e, fmt="o", ms=4, color="k", ecolor="0.4", capsize=2,
                    lw=1, label="one flight ±2σ")
        ratio = "" if d.scatter_over_bound is None else \
            f", scatter/bound {d.scatter_over_bound:.2f}"
        ax.set_title(f"{d.name} (n={d.n}{ratio})", fontsize=9,
                     color="tab:red" if d.flagged else "k")
        ax.set_xlim(lo, hi)
        ax.set_xlabel("trim airspeed (m/s)", fontsize=8)
        unit = "" if d.units in ("", "1") else d.units
        ax.set_ylabel(f"{unit}{suffix}".strip() or "(dimensionless)", fontsize=8)
        ax.grid(alpha=0.3)
    handles, labels = axes.flat[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="upper center", ncol=3, fontsize=8, frameon=False,
               bbox_to_anchor=(0.5, 1 - 0.42 / height))
    if title:
        fig.suptitle(title, fontsize=10, y=1 - 0.12 / height)
    return fig
