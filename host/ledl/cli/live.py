"""`ledl monitor` and `ledl preflight`: thin click commands over ledl.live.

Registered on the group by importing this module (cli/__init__.py).
"""
from pathlib import Path

import click

from ..errors import Exit
from .common import InputPath, baud_option, cli, port_option



def _open(port, baud, rate):
    from ..link.port import Link
    from ..live.stream import open_stream

    link = Link.open(port, baud)
    try:
        return (link, *open_stream(link, rate))
    except BaseException:
        link.close()
        raise


@cli.command()
@port_option
@baud_option
@click.option("--rate", default=20, show_default=True, type=click.Choice(["1", "2", "4", "5",
              "10", "20"]), help="Frames a second the logger streams.")
@click.option("--calibration", type=InputPath(exists=True),
              help="Calibration file, or a logger folder (OUT/<logger-id>/) holding "
                   "calibration.toml. Default: ./<logger-id>/calibration.toml if there.")
def monitor(port, baud, rate, calibration):
    """Live view of every channel and its health.

    Live view of every channel: value, min/max, the last seconds, health.

    Keys: m mark, s start/stop recording, q quit.

    Example: ledl monitor --port /dev/ttyUSB0
    """
    from rich.console import Console

    from ..live import monitor as mon
    from ..live import units

    link, stream, identity, config = _open(port, baud, int(rate))
    try:
        names = [c["name"] for c in config["channels"]]
        where = calibration or Path(str(identity.logger_id))
        conv = units.load(where, identity.logger_id, names)
        mon.run(stream, identity, config, conv, Console())
    finally:
        stream.close()
        link.close()


def _set_notes(link, notes):
    """SET_CONFIG {"notes": ...}; its CONFIG reply is ~1.4 KB (1.5 s at 9600)."""
    import json

    from .. import formats as f

    body = json.dumps({"notes": notes}, separators=(",", ":")).encode()
    link.command(f.Cmd.SET_CONFIG, body, (f.Reply.CONFIG,), 4096, 1)


def _write_record(record, json_path, out_dir):
    if json_path:
        jp = Path(json_path)
    else:  # beside the logger's downloads: OUT/<logger-id>/ (as `ledl download`)
        jp = Path(out_dir) / str(record.logger_id) / f"{record.id}.json"
    jp.parent.mkdir(parents=True, exist_ok=True)
    tp = jp.with_suffix(".txt")
    from ..store.atomic import atomic_path

    for path, text in ((jp, record.to_json() + "\n"), (tp, record.to_text())):
        with atomic_path(path, force=True) as tmp:
            tmp.write_text(text, encoding="utf-8")
    return jp, tp


@cli.command()
@port_option
@baud_option
@click.option("--json", "json_path", type=click.Path(dir_okay=False),
              help="Write the record as JSON here (and as text beside it, .txt).")
@click.option("--out", "-o", "out_dir", default=".", show_default=True,
              type=click.Path(file_okay=False),
              help="Without --json the record goes to OUT/<logger-id>/PF-<logger>-<time>.json "
                   "and .txt, beside the logger's downloads.")
@click.option("--flight-minutes", default=15.0, show_default=True, type=click.FloatRange(0),
              help="Planned flight length: memory must hold it.")
@click.option("--rest-seconds", default=10.0, show_default=True,
              type=click.FloatRange(4, 600), help="How long the channels are watched at rest.")
@click.option("--min-span", default=1000.0, show_default=True, type=click.FloatRange(1),
              help="A control's full travel, peak to peak, ADC counts.")
@click.option("--control-timeout", default=60.0, show_default=True,
              type=click.FloatRange(1), help="Seconds to wait for each control's movement.")
@click.option("--skip-controls", is_flag=True, help="No guided control checks.")
@click.option("--set-clock/--no-set-clock", default=True, show_default=True,
              help="Set the logger's clock from this computer when unset or off by > 2 s.")
@click.option("--notes/--no-notes", default=True, show_default=True,
              help="Put the record's id into the logger's notes (the next flight's header).")
def preflight(port, baud, json_path, out_dir, flight_minutes, rest_seconds, min_span,
              control_timeout, skip_controls, set_clock, notes):
    """Pre-flight checklist with GO / NO-GO.

    Pre-flight checklist with GO / NO-GO: logger, every channel at rest, controls.

    Exit status 0 on GO, 9 on NO-GO (each failing channel on its own line), 3/4 when the
    logger cannot be reached or refuses.

    Example: ledl preflight --port /dev/ttyUSB0 --json preflight.json
    """
    from ..errors import LedlError
    from ..live import preflight as pf

    spec = pf.Spec(rest_s=rest_seconds, flight_minutes=flight_minutes,
                   min_span_counts=min_span, control_timeout_s=control_timeout,
                   controls=() if skip_controls else pf.CONTROLS, set_clock=set_clock)
    link, stream, identity, config = _open(port, baud, 20)
    try:
        record = pf.run(stream, identity, config, spec,
                        say=lambda s: click.echo(s, err=True))
    finally:
        stream.close()
    try:
        if notes:
            new = pf.notes_with_record(config.get("notes", ""), record)
            try:
                _set_notes(link, new)
                record.notes.append(f"logger notes now: {new}")
            except LedlError as exc:  # recording (BUSY), or the line: the record stands
                record.notes.append(f"notes not set ({exc})")
    finally:
        link.close()
    jp, tp = _write_record(record, json_path, out_dir)
    for item in record.items:
        reasons = "; ".join(item.reasons())
        click.echo(f"{item.flag.name:13} {item.name:10} {reasons}".rstrip())
    click.echo(f"record: {jp} and {tp}")
    if record.go:
        click.echo("GO")
        return
    click.echo("NO-GO")
    for item in record.failing():
        fails = "; ".join(f"{r.test}: {r.text}" for r in item.results
                          if r.flag == pf.Flag.FAIL)
        click.echo(f"{item.name}: {fails}")
    click.get_current_context().exit(Exit.NO_GO)
