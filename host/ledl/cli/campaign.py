"""The campaign across flights (docs/CAMPAIGN.md): catalog, tag, campaign, find, compare;
and `catalogue_after`, the hook download/convert/estimate/report call after their job."""
import json
import sys
from pathlib import Path

import click

from ..errors import Exit, LedlError
from .common import _Failure, cli


def catalogue_after(*paths):
    """Bring the catalogue of the campaign folder the paths belong to up to date (the
    hook after a download, convert, estimate or report). A catalogue that cannot be
    updated is a warning: the job itself is done and its files are the truth."""
    import sqlite3

    from ..campaign.catalogue import root_of, update

    roots = sorted({root_of(p) for p in paths if p})
    for root in roots:
        try:
            report = update(root)
        except (LedlError, OSError, sqlite3.Error) as exc:
            click.echo(f"warning: campaign catalogue not updated: {exc}", err=True)
            continue
        for note in report.notes:
            click.echo(f"note: {note}", err=True)
        for path, problem in report.skipped:
            click.echo(f"warning: catalogue skipped {path}: {problem}", err=True)


def _folder(out):
    p = Path(out)
    if not p.is_dir():
        raise _Failure(f"{out}: no such folder", Exit.USAGE)
    return p


@cli.command("catalog")
@click.argument("out", type=click.Path(file_okay=False))
@click.option("--rebuild", is_flag=True, help="Make it again from the files alone.")
def catalog(out, rebuild):
    """Index every flight under OUT in OUT/campaign.sqlite.

    Index every flight, manoeuvre, verdict and estimate under OUT in OUT/campaign.sqlite
    (SQLite: open it with sqlite3 or datasette). Only files changed since the last
    update are read; --rebuild makes it again from the files alone. Damaged files are
    listed and skipped.

    Example: ledl catalog flights/ --rebuild
    """
    from ..campaign import catalogue

    root = _folder(out)
    report = catalogue.rebuild(root) if rebuild else catalogue.update(root)
    for note in report.notes:
        click.echo(f"note: {note}", err=True)
    for path, problem in report.skipped:
        click.echo(f"warning: skipped {path}: {problem}", err=True)
    click.echo(report.summary())


@cli.command("tag")
@click.argument("flight", type=click.Path(exists=True, dir_okay=False))
@click.argument("tags", nargs=-1)
@click.option("--remove", "remove", multiple=True, metavar="KEY", help="Remove this tag.")
def tag(flight, tags, remove):
    """Tag a flight with what no sensor shows (liftwire=short).

    Put KEY=VALUE tags into the flight file (and the catalogue): what no sensor shows,
    e.g. the lift-wire configuration. Without tags, shows the flight's tags.

    Example: ledl tag flights/7/flight-003.h5 liftwire=short ballast=2kg
    """
    import h5py

    from ..campaign import tags as flight_tags

    new = flight_tags.parse_tags(tags)
    try:
        with h5py.File(flight, "r") as h5:
            have = flight_tags.read_tags(dict(h5.attrs))
    except OSError as exc:
        raise _Failure(f"{flight}: not an HDF5 file ({exc})") from None
    merged = {k: v for k, v in {**have, **new}.items() if k not in set(remove)}
    if merged != have:
        flight_tags.write_tags(flight, merged)
        catalogue_after(flight)
    click.echo(f"{flight}: " + (", ".join(f"{k}={v}" for k, v in merged.items()) or "no tags"))


@cli.command("campaign")
@click.argument("out", type=click.Path(file_okay=False))
@click.option("--init", "init", is_flag=True,
              help="Write the seed's Table 5 as the test card OUT/testplan.toml.")
@click.option("--force", is_flag=True, help="With --init: replace an existing test card.")
@click.option("--json", "json_path", type=click.Path(dir_okay=False),
              help="Also write the campaign as JSON here ('-': standard output).")
@click.option("--model", default="lag", show_default=True,
              help="Which estimates to roll up (ledl estimate --model).")
