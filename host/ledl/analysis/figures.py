"""Making and saving a figure, the same way in every room (the debrief's pages, the
estimator's fit plots, the frequency responses).

matplotlib through the Figure API on the Agg canvas: no pyplot state, no display, no
figure left open. `save` writes the file through a temporary name and a rename (a full
disk or a crash never leaves a truncated PNG) and without a timestamp, so the same data
give the same bytes.
"""
from pathlib import Path

from ..errors import FormatError

UNIT_LABELS = {"degree": "deg", "degree/s": "deg/s", "m s-2": "m/s²", "count": "counts",
               "N m": "N m", "m/s": "m/s", "V": "V"}
FONT = {"font.size": 9, "axes.titlesize": 10, "axes.labelsize": 9, "legend.fontsize": 8}


def unit_label(units):
    """A unit as an axis label shows it: "deg/s" for "degree/s"."""
    return UNIT_LABELS.get(units, units or "")


def new_figure(width, height):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height))
    FigureCanvasAgg(fig)
    # fixed margins in inches (constrained layout costs a third of the report's time)
    fig.subplots_adjust(left=0.95 / width, right=1 - 0.15 / width, top=1 - 0.75 / height,
                        bottom=0.5 / height, hspace=0.15)
    return fig


def check_format(path):
    """The format `save` writes `path` in (from its extension, png without one);
    FormatError when matplotlib cannot write it. Cheap: commands ask before the work."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    fmt = Path(path).suffix.lstrip(".").lower() or "png"
    if fmt not in FigureCanvasAgg.get_supported_filetypes():
        raise FormatError(f"{path}: matplotlib cannot write .{fmt} files (use .png, .svg "
                          "or .pdf)")
    return fmt


def save(fig, path, dpi=100):
    """PNG without a timestamp or version (deterministic bytes); zlib level 3 (level 6
    took a quarter of the report's time for 10 % smaller files). Written to a temporary
    file and renamed: the figure replaces an older one only whole, never an input or a
    dump, flight file, calibration or estimate (store/guard.py)."""
    from ..store.atomic import atomic_path

    fmt = check_format(path)
    extra = dict(metadata={"Software": None}, pil_kwargs={"compress_level": 3}) \
        if fmt == "png" else {}
    with atomic_path(path, force=True) as tmp:
        fig.savefig(tmp, format=fmt, dpi=dpi, **extra)
    return path


def style():
    """The figures' font sizes (readable printed and on a laptop). Entering it once
    around many figures saves rc_context's copy of every parameter per figure."""
    import contextlib

    import matplotlib

    if all(matplotlib.rcParams[k] == v for k, v in FONT.items()):
        return contextlib.nullcontext()
    return matplotlib.rc_context(FONT)
