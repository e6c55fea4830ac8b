"""Writing output files atomically: a temp file in the same directory, then os.replace.

A reader never sees half a file, and an existing output is kept unless force=True.
"""
import contextlib
import os
import tempfile
from pathlib import Path

from ..errors import OutputExistsError


def check_writable(target, force):
    if Path(target).exists() and not force:
        raise OutputExistsError(f"{target} exists (use --force to overwrite)")


@contextlib.contextmanager
def atomic_path(target, force=False):
    """Yields a temporary path; on success it becomes `target`, on error it is removed."""
    target = Path(target)
    check_writable(target, force)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    os.close(fd)
    try:
        yield Path(tmp)
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise
