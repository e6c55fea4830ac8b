"""The ledl exception family; the CLI turns these into one-line messages."""


class LedlError(Exception):
    """Base of every error ledl raises on purpose."""


class LinkError(LedlError):
    """The serial line failed: no reply in time, port cannot be opened, lost stream."""


class DeviceError(LedlError):
    """The logger answered ERROR (PROTOCOL.md error codes)."""

    def __init__(self, code, message="", command=None):
        self.code = code
        self.message = message
        self.command = command
        super().__init__(self._text())

    def _text(self):
        from .formats import ErrorCode, type_name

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


class CalibrationError(LedlError):
    """A calibration file, sheet or fit that cannot be used (docs/CALIBRATION.md)."""


class FitRefused(CalibrationError):
    """`ledl calibrate` refuses a fit (non-monotone, off the line, not steady, ...)."""


class BusyError(LedlError):
    """A port or a logger's folder is held by another program (one download at a time)."""
