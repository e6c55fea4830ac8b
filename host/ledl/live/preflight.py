"""`ledl preflight`: a checklist over the LIVE stream with an overall GO / NO-GO.

1. The logger: battery, clock set (set from the host if it is not), memory free for
   the planned flight at the current compression, frames dropped while sampling.
2. Every channel at rest for `rest_s`: flat line (stuck), saturated, noise above the
   rest spec, spikes, drift; the 2.5 V reference within tolerance.
3. Guided control checks, one control after the other ("rudder full left … full
   right"): the channel must move by about its full span, the right way first, come
   back to centre, and nothing else may move with it.

The judging is checks.py's pure functions over the frames; this module sequences them,
talks through a `LiveStream` and a `say` callable, and builds the `Record` (JSON and
text) whose id the next flight's header notes can carry.
"""
import json
import time
from dataclasses import asdict, dataclass, field

import numpy as np

from .. import formats as f
from ..errors import LedlError
from . import checks as ck
from .checks import Flag

VREF_NOMINAL_COUNTS = 2.5 / 3.3 * 4096  # the 2.5 V reference on a 3.3 V-referenced ADC


@dataclass
class Control:
    channel: str
    prompt: str
    sign: int  # sign of the count change on the first command (docs/FLIGHTMODEL.md)


# docs/FLIGHTMODEL.md: positive rudder is trailing edge left, positive elevator nose
# down, positive aileron rolls right; a position sensor's counts grow with the positive.
CONTROLS = (Control("rudder", "rudder full left … full right, then centre", +1),
            Control("elevator", "elevator up … down, then centre", -1),
            Control("aileron", "aileron left … right, then centre", -1))


@dataclass
class Spec:
    """What the checklist expects; every field has a command-line option or a default
    suited to the logger's sensors (docs/HOST.md "ledl preflight")."""

    rest_s: float = 10.0
    flight_minutes: float = 15.0
    noise_counts: float = 3.0  # rms at rest, after the logger's filter
    noise_overrides: dict = field(default_factory=lambda: {"spare": 5.0})
    min_span_counts: float = 1000.0  # a control's full travel, peak to peak
    control_timeout_s: float = 60.0
    vref_channel: str = "vref"
    vref_nominal: float = VREF_NOMINAL_COUNTS
    vref_tolerance: float = 0.01 * VREF_NOMINAL_COUNTS  # 1 %: 31 counts
    battery_fail_mv: int = 3500
    battery_suspect_mv: int = 3700
    controls: tuple = CONTROLS
    set_clock: bool = True


@dataclass
class Item:
    """One line of the checklist: a logger item or a channel with its test results."""

    name: str
    kind: str  # "logger", "channel" or "control"
    flag: Flag
    results: list

    def reasons(self):
        return [r.text for r in self.results if r.flag >= Flag.SUSPECT]


@dataclass
class Record:
    id: str
    logger_id: int
    time_utc: str
    go: bool
    items: list
    notes: list = field(default_factory=list)

    def failing(self):
        return [i for i in self.items if i.flag == Flag.FAIL]

    def to_dict(self):
        def item(i):
            d = asdict(i)
            d["flag"] = i.flag.name
            d["results"] = [dict(asdict(r), flag=r.flag.name) for r in i.results]
            return d
        return {"id": self.id, "logger_id": self.logger_id, "time_utc": self.time_utc,
                "verdict": "GO" if self.go else "NO-GO", "items": [item(i) for i in self.items],
                "notes": self.notes}

    def to_json(self):
        return json.dumps(self.to_dict(), indent=1, default=float)

    def to_text(self):
        lines = [f"ledl preflight {self.id}  logger {self.logger_id:#010x}  {self.time_utc}"]
        for i in self.items:
            lines.append(f"{i.flag.name:13} {i.kind:8} {i.name}")
            for r in i.results:
                lines.append(f"{'':13} {r.flag.name:13} {r.test}: {r.text}")
        lines += [f"note: {n}" for n in self.notes]
        lines.append("verdict: " + ("GO" if self.go else "NO-GO"))
        return "\n".join(lines) + "\n"


def _item(name, kind, results):
    return Item(name, kind, ck.worst(results), results)


