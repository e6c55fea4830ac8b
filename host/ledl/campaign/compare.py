"""`ledl compare`: one manoeuvre type across flights -- its inputs and responses overlaid
on shared axes (time from each input's start, each channel as its change from the trim
before it), and the flights' configuration and calibration side by side.
"""
import dataclasses
from pathlib import Path

import numpy as np

from ..analysis.debrief.plots import channel_label, select
from ..analysis.figures import new_figure, unit_label
from ..analysis.flightdata import load_flight
from ..errors import LedlError
from .scan import manoeuvre_table, read_flight

BEFORE_S, AFTER_S = 5.0, 10.0     # s shown before each input and after its end
SIDE_WIDTH = 34                   # characters a column of the side-by-side text may take
LATERAL = (("yaw rate", ("gyro*@z",)), ("roll rate", ("gyro*@x",)), ("sideslip", ("beta",)),
           ("lateral accel", ("accel*@y",)), ("tail-boom side bending", ("tail_side",)))
LONGITUDINAL = (("pitch rate", ("gyro*@y",)), ("normal accel", ("accel*@z",)),
                ("angle of attack", ("alpha",)), ("airspeed", ("airspeed",)),
                ("tail-boom up bending", ("tail_up",)))
SIDE_BY_SIDE = (("logger", "logger_id"), ("flight", "number"), ("start", "start_time"),
                ("duration s", "duration_s"), ("trim speed m/s", "trim_speed"),
                ("powered", "powered"), ("launch", "launch"), ("mount", "mount"),
                ("tags", "tags"), ("firmware", "firmware"), ("calibration", "calibration"),
                ("notes", "notes"))


@dataclasses.dataclass
class Flown:
    path: Path
    fl: object                    # FlightData
    row: dict                     # the catalogue's flight row (scan.read_flight)
    windows: list                 # [(number, start, end, verdict)] of the type


def _windows(path, fl, kind):
    table = manoeuvre_table(path)
    if table:
        rows = zip(table["manoeuvre_type"], table["manoeuvre_start_time"],
                   table["manoeuvre_end_time"], table["manoeuvre_verdict"])
    else:                          # converted without the table: find and judge them now
        from ..analysis.manoeuvres.table import analyse

        rows = ((m.type, m.start, m.end, m.verdict) for m in analyse(fl))
    return [(i + 1, float(s), float(e), v) for i, (t, s, e, v) in enumerate(rows) if t == kind]


def gather(paths, kind):
    """[Flown] for the flight files; LedlError when none flew the type."""
    out = []
    for p in map(Path, paths):
        fl = load_flight(p)
        out.append(Flown(p, fl, read_flight(p, p.name).flight, _windows(p, fl, kind)))
    if not any(f.windows for f in out):
        raise LedlError(f"no {kind} in {', '.join(str(f.path) for f in out)}")
    return out


def _controls(kind):
    controls = [c for c in ("elevator", "rudder", "aileron") if kind.startswith(c)]
    return controls or (["rudder", "aileron"] if kind == "dutch_roll" else ["rudder"])


def panels(kind):
    """[(title, selectors)]: the type's controls, then the responses of its axis."""
    controls = _controls(kind)
    responses = LONGITUDINAL if controls == ["elevator"] else LATERAL
    return [(f"{c} input", (c,)) for c in controls] + list(responses)


def _segment(fl, name, start, end):
    t = fl.time
    sel = (t >= start - BEFORE_S) & (t <= end + AFTER_S)
    lead = (t >= start - BEFORE_S) & (t < start)
    x = fl.channels[name]
    trim = np.nanmean(x[lead]) if np.isfinite(x[lead]).any() else np.nanmean(x[sel])
    return t[sel] - start, x[sel] - trim


def figure(flown, kind):
    """The overlay: a panel per input and response, a colour per flight."""
    rows = panels(kind)
    fig = new_figure(11.0, 1.7 * len(rows) + 1.2)
    axes = fig.subplots(len(rows), 1, sharex=True, squeeze=False)[:, 0]
    colours = [f"C{i % 10}" for i in range(len(flown))]
    for ax, (title, sels) in zip(axes, rows):
        units = set()
        for f, colour in zip(flown, colours):
            for name in select(f.fl, sels):
                units.add(f.fl.units.get(name, "count"))
                for k, (number, start, end, verdict) in enumerate(f.windows):
                    t, y = _segment(f.fl, name, start, end)
                    label = f"{f.path.parent.name}/{f.path.name} #{number} ({verdict})" \
                        if ax is axes[0] and name in _controls(kind) else None
                    ax.plot(t, y, color=colour, lw=1.0, alpha=0.9 if k == 0 else 0.55,
                            label=label)
        unit = unit_label(units.pop()) if len(units) == 1 else "mixed units"
        ax.set_ylabel(f"{title}\nΔ [{unit}]", fontsize=8)
        ax.axvline(0.0, color="0.5", lw=0.8, ls=":")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, loc="upper right", ncol=2)
    axes[-1].set_xlabel("time from the input's start (s)")
    fig.suptitle(f"{kind.replace('_', ' ')} across {len(flown)} flights (change from the "
                 "trim before each input)", fontsize=10)
    return fig


def _cell(row, key):
    v = row.get(key)
    if key == "powered":
        return "?" if v is None else f"yes ({row.get('pedal_hz')} Hz)" if v else "no"
    if key == "tags":
        return v if v and v != "{}" else "-"
    if isinstance(v, float):
        return f"{v:.2f}"
    return "-" if v in (None, "") else str(v)


def side_by_side(flown, kind):
    """Text: the flights' configuration and calibration in columns, and the channels'
    units and calibrations of the panels drawn."""
    heads = [f"{f.path.parent.name}/{f.path.name}" for f in flown]
    rows = [(label, [_cell(f.row, key) for f in flown]) for label, key in SIDE_BY_SIDE]
    rows.append((f"{kind} (number: verdict)", [", ".join(f"#{n}: {v}" for n, _, _, v in
                                                       f.windows) or "none" for f in flown]))
    names = []
    for _, sels in panels(kind):
        for f in flown:
            names += [n for n in select(f.fl, sels) if n not in names]
    for name in names:
        rows.append((name, [f"{unit_label(f.fl.units.get(name, ''))} "
                            f"{f.fl.calibration_dates.get(name, '')[:10]}".strip()
                            if name in f.fl.channels else "-" for f in flown]))
        rows[-1] = (f"{channel_label(flown[0].fl, name)}", rows[-1][1])
    width = max(len(r[0]) for r in rows) + 2
    col = min(SIDE_WIDTH, max(len(c) for _, cells in rows for c in cells + heads)) + 2
    lines = [" " * width + "".join(h[-col + 2:].ljust(col) for h in heads)]
    for label, cells in rows:
        cut = [c if len(c) <= col - 2 else c[:col - 5] + "..." for c in cells]
        lines.append((label.ljust(width) + "".join(c.ljust(col) for c in cut)).rstrip())
    return "\n".join(lines)
