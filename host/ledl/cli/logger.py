"""Commands that talk to a logger: download, erase, start/stop/mark/clock, config, flash."""
import sys

import click

from ..errors import Exit
from ..vocab import BODY_AXES
from .campaign import catalogue_after
from .common import (_Failure, _annotate, _calibration, _client, baud_max_option, baud_option,
                     calibration_option, cli, port_option)
from .data import _print_convert, exit_if_lost


@cli.command()
@port_option
@baud_option
@click.option("--out", "-o", default=".", show_default=True, type=click.Path(file_okay=False),
              help="Output directory; files go to OUT/<logger-id>/.")
@click.option("--all", "everything", is_flag=True,
              help="Fetch every page, also those already verified in the dump.")
@click.option("--force", is_flag=True, help="Overwrite existing HDF5 and HEX outputs.")
@click.option("--chunk", default=0, type=click.IntRange(0, 4096),
              help="Bytes per data packet (0: a whole page).")
@click.option("--no-convert", is_flag=True, help="Only update the dump.")
@click.option("--trace", type=click.File("w"), help="Write a log of every packet to this file.")
@baud_max_option
@click.option("--patience", default=60.0, show_default=True, type=click.FloatRange(0),
              help="Seconds to wait for a silent line or a vanished port before giving up "
                   "on what is left (run again to fetch only that).")
@calibration_option
@click.option("--no-report", is_flag=True,
              help="Do not write the debrief report (OUT/<logger-id>/report/).")
def download(port, baud, out, everything, force, chunk, no_convert, trace, baud_max,
             patience, calibration, no_report):
    """Download new pages, convert them, write the debrief.

    Download new pages into the dump, convert it, and write the debrief report
    (OUT/<logger-id>/report/index.html).

    Only pages not yet verified on this PC are fetched; an interrupted download (cable,
    Ctrl-C, killed) run again continues where it stopped; pages a damaged dump lost
    are fetched again if the logger still has them. Exit 130 when interrupted, 3 when
    pages are left unread, 8 when the dump is damaged and data is lost for good.

    Example: ledl download --port /dev/ttyUSB0 --baud 9600 --out flights/
    """
    from ..transfer.download import download as run_download, report_lines

    cal = _calibration(calibration)  # a bad --calibration file stops before the download
    with _client(port, baud, trace) as client, _ProgressBar() as bar:
        report = run_download(client, out, everything=everything, chunk=chunk, progress=bar,
                              baud_max=baud_max or baud, patience=patience,
                              log=lambda m: click.echo(f"note: {m}", err=True))
    for line in report_lines(report):
        click.echo(line)
    if report.interrupted:
        raise _Failure(f"interrupted: {report.fetched} pages verified are in "
                       f"{report.dump_path}; run the same command to continue", Exit.INTERRUPTED)
    if not no_convert:
        from ..store.convert import UPDATE, convert

        check = _print_convert(convert(report.dump_path, force=force, existing=UPDATE,
                                       calibration=cal, annotate=_annotate()))
        pack = None
        if not no_report:
            from .report import write_report

            pack = write_report(report.dump_path.parent)
        catalogue_after(report.dump_path.parent)
    if report.unread or (report.planned and not report.config_read):
        raise _Failure(f"{len(report.unread)} pages not read; run download again", Exit.LINK)
    if not no_convert:
        from .report import exit_if_skipped

        exit_if_lost(check)
        if pack is not None:
            exit_if_skipped(pack)


class _ProgressBar:
    """tqdm on stderr, fed by the download's progress callback."""

    def __enter__(self):
        from tqdm import tqdm

        self.bar = tqdm(total=0, unit="B", unit_scale=True, file=sys.stderr, disable=None,
                        desc="download")
        return self

    def __call__(self, progress):
        self.bar.total = progress.total_bytes
        self.bar.n = progress.done_bytes
        self.bar.refresh()

    def __exit__(self, *exc):
        self.bar.close()


@cli.command()
@port_option
@baud_option
@click.option("--out", "-o", default=".", show_default=True, type=click.Path(file_okay=False),
              help="Where the downloads are (the dump OUT/<logger-id>/logger-<id>.dump).")
@click.option("--through", type=int, default=None,
              help="Erase only pages with seq up to this (default: all but a flight being "
                   "recorded).")
@click.option("--force", is_flag=True, help="Erase even pages not verified on disk.")
def erase(port, baud, out, through, force):
    """Free the logger's memory, only what the dump holds verified.

    Free the logger's memory, only if every page it frees is verified in the dump.

    Otherwise the pages that are not are listed and nothing is erased (exit 5);
    --force erases anyway. Uses the logger's guarded two-step erase.

    Example: ledl erase --port /dev/ttyUSB0 --out flights/
    """
    from .. import formats as f
    from ..transfer.erase import verified_erase

    with _client(port, baud) as client:
        r = verified_erase(client, out, force, f.ERASE_ALL if through is None else through)
    unverified = f" ({len(r.not_verified)} not verified, --force)" if r.not_verified else ""
    click.echo(f"logger {r.logger_id}: {r.erased} pages erased{unverified}")


