"""What every command shares: the group with its error edge, the common options, and
opening a logger."""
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
        try:
            return super().invoke(ctx)
        except LedlError as exc:
            raise _Failure(str(exc), exc.exit) from None
        except OSError as exc:
            where = f"{exc.filename}: " if exc.filename else ""
            raise _Failure(f"{where}{exc.strerror or exc}") from None
        except KeyboardInterrupt:
            raise _Failure("interrupted", Exit.INTERRUPTED) from None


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
    "--calibration", type=click.Path(dir_okay=False), metavar="FILE",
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
