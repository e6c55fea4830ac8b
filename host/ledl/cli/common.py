"""What every command shares: the group with its error edge, the common options, and
opening a logger."""
import contextlib
import logging
import math
import os
import stat
import sys
import warnings

import click

from ..errors import Exit, LedlError


class _Failure(click.ClickException):
    """A one-line message and an `Exit` status, raised by the commands themselves."""

    def __init__(self, message, exit_code=Exit.ERROR):
        super().__init__(message)
        self.exit_code = exit_code


class _Group(click.Group):
    """Turns library errors into one-line messages at the edge, and offers the commands
    other installed packages declare under the `ledl.commands` entry points (the
    simulator's `ledl sim`), loaded only when asked for."""

    def _plugins(self):
        from importlib.metadata import entry_points

        return {ep.name: ep for ep in entry_points(group="ledl.commands")
                if ep.name not in self.commands}

    def list_commands(self, ctx):
        return sorted(set(super().list_commands(ctx)) | set(self._plugins()))

    def get_command(self, ctx, name):
        command = super().get_command(ctx, name)
        plugin = None if command else self._plugins().get(name)
        if plugin is not None:
            try:
                command = plugin.load()
            except ImportError:
                return None  # a plugin that cannot be imported is simply not offered
        return command

    def invoke(self, ctx):
        with _quiet():
            try:
                return super().invoke(ctx)
            except LedlError as exc:
                raise _Failure(str(exc), exc.exit) from None
            except OSError as exc:
                raise _os_failure(exc) from None
            except KeyboardInterrupt:
                raise _Failure("interrupted", Exit.INTERRUPTED) from None
            except MemoryError:
                raise _Failure("out of memory (is an input far larger than a flight?)") \
                    from None
            except (click.ClickException, click.exceptions.Exit, click.Abort):
                raise
            except Exception as exc:  # a bug: still one line, the traceback on demand
                if os.environ.get("LEDL_DEBUG"):
                    raise
                raise _Failure(f"internal error: {type(exc).__name__}: {exc} (a ledl bug; "
                               "LEDL_DEBUG=1 shows the traceback)", Exit.ERROR) from None


def _os_failure(exc):
    from ..store import guard

    where = f"{exc.filename}: " if exc.filename else ""
    if guard.disk_full(exc):
        return _Failure(f"{where}no space left on the device (or over the file size "
                        "limit)", Exit.DISK_FULL)
    return _Failure(f"{where}{exc.strerror or exc}")


@contextlib.contextmanager
def _quiet():
    """numpy's and matplotlib's warnings are for developers, not for the terminal of
    someone converting a flight: hidden unless Python was asked for them (-W or
    PYTHONWARNINGS)."""
    if sys.warnoptions or os.environ.get("PYTHONWARNINGS"):
        yield
        return
    mpl = logging.getLogger("matplotlib")
    level = mpl.level
    mpl.setLevel(logging.ERROR)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            yield
    finally:
        mpl.setLevel(level)


class InputPath(click.Path):
    """click.Path that also refuses FIFOs, devices and sockets: reading one would hang
    (a FIFO) or fill the memory (/dev/zero)."""

    def convert(self, value, param, ctx):
        from ..store.guard import what_is

        value = super().convert(value, param, ctx)
        try:
            mode = os.stat(value).st_mode
        except OSError:
            return value  # not there: click.Path(exists=...) has had its say
        if not (stat.S_ISREG(mode) or stat.S_ISDIR(mode)):
            self.fail(f"{value!r} is {what_is(mode)}, not a file: ledl reads regular "
                      "files only", param, ctx)
        return value


port_option = click.option("--port", "-p", required=True, envvar="LEDL_PORT",
                           help="Serial port or pyserial URL (/dev/ttyUSB0, socket://h:p, "
                                "spy:///dev/ttyUSB0). Env: LEDL_PORT.")
baud_option = click.option("--baud", "-b", default=9600, show_default=True, type=int,
                           help="Line speed in bits/s.")
baud_max_option = click.option(
    "--baud-max", type=int, metavar="BAUD",
    help="Switch to the fastest speed up to this that both ends offer (checked, and back "
         "to --baud if it misbehaves), e.g. 115200. Default: stay at --baud.")


calibration_option = click.option(
    "--calibration", type=InputPath(dir_okay=False), metavar="FILE",
    help="Calibration file to convert with (default: calibration.toml in the logger's "
         "folder, when there is one). See docs/CALIBRATION.md.")


def _calibration(path):
    """The look-up store.convert uses for each flight's calibration."""
    from ..analysis.calibration.convert import finder

    return finder(path)


def _annotate():
    """What store.convert calls on each flight file it writes: the manoeuvre table."""
    from ..analysis.manoeuvres.table import annotate

    return annotate


def _client(port, baud, trace=None):
    from ..link.client import Client
    from ..link.port import TraceLog

    return Client.open(port, baud, TraceLog(trace) if trace else None)


@click.group(cls=_Group, context_settings=dict(help_option_names=["-h", "--help"]))
@click.version_option(package_name="ledl")
def cli():
    """ledl: download, convert and inspect flight-test data logger memories.

    Example: ledl download --port /dev/ttyUSB0 --out flights/
    """


def parse_window(text):
    """--window START:END (s) as (start, end), or None; a click usage error otherwise."""
    if text is None:
        return None
    a, sep, b = text.partition(":")
    try:
        start, end = float(a), float(b)
    except ValueError:
        raise click.BadParameter("START:END in seconds, e.g. 12.5:30") from None
    if not (math.isfinite(start) and math.isfinite(end)):
        raise click.BadParameter("START and END must be finite numbers of seconds")
    if not sep or end <= start:
        raise click.BadParameter("START:END with END after START")
    return start, end
