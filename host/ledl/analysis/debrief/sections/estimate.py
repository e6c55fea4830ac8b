"""The stability derivatives `ledl estimate` saved with the flight (Table 6 layout) and
its fit plots (like the seed's Figs. 8-9), when there are any."""
import shutil

from ....store.atomic import atomic_path
from ..markup import e
from ..section import Section

GROUP = "estimate"   # the flight file's group estimate.results.write_hdf5 fills


def section(ctx):
    if not _has_estimates(ctx.h5_path):
        return None
    # the estimator (and the scipy it needs) only for a flight that was estimated
    from ...estimate.results import read_hdf5, table

    saved = read_hdf5(ctx.h5_path)
    if not saved:
        return None
    order = [k for k in ("rigid", "lag") if k in saved] + [k for k in saved
                                                           if k not in ("rigid", "lag")]
    parts = ["<h2>Stability derivatives (ledl estimate)</h2>",
             f"<pre>{e(table({k: saved[k] for k in order}))}</pre>"]
    files = []
    stem = ctx.h5_path.with_suffix("")
    for plot in sorted(stem.parent.glob(f"{stem.name}-estimate-*.png")):
        copy = ctx.img_dir / plot.name
        with atomic_path(copy, force=True) as tmp:
            shutil.copyfile(plot, tmp)
        files.append(copy)
        parts.append(f'<img src="{e(ctx.src(copy))}" alt="measured and fitted outputs">')
    return Section(parts, files=files)


def _has_estimates(path):
    import h5py

    with h5py.File(path, "r") as h5:
        return GROUP in h5
