"""Forked worker processes for the renderer, with the one rule a stock pool lacks: a
worker is given more jobs of a batch it has started (the figures of one layout: the
first costs twice the next, which is drawn again on the figure the worker kept).

A free worker takes, in this order: a task of a batch it has drawn; a task of no batch;
a task of a batch no worker has started; any task (the work is shared out at the end).
"""
import gc
import multiprocessing
import multiprocessing.connection
import signal
import traceback
from typing import Callable, NamedTuple


class Task(NamedTuple):
    fn: Callable          # module-level: fn(arg) runs in a worker, returns something picklable
    arg: object           # picklable
    batch: str = None     # tasks that share a worker's kept state
    key: object = None    # the caller's, handed back with the result


class WorkerFailed(RuntimeError):
    """A worker raised what a task does not return (a bug), or died."""


class _Worker:
    def __init__(self, context):
        self.conn, child = context.Pipe()
        self.process = context.Process(target=_serve, args=(child,), daemon=True)
        self.process.start()
        child.close()
        self.task = None
        self.batches = set()


def run(n, tasks, done):
    """Run tasks on n workers forked now; done(task, result) is called here as each
    finishes and returns the tasks it makes possible (or None)."""
    context = multiprocessing.get_context("fork")
    # what exists now is the workers' inheritance: out of the collector's sight, so that
    # their collections neither walk it nor copy the pages it lies on (Python's gc docs)
    gc.freeze()
    workers = [_Worker(context) for _ in range(n)]
    queue = list(tasks)
    finished = False
    try:
        while queue or any(w.task for w in workers):
            for w in workers:
                if w.task is None and queue:
                    w.task = queue.pop(_pick(queue, w, workers))
                    if w.task.batch is not None:
                        w.batches.add(w.task.batch)
                    w.conn.send((w.task.fn, w.task.arg))
            busy = {w.conn: w for w in workers if w.task}
            for conn in multiprocessing.connection.wait(list(busy)):
                w = busy[conn]
                try:
                    ok, result = conn.recv()
                except EOFError:
                    raise WorkerFailed(f"a report worker died (exit status "
                                       f"{w.process.exitcode})") from None
                if not ok:
                    raise WorkerFailed(f"a report worker failed:\n{result}")
                task, w.task = w.task, None
                queue += done(task, result) or []
        finished = True
    finally:
        _stop(workers, finished)
        gc.unfreeze()


def _pick(queue, worker, workers):
    started = set().union(*(w.batches for w in workers))
    for wanted in (lambda t: t.batch is not None and t.batch in worker.batches,
                   lambda t: t.batch is None,
                   lambda t: t.batch not in started):
        for k, task in enumerate(queue):
            if wanted(task):
                return k
    return 0


def _serve(conn):
    signal.signal(signal.SIGINT, signal.SIG_IGN)   # Ctrl-C is the parent's to handle
    while True:
        try:
            message = conn.recv()
        except EOFError:                           # the parent is gone
            return
        if message is None:
            return
        fn, arg = message
        try:
            reply = (True, fn(arg))
        except BaseException:
            reply = (False, traceback.format_exc())
        conn.send(reply)


def _stop(workers, finished):
    """Idle workers are told to stop; after an error or Ctrl-C, busy ones are killed."""
    for w in workers:
        if finished:
            w.conn.send(None)
        else:
            w.process.terminate()
    for w in workers:
        w.process.join()
        w.conn.close()