# --- the logger's own items (pure) ------------------------------------------------------
def battery_item(battery_mv, spec):
    if not battery_mv:
        r = ck.Result("battery", Flag.NOT_EVALUATED, 0.0, "this board does not measure it")
    else:
        flag = Flag.FAIL if battery_mv < spec.battery_fail_mv else \
            Flag.SUSPECT if battery_mv < spec.battery_suspect_mv else Flag.GOOD
        r = ck.Result("battery", flag, float(battery_mv),
                      f"{battery_mv / 1000:.2f} V (at least {spec.battery_fail_mv / 1000:.2f} V)")
    return _item("battery", "logger", [r])


def clock_item(status, host_unix_s, was_set_by_us):
    if was_set_by_us:
        return _item("clock", "logger", [ck.Result("clock", Flag.GOOD, 0.0,
                                                   "set from this computer's clock")])
    if not status.clock_set:
        return _item("clock", "logger", [ck.Result("clock", Flag.FAIL, 0.0,
                                                   "not set: run `ledl clock`")])
    off = status.clock_ms / 1000 - host_unix_s
    flag = Flag.GOOD if abs(off) < 2 else Flag.SUSPECT
    return _item("clock", "logger", [ck.Result("clock", flag, off,
                                               f"set, {off:+.1f} s from this computer")])


def frames_per_page_estimate(flights, config, n_channels):
    """Frames a data page holds at the logger's current compression: from the earlier
    flights in memory (frames per data page), else from the encoding."""
    pages = sum(max(0, e.n_pages - 1) for e in flights)  # less each flight's header page
    frames = sum(e.frames for e in flights)
    plain = f.frames_per_page(n_channels)
    if pages >= 5 and frames:
        return frames / pages, "as the flights in memory"
    if config.get("encoding", "plain") == "rice":
        return 2 * plain, "compressed, assumed 2x (no flight in memory to measure)"
    return plain, "plain pages"


def memory_item(status, flights, config, n_channels, spec):
    per_page, how = frames_per_page_estimate(flights, config, n_channels)
    minutes = status.pages_free * per_page / f.LIVE_FRAME_RATE / 60
    enough = minutes >= spec.flight_minutes
    text = f"{minutes:.0f} min free ({how}) for a {spec.flight_minutes:g} min flight"
    if enough:
        flag = Flag.GOOD
    elif status.ring:
        flag, text = Flag.SUSPECT, text + ": the oldest flights will be overwritten"
    else:
        flag, text = Flag.FAIL, text + ": recording stops when full"
    return _item("memory", "logger", [ck.Result("memory", flag, minutes, text)])


# --- channels at rest (pure) ------------------------------------------------------------
def channel_items(values, index, gaps, names, spec, decim=1, controls=()):
    """The rest checks of every channel over one window of frames (counts)."""
    items = [_item("sampling", "logger", [ck.frame_drops(gaps, index, decim)])]
    fs = f.LIVE_FRAME_RATE / decim
    moved = {c.channel for c in controls}
    for c, name in enumerate(names):
        x = values[:, c].astype(float)
        spec_noise = spec.noise_overrides.get(name, spec.noise_counts)
        res = [ck.saturated(x, fs), ck.noise(x, spec_noise, index=index),
               ck.spikes(x, index=index)]
        if name == spec.vref_channel:
            res.append(ck.within_tolerance(x, spec.vref_nominal, spec.vref_tolerance))
            res.append(ck.drift(x, fs, index=index))  # a reference is steady: no drift
            # nearly flat by design (0.1 count of noise after the filter), but its true
            # level falls between two counts: a whole window on one value is stuck
            res.append(ck.flat_line(x, fs, suspect_s=min(8.0, 0.8 * len(x) / fs),
                                    fail_s=min(8.0, 0.8 * len(x) / fs)))
        else:
            res.append(ck.flat_line(x, fs))
            res.append(ck.still_drift(x, fs, index=index) if name in moved
                       else ck.drift(x, fs, index=index))
        items.append(_item(name, "channel", res))
    return items


# --- the run (I/O: the stream, the clock, the person) ---------------------------------
def _epoch_frames(stream, since):
    snap = stream.buffer.snapshot().since(since)
    if len(snap):
        last = snap.epoch[-1]
        keep = snap.epoch == last
        return snap.values[keep], snap.index[keep], snap.gaps[keep]
    return snap.values, snap.index, snap.gaps


def _wait_frames(stream, since, seconds, fs, deadline):
    """Frames of the current epoch since `since` once there are `seconds` of them."""
    need = int(seconds * fs)
    while True:
        stream.check()
        values, index, gaps = _epoch_frames(stream, since)
        if len(index) and (index[-1] - index[0]) >= need * stream.buffer.decim - 1:
            return values, index, gaps
        if time.monotonic() > deadline:
            raise LedlError(f"LIVE: only {len(index)} frames in {seconds:g} s "
                            "(is the logger streaming?)")
        time.sleep(0.1)


