"""Writing output files atomically: a temp file in the same directory, then os.replace.

A reader never sees half a file; a full disk leaves the old file (or none) and is one
DiskFullError naming the file; an existing output is kept unless force=True, and what
no force may replace (inputs, dumps, flight files, ...) is guard.check_target's to say.
"""
import contextlib
import os
import tempfile
from pathlib import Path

from . import guard


def _mode(target):
    """The permissions a new output gets: the old file's, else what umask allows
    (mkstemp's own 0600 would hide the outputs from the rest of the crew)."""
    try:
        return os.stat(target).st_mode & 0o777
    except OSError:
        mask = os.umask(0)
        os.umask(mask)
        return 0o666 & ~mask


@contextlib.contextmanager
def atomic_path(target, force=False, inputs=(), replaces=(), size=0):
    """Yields a temporary path; on success it becomes `target`, on error it is removed.

    inputs: the paths the command reads (never written over); replaces: the precious
    kinds (guard.FLIGHT, ...) this writer makes and so may replace; size: the bytes it
    expects to write, checked against the free space first."""
    target = Path(target)
    guard.check_target(target, force, inputs, replaces)
    existed = target.exists()
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        if size:
            guard.space_for(target, size)
        guard.check_not_busy(target)
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp",
                                   dir=target.parent)
    except OSError as exc:
        if guard.disk_full(exc):
            raise guard.full_error(target, existed) from None
        raise
    os.close(fd)
    try:
        os.chmod(tmp, _mode(target))
        yield Path(tmp)
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        guard.check_not_busy(target)
        os.replace(tmp, target)
    except BaseException as exc:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        if guard.disk_full(exc):
            raise guard.full_error(target, existed) from None
        raise


def write_text(target, text, force=False, inputs=(), replaces=(), encoding="utf-8"):
    """`text` into `target` through atomic_path; returns the path."""
    data = text.encode(encoding)
    with atomic_path(target, force, inputs, replaces, size=len(data)) as tmp:
        tmp.write_bytes(data)
    return Path(target)


def copy_file(source, target, force=False, replaces=()):
    """A copy of `source` as `target`, whole or not at all."""
    import shutil

    size = os.stat(source).st_size
    with atomic_path(target, force, (source,), replaces, size=size) as tmp:
        shutil.copyfile(source, tmp)
    return Path(target)
