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


# matplotlib's own grid look (rcParams grid.*, lines 0.4 wide at 0.6 alpha), drawn as one
# collection a panel where a grid line would otherwise be a tick object of its own (a
# tick is a mark, a grid line and two labels: most of a figure's drawing time)
GRID_LOOK = dict(colors="#b0b0b0", linewidths=0.4, alpha=0.6, zorder=1.5)


def grid_lines(ax, xs=(), ys=(), **look):
    """Grid lines at xs (data x, full height) and ys (data y, full width), one collection;
    look: LineCollection properties over GRID_LOOK (a minor grid's thinner lines)."""
    from matplotlib.collections import LineCollection

    look = {**GRID_LOOK, **look}
    for lines, transform in (([[(x, 0), (x, 1)] for x in xs], ax.get_xaxis_transform()),
                             ([[(0, y), (1, y)] for y in ys], ax.get_yaxis_transform())):
        if lines:
            ax.add_collection(LineCollection(lines, transform=transform, **look),
                              autolim=False)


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
    """The figure in the format its extension names; PNG without a timestamp or version
    (deterministic bytes, _png). Written to a temporary file and renamed: the figure
    replaces an older one only whole, never an input or a dump, flight file,
    calibration or estimate (store/guard.py)."""
    from ..store.atomic import atomic_path

    fmt = check_format(path)
    with atomic_path(path, force=True) as tmp:
        if fmt == "png":
            tmp.write_bytes(_png(fig, dpi))
        else:
            fig.savefig(tmp, format=fmt, dpi=dpi)
    return path


PNG_LEVEL = 3   # zlib: level 6 took a quarter of the report's time for 5 % smaller files
ISAL_LEVEL = 2  # ISA-L's deflate: zlib 3's size in a sixth of its time (2 vs 13 ms a page)


def _deflate(data):
    """zlib-format deflate of a PNG's rows: ISA-L's (python-isal) where it is installed,
    zlib's otherwise (the same PNG to a reader). zlib was a tenth of the pack's CPU."""
    try:
        from isal import isal_zlib
    except ImportError:
        import zlib

        return zlib.compress(data, PNG_LEVEL)
    return isal_zlib.compress(data, ISAL_LEVEL)


def _png(fig, dpi):
    """The figure drawn on its Agg canvas as PNG bytes: the same pixels as savefig's PNG,
    rows left unfiltered. Pillow's encoder, which savefig uses, tries five filters on
    every row: 70 % of its time, and plots (mostly flat colour) compress better without."""
    import struct
    import zlib

    import numpy as np

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data \
            + struct.pack(">I", zlib.crc32(kind + data))

    kept = fig.dpi
    fig.dpi = dpi
    try:
        fig.canvas.draw()
        rgba = np.asarray(fig.canvas.buffer_rgba())
        height, width, _ = rgba.shape
        rows = np.zeros((height, 1 + 4 * width), np.uint8)   # each row: filter 0, pixels
        rows[:, 1:] = rgba.reshape(height, -1)
    finally:
        fig.dpi = kept
    header = struct.pack(">IIBBBBB", width, height, 8, 6, 0, 0, 0)  # 8-bit RGBA
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header)
            + chunk(b"IDAT", _deflate(memoryview(rows))) + chunk(b"IEND", b""))


def style():
    """The figures' font sizes (readable printed and on a laptop). Entering it once
    around many figures saves rc_context's copy of every parameter per figure."""
    import contextlib

    import matplotlib

    if all(matplotlib.rcParams[k] == v for k, v in FONT.items()):
        return contextlib.nullcontext()
    return matplotlib.rc_context(FONT)