def _simple(name, doc, action):
    @cli.command(name, help=doc)
    @port_option
    @baud_option
    def command(port, baud):
        with _client(port, baud) as client:
            click.echo(action(client))

    return command


@cli.command()
@port_option
@baud_option
@click.option("--no-clock", is_flag=True,
              help="Do not set the logger's clock to this PC's time first.")
def start(port, baud, no_clock):
    """Start a new flight (sets the logger's clock first).

    Start a new flight; sets the logger's clock first, so that the flight's header
    records its start time (UTC).

    Example: ledl start --port /dev/ttyUSB0
    """
    with _client(port, baud) as client:
        if not no_clock:
            client.set_clock()
        click.echo(f"recording flight {client.start()}")


_simple("clock", "Set the logger's clock to this PC's time (UTC).\n\n"
        "Example: ledl clock --port /dev/ttyUSB0",
        lambda c: (c.set_clock(), "clock set")[1])
_simple("stop", "Stop recording.\n\nExample: ledl stop --port /dev/ttyUSB0",
        lambda c: "stopped flight {} after {} frames".format(*c.stop()))
_simple("mark", "Put a pilot mark on the current frame.\n\nExample: ledl mark --port /dev/ttyUSB0",
        lambda c: "mark {1} at frame {0}".format(*c.mark()))


@cli.command()
@click.option("--port", "-p", required=True, envvar="LEDL_PORT",
              help="The board's USB serial port (its MicroPython REPL). Env: LEDL_PORT.")
@click.option("--logger-id", type=int, help="Logger id to configure (default: keep).")
@click.option("--config", "config_file", type=click.File("r"),
              help="JSON object of configuration changes (channels, ring, notes, ...).")
@click.option("--bundle", type=click.Path(file_okay=False),
              help="Firmware bundle (default: build/firmware from `make firmware`).")
def flash(port, logger_id, config_file, bundle):
    """Copy the firmware to a board, configure and reset it.

    Copy the firmware bundle to a board with mpremote, configure it and reset it.

    Example: ledl flash --port /dev/ttyACM0 --logger-id 7
    """
    import json

    from ..transfer import flash as fl

    config = json.load(config_file) if config_file else None
    fl.flash(port, logger_id, config, bundle or fl.BUNDLE,
             log=lambda m: click.echo(m, err=True))
    click.echo(f"flashed {port}; the board restarts into the logger")


def _axis(ctx, param, values):
    out = {}
    for item in values:
        name, sep, axis = item.partition("=")
        if not sep or axis not in (*BODY_AXES, "none"):
            raise click.BadParameter(f"{item!r}: use CHANNEL=x|y|z|none")
        out[name] = None if axis == "none" else axis
    return out


@cli.command()
@port_option
@baud_option
@click.option("--axis", "axes", multiple=True, callback=_axis, metavar="CHANNEL=AXIS",
              help="Body axis a rotatable gyro or accelerometer measures (x, y, z or none),"
                   " e.g. --axis gyro1=y; repeatable.")
@click.option("--ring/--stop-when-full", default=None,
              help="Overwrite the oldest pages when full, or stop recording.")
@click.option("--encoding", type=click.Choice(["arice", "rice", "plain"]),
              help="Data pages: arice (adaptive compression, the default), rice "
                   "(the older compression) or plain 16-bit.")
@click.option("--notes", help="Free text copied into every new flight's header.")
@click.option("--logger-id", type=click.IntRange(0, 0xFFFFFFFF))
@click.option("--commit-frames", type=click.IntRange(1, 60),
              help="Frames between commits: at most this many are lost at a power cut.")
def config(port, baud, axes, ring, encoding, notes, logger_id, commit_frames):
    """Show or change the logger's configuration.

    Show the logger's configuration, or change it (not while recording).

    Example: ledl config --port /dev/ttyUSB0 --axis gyro1=y --axis accel1=z --notes "towed glide"
    """
    import json

    with _client(port, baud) as client:
        current = client.get_config()
        changes = {k: v for k, v in (("ring", ring), ("encoding", encoding), ("notes", notes),
                                     ("logger_id", logger_id),
                                     ("commit_frames", commit_frames)) if v is not None}
        if axes:
            names = [ch["name"] for ch in current["channels"]]
            unknown = sorted(set(axes) - set(names))
            if unknown:
                raise _Failure(f"no channel named {', '.join(unknown)} "
                               f"(channels: {', '.join(names)})", Exit.USAGE)
            changes["channels"] = [{"axis": axes[n]} if n in axes else None for n in names]
        if changes:
            current = client.set_config(changes)
    click.echo(json.dumps(current, indent=1))