def guided_control(stream, names, control, spec, rest_noise, say, poll_s=0.25):
    """Prompt for one control and judge its movement; returns an Item."""
    if control.channel not in names:
        return _item(control.channel, "control", [ck.Result(
            "moves", Flag.NOT_EVALUATED, 0.0, "no channel of that name")])
    c = names.index(control.channel)
    say(f"CONTROL CHECK: {control.prompt}")
    t0 = time.monotonic()
    fs = f.LIVE_FRAME_RATE / stream.buffer.decim
    others_moved = set()
    while True:
        stream.check()
        values, _index, _gaps = _epoch_frames(stream, t0)
        x = values[:, c].astype(float)
        move = ck.find_movement(x, spec.min_span_counts, fs) if len(x) else None
        if move is not None:
            others = {n: values[:, k] for k, n in enumerate(names) if k != c}
            res = ck.control_check(x, others, move, spec.min_span_counts, control.sign,
                                   other_noise=rest_noise)
            return _item(control.channel, "control", res)
        for k, n in enumerate(names):  # a control that moves instead: say so once
            if k != c and n not in others_moved and len(values) and \
                    np.ptp(values[:, k]) > spec.min_span_counts * 0.6:
                others_moved.add(n)
                say(f"  {n} moves, waiting for {control.channel}")
        if time.monotonic() - t0 > spec.control_timeout_s:
            text = f"did not move through its span in {spec.control_timeout_s:g} s"
            if others_moved:
                text += f" ({', '.join(sorted(others_moved))} moved: swapped connector?)"
            return _item(control.channel, "control", [ck.Result("moves", Flag.FAIL, 0.0,
                                                                text)])
        time.sleep(poll_s)


def run(stream, identity, config, spec=None, say=print, now=time.time):
    """The whole checklist over a started LiveStream; returns a Record."""
    spec = spec or Spec()
    names = [ch["name"] for ch in config["channels"]]
    items = []
    status = stream.status()
    set_by_us = False
    if spec.set_clock and (not status.clock_set or
                           abs(status.clock_ms / 1000 - now()) > 2):
        stream.call(f.Cmd.SET_CLOCK, f.SetClockArgs.build(dict(unix_ms=round(now() * 1000))))
        set_by_us = True
        status = stream.status()
    flights = _flights(stream)
    items.append(battery_item(stream.battery_mv, spec))
    items.append(clock_item(status, now(), set_by_us))
    items.append(memory_item(status, flights, config, len(names), spec))
    say(f"REST: leave the aircraft still for {spec.rest_s:g} s")
    fs = f.LIVE_FRAME_RATE / stream.buffer.decim
    t0 = time.monotonic()
    values, index, gaps = _wait_frames(stream, t0, spec.rest_s, fs,
                                       t0 + 3 * spec.rest_s + 10)
    # the control channels may be moved (by a crew) even when their checks are skipped
    rest = channel_items(values, index, gaps, names, spec, stream.buffer.decim,
                         tuple(spec.controls) + CONTROLS)
    items += rest
    rest_noise = {n: ck.robust_noise(values[:, k], index) for k, n in enumerate(names)}
    for control in spec.controls:
        items.append(guided_control(stream, names, control, spec, rest_noise, say))
    go = not any(i.flag == Flag.FAIL for i in items)
    stamp = time.strftime("%Y%m%dT%H%M%SZ", time.gmtime(now()))
    rid = f"PF-{identity.logger_id:08X}-{stamp}"
    return Record(rid, identity.logger_id, stamp, go, items)


def _flights(stream):
    reply = stream.call(f.Cmd.LIST_FLIGHTS, expect=(f.Reply.FLIGHTS,), reply_size=2 + 20 * 128,
                        retries=2)
    return f.Flights.parse(reply.payload)


def notes_with_record(notes, record):
    """The configuration notes with this preflight's id in place of an earlier one."""
    kept = [w for w in (notes or "").split(" ") if w and not w.startswith("preflight:")]
    tag = f"preflight:{record.id}:{'GO' if record.go else 'NO-GO'}"
    text = " ".join(kept + [tag])
    return text[-200:]  # the firmware's limit (config.py)
