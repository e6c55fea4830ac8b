"""What a command may write over and what it may read (docs/HOST.md "Safety rules").

Every output goes through `atomic.atomic_path`, which asks `check_target` first:
  - never over one of the command's own inputs (the same file by inode or by path);
  - never over a file that is not a regular file (a folder, a FIFO, a device);
  - never over a dump, an HDF5 flight file, a TOML file (calibration, sheet, priors),
    an estimate's JSON or a memory image, unless that kind is what the writer makes
    (convert replaces flight files and images, calibrate its calibration file);
  - then, only with force, over anything else that exists.
Readers ask `regular_input`: a FIFO would hang them, /dev/zero would fill the memory.
A file another program holds open for writing (HDF5 and ledl writers take an flock)
is `check_not_busy`'s BusyError. `disk_full` tells a full disk from other OSErrors.
"""
import errno
import json
import os
import shutil
import stat
from pathlib import Path

from .. import formats as f
from ..errors import BusyError, DiskFullError, LedlError, OutputExistsError, OverwriteRefused

HDF5_SIGNATURE = b"\x89HDF\r\n\x1a\n"
DUMP, FLIGHT, TOML, ESTIMATE, IMAGE = ("a dump", "an HDF5 flight file",
                                       "a TOML file (calibration, sheet or priors)",
                                       "an estimate (JSON)", "a memory image (Intel HEX)")
SNIFF_BYTES = 512
ESTIMATE_JSON_MAX = 64 << 20  # larger JSON files are not read to tell what they are
SPACE_MARGIN = 1 << 20        # bytes left free beyond an output's expected size
_FULL_ERRNOS = {errno.ENOSPC, errno.EFBIG, getattr(errno, "EDQUOT", errno.ENOSPC)}
# how HDF5 (through h5py) reports the same, in its message text
_FULL_TEXTS = ("errno = 28", "errno = 27", "No space left", "File too large",
               "Disk quota exceeded")


def what_is(mode):
    """'a folder', 'a FIFO', ... for a stat mode that is not a regular file."""
    for test, name in ((stat.S_ISDIR, "a folder"), (stat.S_ISFIFO, "a FIFO"),
                       (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
                       (stat.S_ISSOCK, "a socket")):
        if test(mode):
            return name
    return "not a regular file"


def regular_input(path, what="file", error=LedlError):
    """Refuse (`error`, one line) a path that is missing or not a regular file."""
    try:
        mode = os.stat(path).st_mode
    except FileNotFoundError:
        raise error(f"{path}: cannot read (no such file)") from None
    except OSError as exc:
        raise error(f"{path}: cannot read ({exc.strerror})") from None
    if not stat.S_ISREG(mode):
        raise error(f"{path} is {what_is(mode)}, not a {what}: ledl reads regular files only")
    return Path(path)


def text_input(path, what="text file", error=LedlError):
    """Refuse a path that is no regular UTF-8 text file (a flight file given as the
    priors, say) before a parser meets its bytes."""
    path = regular_input(path, what, error)
    try:
        path.read_bytes().decode("utf-8")
    except UnicodeDecodeError:
        raise error(f"{path} is not a {what} (not UTF-8 text)") from None
    return path


def _is_estimate(path, size):
    if size > ESTIMATE_JSON_MAX:
        return False
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    return isinstance(data, dict) and "model" in data and "parameters" in data


def kind(path):
    """Which precious kind an existing regular file is (DUMP, FLIGHT, ...), or None."""
    path = Path(path)
    try:
        with open(path, "rb") as fh:
            head = fh.read(SNIFF_BYTES)
        size = path.stat().st_size
    except OSError:
        return None
    suffix = path.suffix.lower()
    if head.startswith(f.DUMP_MAGIC) or suffix == ".dump":
        return DUMP
    if head.startswith(HDF5_SIGNATURE) or suffix in (".h5", ".hdf5", ".nc"):
        return FLIGHT
    if suffix == ".toml":
        return TOML
    if suffix == ".hex" and head[:1] == b":":
        return IMAGE
    if head.lstrip()[:1] == b"{" and b'"model"' in head and _is_estimate(path, size):
        return ESTIMATE
    return None


def same_file(a, b):
    a, b = Path(a), Path(b)
    try:
        return os.path.samefile(a, b)
    except OSError:
        return a.resolve() == b.resolve()


def check_target(target, force=False, inputs=(), replaces=()):
    """Raise unless this command may write `target` (see the module docstring).
    inputs: the paths the command reads; replaces: the kinds its writer makes."""
    target = Path(target)
    for given in inputs:
        if given is not None and same_file(target, given):
            raise OverwriteRefused(f"{target} is an input of this command; ledl never "
                                   "writes over its inputs (choose another output)")
    try:
        mode = os.stat(target).st_mode
    except FileNotFoundError:
        return
    except OSError as exc:
        raise OverwriteRefused(f"{target}: cannot check it ({exc.strerror})") from None
    if not stat.S_ISREG(mode):
        raise OverwriteRefused(f"{target} is {what_is(mode)}; outputs are written as "
                               "regular files only")
    found = kind(target)
    if found is not None and found not in replaces:
        raise OverwriteRefused(f"{target} is {found}; this command never writes over one"
                               " (choose another output name)")
    check_writable(target, force)


def check_writable(target, force):
    if Path(target).exists() and not force:
        raise OutputExistsError(f"{target} exists (use --force to overwrite)")


def check_not_busy(path):
    """BusyError when another program holds `path` open for writing (an exclusive
    flock: HDF5's own file locking, ledl's writers)."""
    try:
        import fcntl
    except ImportError:  # Windows: an open file cannot be replaced there anyway
        return
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except OSError:
        return  # not there (yet), or unreadable: the write itself will say
    try:
        fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
    except OSError as exc:
        if exc.errno in (errno.EAGAIN, errno.EWOULDBLOCK, errno.EACCES):
            raise BusyError(f"{path} is open for writing in another program; close it "
                            "there and run again (nothing was changed)") from None
    finally:
        os.close(fd)  # closing drops the shared lock again


def disk_full(exc):
    """True for an OSError that means no space (or over the file size limit)."""
    if not isinstance(exc, OSError):
        return False
    return exc.errno in _FULL_ERRNOS or any(t in str(exc) for t in _FULL_TEXTS)


def full_error(target, existed):
    kept = "the old file is kept" if existed else "no file left behind"
    return DiskFullError(f"{target}: no space left on the device (or over the file size "
                         f"limit); nothing written, {kept}")


def space_for(target, nbytes):
    """DiskFullError before writing when the device holding `target` has less than
    `nbytes` (and a margin) free: a write that fails half-way costs more than asking."""
    folder = Path(target).parent
    while not folder.exists() and folder != folder.parent:
        folder = folder.parent
    try:
        free = shutil.disk_usage(folder).free
    except OSError:
        return
    if free < nbytes + SPACE_MARGIN:
        raise DiskFullError(f"{target}: {free} bytes free on the device, {nbytes} wanted "
                            f"for it (and {SPACE_MARGIN} spare); nothing written")
