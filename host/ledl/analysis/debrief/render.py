"""The one renderer of the debrief pack: every page's sections, then every figure they
asked for, in worker processes on all cores; pages written whole.

Workers are forked from this process once the flights are read and their manoeuvres
found, with numpy and matplotlib imported and the figure style set: they start with all
of it, nothing is imported twice and no flight is copied to them. What crosses between
processes is small: a task number, a section's HTML parts, a figure's arguments, where
the objects every page shares (its context, flight and manoeuvre list) are pickled as a
number and found again on the other side (_SHARED, inherited by the fork).

With one core, one task, or no fork (not POSIX), everything runs here in order: the
same pages and figures.
"""
import io
import multiprocessing
import os
import pickle
from typing import NamedTuple

from ...errors import LedlError
from ...store.atomic import atomic_path
from ..figures import save, style
from . import pool

_SHARED = {}     # id -> object: what a page's tasks refer to, by reference
_TASKS = []      # (context, section function) of the render running


class Rendered(NamedTuple):
    """One page's result: its sections (those that showed something, in page order),
    the figures drawn, or the LedlError that stopped it."""
    sections: list
    images: list
    error: Exception = None


def render(pages, workers=None):
    """pages: [(context, [section function])] -> [Rendered], in the same order.
    workers: processes to use (default: $LEDL_REPORT_WORKERS, else the cores this
    process may run on)."""
    pages = list(pages)
    tasks = [(ctx, fn) for ctx, fns in pages for fn in fns]
    n = min(workers or int(os.environ.get("LEDL_REPORT_WORKERS") or 0) or _cores(), len(tasks))
    with style():
        if n <= 1 or "fork" not in multiprocessing.get_all_start_methods():
            return [_render_here(ctx, fns) for ctx, fns in pages]
        # imported here, before the fork, so that no worker imports it again
        import matplotlib.backends.backend_agg  # noqa: F401
        import matplotlib.figure  # noqa: F401

        for ctx, _ in pages:
            for obj in (ctx, ctx.fl, ctx.manoeuvres):
                _SHARED[id(obj)] = obj
        _TASKS[:] = tasks
        try:
            return _render_forked(pages, n)
        finally:
            _SHARED.clear()
            _TASKS.clear()


def write_page(path, text):
    """An HTML page, written to a temporary file and renamed: a reader never sees half."""
    with atomic_path(path, force=True) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return path


def _cores():
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:      # not on Linux
        return os.cpu_count() or 1


def _render_here(ctx, fns):
    try:
        sections = [s for s in (fn(ctx) for fn in fns) if s is not None]
        for s in sections:
            for job in s.figures:
                _draw(job)
    except LedlError as exc:
        return Rendered([], [], exc)
    return Rendered(sections, _images(sections))


def _render_forked(pages, n):
    page_of = {id(ctx): k for k, (ctx, _) in enumerate(pages)}
    sections = [{} for _ in pages]         # page -> {task number: Section}
    errors = [None] * len(pages)

    def done(task, blob):
        kind, i = task.key
        page = page_of[id(_TASKS[i][0])]
        result = _loads(blob)
        if isinstance(result, LedlError):
            errors[page] = errors[page] or result
        elif kind == "section" and result is not None:
            sections[page][i] = result
            return [pool.Task(_figure_task, _dumps(job), job.batch, ("figure", i))
                    for job in result.figures]
        return None

    pool.run(n, [pool.Task(_section_task, i, None, ("section", i))
                 for i in range(len(_TASKS))], done)
    out = []
    for k in range(len(pages)):
        found = [s for _, s in sorted(sections[k].items())]
        out.append(Rendered([], [], errors[k]) if errors[k] else Rendered(found, _images(found)))
    return out


def _images(sections):
    """The files a page's sections made, in page order."""
    return [p for s in sections for p in [job.path for job in s.figures] + list(s.files)]


def _section_task(i):
    ctx, fn = _TASKS[i]
    try:
        return _dumps(fn(ctx))
    except LedlError as exc:
        return _dumps(_portable(exc))


def _figure_task(blob):
    job = _loads(blob)
    try:
        return _dumps(_draw(job))
    except LedlError as exc:
        return _dumps(_portable(exc))


def _draw(job):
    return save(job.draw(*job.args), job.path)


def _portable(exc):
    """exc itself when it survives pickling, else a LedlError saying the same."""
    try:
        pickle.loads(pickle.dumps(exc))
        return exc
    except Exception:
        return LedlError(str(exc))


def _shared_id(obj):
    return id(obj) if id(obj) in _SHARED else None


def _dumps(obj):
    buf = io.BytesIO()
    pickler = pickle.Pickler(buf, protocol=pickle.HIGHEST_PROTOCOL)
    pickler.persistent_id = _shared_id       # a shared object goes as its number
    pickler.dump(obj)
    return buf.getvalue()


def _loads(blob):
    unpickler = pickle.Unpickler(io.BytesIO(blob))
    unpickler.persistent_load = _SHARED.__getitem__
    return unpickler.load()
