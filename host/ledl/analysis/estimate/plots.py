"""Fit plots like the seed's Figs. 8-9: the controls on top, each measured output with
the fitted model's, one column per manoeuvre."""
from ...vocab import G0
from ..figures import new_figure, save, unit_label
from . import AXES
from .model import R

MAX_COLUMNS = 4                   # manoeuvres per fit plot
OUTPUT_LABEL = {"beta": "sideslip", "p": "roll rate", "r": "yaw rate",
                "ay": "lateral acceleration", "tail_side": "tail side bending",
                "alpha": "angle of attack", "q": "pitch rate",
                "nz": "normal acceleration", "airspeed": "airspeed"}
IN_G = ("ay", "nz")               # shown in g, as the seed's figures
STYLES = {"rigid": dict(color="tab:red", ls="--"), "lag": dict(color="tab:blue")}


def plot_fit(path, ests, title=""):
    """ests: {model: Estimate} of one axis sharing segments."""
    first = next(iter(ests.values()))
    ax_model = AXES[first.axis]
    outs, segs = first.outputs, first.segments[:MAX_COLUMNS]
    controls = [c for c in ax_model.INPUTS if c in first.active_inputs] or \
        list(ax_model.INPUTS[:1])
    ns = len(segs)
    if len(first.segments) > ns:
        title = f"{title} (first {ns} of {len(first.segments)} manoeuvres)".strip()
    fig = new_figure(4.2 * ns + 1.5, 1.7 * (len(outs) + 1) + 0.8)
    axes = fig.subplots(len(outs) + 1, ns, sharex="col", squeeze=False)
    for i, seg in enumerate(segs):
        t = seg.time
        ax = axes[0, i]
        for c in controls:
            ax.plot(t, seg.u[:, ax_model.INPUTS.index(c)] * R, lw=1, label=c,
                    color="k" if c == controls[0] else "tab:green")
        ax.set_ylabel("controls\n(deg)" if i == 0 else "")
        ax.set_title(seg.label, fontsize=9)
        if i == 0 and len(controls) > 1:
            ax.legend(fontsize=7, loc="best")
        for j, o in enumerate(outs):
            ax = axes[j + 1, i]
            k = G0 if o in IN_G else 1.0
            ax.plot(t, seg.z[:, j] / k, color="0.35", lw=1.4, label="measured")
            for kind, est in ests.items():
                ax.plot(t, est.model_outputs[i][:, j] / k, lw=1.1,
                        label=f"{kind} model ({est.method})", **STYLES.get(kind, {}))
            unit = "g" if o in IN_G else unit_label(ax_model.OUTPUT_UNITS[o])
            if i == 0:
                ax.set_ylabel(f"{OUTPUT_LABEL[o]}\n({unit})", fontsize=9)
            ax.grid(alpha=0.3)
        axes[-1, i].set_xlabel("time (s)")
    axes[1, 0].legend(fontsize=8, loc="best")
    if title:
        fig.suptitle(title, fontsize=10)
    return save(fig, path, dpi=90)
