"""The ledl exception family and the exit status each one means; the CLI turns them into
one-line messages and `Exit` codes (docs/HOST.md "Exit codes"), nowhere else."""
import enum


class Exit(enum.IntEnum):
    """Every exit status of `ledl`, the one table (docs/HOST.md)."""
    OK = 0
    ERROR = 1               # bad input: a dump, a flight file, a format, an output exists
                            # or would overwrite an input, a dump, a flight file, ...
    USAGE = 2               # the command line itself (click's own code)
    LINK = 3                # port, timeouts, no logger on the port, pages left unread
    DEVICE = 4              # the logger refused, or is one this ledl cannot read
    ERASE_REFUSED = 5       # pages not verified on disk
    CALIBRATE_REFUSED = 6   # a channel's fit refused (the others are written)
    BUSY = 7                # the port, the logger's folder or a file held by another program
    DATA_LOST = 8           # damage cost data (everything recoverable is written)
    NO_GO = 9               # ledl preflight said NO-GO
    DISK_FULL = 10          # no space left (or the file size limit): nothing half-written
    INTERRUPTED = 130       # Ctrl-C


class LedlError(Exception):
    """Base of every error ledl raises on purpose."""
    exit = Exit.ERROR


class LinkError(LedlError):
    """The serial line failed: no reply in time, port cannot be opened, lost stream."""
    exit = Exit.LINK


class DeviceError(LedlError):
    """The logger answered ERROR (PROTOCOL.md error codes), or is one this ledl cannot
    read (code None: the message says why)."""
    exit = Exit.DEVICE

    def __init__(self, code=None, message="", command=None):
        self.code = code
        self.message = message
        self.command = command
        super().__init__(self._text())

    def _text(self):
        from .formats import ErrorCode, type_name

        if self.code is None:
            return self.message
        try:
            name = ErrorCode(self.code).name
        except ValueError:
            name = f"code {self.code}"
        where = f"{type_name(self.command)}: " if self.command is not None else ""
        detail = f" ({self.message})" if self.message else ""
        return f"{where}logger refused with {name}{detail}"


class FormatError(LedlError):
    """Bytes that do not follow docs/FORMAT.md or docs/PROTOCOL.md."""


class DumpError(LedlError):
    """A dump file that cannot be used (not a dump, wrong logger, unreadable)."""


class OutputExistsError(LedlError):
    """An output file is already there and overwriting was not asked for (force)."""


class OverwriteRefused(OutputExistsError):
    """An output would replace one of the command's inputs, a dump, a flight file, a
    calibration, an estimate or something that is not a regular file (store/guard.py):
    refused whatever --force says."""


class CalibrationError(LedlError):
    """A calibration file, sheet or fit that cannot be used (docs/CALIBRATION.md)."""


class FitRefused(CalibrationError):
    """`ledl calibrate` refuses a fit (non-monotone, off the line, not steady, ...)."""
    exit = Exit.CALIBRATE_REFUSED


class BusyError(LedlError):
    """A port, a logger's folder or a file is held by another program (one writer at a
    time)."""
    exit = Exit.BUSY


class DiskFullError(LedlError):
    """No space left on the device (or the file size limit) while writing a file: the
    file is left as it was before (the old one kept, no partial output)."""
    exit = Exit.DISK_FULL