def campaign(out, init, force, json_path, model):
    """Test-card coverage, what to re-fly, Table 6 across flights.

    Write OUT/campaign/index.html: the test card's coverage (Table 5's layout, each
    point's status derived from the manoeuvres flown and their verdicts), what to fly
    again, Table 6 across flights (inverse-variance means, scatter against the bounds),
    each derivative against trim airspeed, and every flight linked to its debrief.

    Example: ledl campaign flights/ --init
    """
    from ..campaign import catalogue, page, summary, testplan
    from ..store import atomic, guard
    from ..store.atomic import atomic_path

    root = _folder(out)
    if init:
        atomic.write_text(root / testplan.FILE_NAME, testplan.table5_text(), force,
                          replaces=(guard.TOML,))  # the test card is TOML: ours to replace
        click.echo(f"test card: {root / testplan.FILE_NAME} (seed Table 5)")
    plan = testplan.load(root)
    if plan is None:
        click.echo(f"note: no {testplan.FILE_NAME} in {root}: using the seed's Table 5 "
                   "(ledl campaign OUT --init writes it to edit)", err=True)
        plan = testplan.default_plan()
    db, report = catalogue.open_catalogue(root)
    for path, problem in report.skipped:
        click.echo(f"warning: skipped {path}: {problem}", err=True)
    try:
        s = summary.summarise(db, plan, model)
    finally:
        db.close()
    index = page.render(root, s, root / "campaign")
    counts = ", ".join(f"{n} {st}" for st, n in s.counts().items() if n)
    click.echo(f"{len(s.flights)} flights, {len(s.manoeuvres)} manoeuvres; test points: "
               f"{counts}")
    if json_path:
        text = json.dumps(s.to_json(), indent=1) + "\n"
        if json_path == "-":
            sys.stdout.write(text)
        else:
            with atomic_path(json_path, force=True) as tmp:
                tmp.write_text(text, encoding="utf-8")
            click.echo(f"json: {json_path}")
    click.echo(f"campaign page: {index}")


def _speed(ctx, param, text):
    if text is None:
        return None
    lo, sep, hi = text.partition(":")
    try:
        low, high = float(lo), float(hi)
    except ValueError:
        raise click.BadParameter("LO:HI in m/s, e.g. 6.2:7.2") from None
    if not sep or high < low:
        raise click.BadParameter("LO:HI with HI not below LO")
    return low, high


FIND_COLUMNS = ("flight", "number", "type", "start", "end", "verdict", "trim_speed",
                "inputs", "reasons")


@cli.command("find")
@click.argument("out", type=click.Path(file_okay=False))
@click.option("--type", "kind", help="Manoeuvre type, e.g. rudder_doublet.")
@click.option("--verdict", type=click.Choice(["estimation", "qualitative", "refly"]))
@click.option("--speed", callback=_speed, metavar="LO:HI", help="Trim airspeed band, m/s.")
@click.option("--tag", "tags", multiple=True, metavar="KEY=VALUE", help="Flights with this tag.")
@click.option("--json", "as_json", is_flag=True, help="JSON on standard output.")
@click.option("--csv", "as_csv", is_flag=True, help="CSV on standard output.")
def find(out, kind, verdict, speed, tags, as_json, as_csv):
    """Find manoeuvres across the campaign.

    Manoeuvres across every flight of the catalogue OUT/campaign.sqlite in one call
    (updated first when files changed).

    Example: ledl find flights/ --type rudder_doublet --verdict estimation --speed 6.2:7.2
    """
    from ..campaign import catalogue, summary, tags as flight_tags

    root = _folder(out)
    wanted = flight_tags.parse_tags(tags)
    db, _ = catalogue.open_catalogue(root)
    try:
        rows = summary.find(db, kind, verdict, speed, wanted)
    finally:
        db.close()
    rows = [{k: r[k] for k in FIND_COLUMNS} for r in rows]
    if as_json:
        click.echo(json.dumps(rows, indent=1))
    elif as_csv:
        import csv

        w = csv.DictWriter(sys.stdout, fieldnames=FIND_COLUMNS, lineterminator="\n")
        w.writeheader()
        w.writerows(rows)
    else:
        for r in rows:
            speed_text = "-" if r["trim_speed"] is None else f"{r['trim_speed']:.2f} m/s"
            click.echo(f"{r['flight']} #{r['number']:<3} {r['type']:<17} {r['start']:7.1f}-"
                       f"{r['end']:7.1f} s  {speed_text:>9}  {r['verdict']:<11} "
                       f"{r['reasons']}".rstrip())
        click.echo(f"{len(rows)} manoeuvres")


@cli.command("compare")
@click.argument("flights", nargs=-1, required=True, type=click.Path(exists=True, dir_okay=False))
@click.option("--type", "kind", required=True, help="Manoeuvre type, e.g. rudder_doublet.")
@click.option("--out", "-o", "out", type=click.Path(dir_okay=False),
              help="Figure file (.png, .svg, .pdf); default compare-TYPE.png here.")
def compare(flights, kind, out):
    """One manoeuvre type across flights, side by side.

    Overlay one manoeuvre type across flights (inputs and responses on shared axes,
    time from each input's start, change from the trim before it) and print the
    flights' configuration and calibration side by side.

    Example: ledl compare flights/7/flight-003.h5 flights/7/flight-009.h5 --type rudder_doublet
    """
    from ..analysis.figures import save, style
    from ..campaign import compare as cmp

    flown = cmp.gather(flights, kind)
    target = Path(out) if out else Path(f"compare-{kind}.png")
    with style():
        save(cmp.figure(flown, kind), target)
    click.echo(cmp.side_by_side(flown, kind))
    click.echo(f"figure: {target}")
