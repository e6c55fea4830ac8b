"""One writer per logger folder: an advisory lock on OUT/<logger-id>/.ledl.lock.

The lock is the operating system's (flock on POSIX, msvcrt on Windows): it goes with
the process, so a lock left by a killed process never blocks the next run. The file
itself says who holds it, for the message a second run prints.
"""
import datetime as dt
import os
import sys
from pathlib import Path

from ..errors import BusyError

LOCK_NAME = ".ledl.lock"


def _try_lock(fd):
    try:
        import fcntl
    except ImportError:  # Windows
        import msvcrt

        try:
            msvcrt.locking(fd, msvcrt.LK_NBLCK, 1)
            return True
        except OSError:
            return False
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        return True
    except OSError:
        return False


class FolderLock:
    """`with FolderLock(folder):` holds the folder, else BusyError naming the holder."""

    def __init__(self, folder):
        self.folder = Path(folder)
        self.path = self.folder / LOCK_NAME
        self.fd = None

    def __enter__(self):
        self.folder.mkdir(parents=True, exist_ok=True)
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        if not _try_lock(fd):
            try:
                holder = os.read(fd, 300).decode(errors="replace").strip() or "another program"
            finally:
                os.close(fd)
            raise BusyError(f"{self.folder} is being written by {holder}; one download at a "
                            f"time per logger (wait for it, or stop it)")
        now = dt.datetime.now(dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")
        text = f"process {os.getpid()} ({' '.join(sys.argv)[:120]}) since {now}\n"
        os.ftruncate(fd, 0)
        os.lseek(fd, 0, os.SEEK_SET)
        os.write(fd, text.encode())
        self.fd = fd
        return self

    def __exit__(self, *exc):
        if self.fd is not None:
            os.close(self.fd)  # closing releases the lock
            self.fd = None
