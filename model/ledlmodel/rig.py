"""The ground calibration run: the rig holds each sensor at known values, with event marks.

The aircraft is on the ground, nothing flies. The crew works through the card one group
of sensors at a time (``CARD``): for each point it sets the known value (protractor on a
control surface or vane, rate table for the gyros, tilt table for the accelerometers, dead
weights on the spars and the tail boom, a reference pitot, a precision voltage source on
the spare input), waits for the reading to settle, presses the event mark and holds it.
Every sensor not being calibrated rests (controls and vanes at 0, no rate, level, no load,
no wind). The signal source is the logger's own sensors (``sensors.parts(logger_id)``), so
only a fitted calibration reads true on it.

``sheet()`` is the ground crew's calibration sheet: which known value each channel was
held at after which mark, in the units a crew's card uses ("g", "deg", "deg/s"), as TOML
(docs/CALIBRATION.md). It says what the crew *meant* to hold; the faults (``moved``: a
sensor slips during a hold; ``reversed``: a sensor wired the wrong way round) are what a
bad run is made of, and the sheet does not know about them.
"""

import numpy as np

from . import sensors
from .sensors import SEGMENT, TICK_HZ

MOVE_S = 1.0        # setting the next value
SETTLE_S = 1.0      # waiting for it to settle before pressing the mark
HOLD_S = 3.0        # held after the mark
LEAD_S = 4.0        # recording before the first point
TAIL_S = 2.0

# (group, how, channels -> (sensor description, crew units, factor to model units, values))
CARD = (
    ("controls", "protractor on the hinge line", {
        "elevator": ("elevator position potentiometer", "deg", 1.0, (-10, -5, 0, 5, 10)),
        "rudder": ("rudder position potentiometer", "deg", 1.0, (-10, -5, 0, 5, 10)),
        "aileron": ("aileron position potentiometer", "deg", 1.0, (-10, -5, 0, 5, 10)),
    }),
    ("vanes", "protractor on the vane", {
        "alpha": ("angle-of-attack vane", "deg", 1.0, (-5, 0, 5, 10, 15)),
        "beta": ("sideslip vane", "deg", 1.0, (-10, -5, 0, 5, 10)),
    }),
    ("gyros", "rate table", {
        "gyro1": ("rate gyro 1", "deg/s", 1.0, (-20, -10, 0, 10, 20)),
        "gyro2": ("rate gyro 2", "deg/s", 1.0, (-20, -10, 0, 10, 20)),
    }),
    ("accelerometers", "tilt table, sensitive axis at -90, -30, 0, 30, 90 deg", {
        "accel1": ("accelerometer 1", "g", 1.0, (-1, -0.5, 0, 0.5, 1)),
        "accel2": ("accelerometer 2", "g", 1.0, (-1, -0.5, 0, 0.5, 1)),
    }),
    ("loads", "dead weights on a known arm", {
        "rwing": ("right spar strain bridge", "N m", 1.0, (0, 500, 1000, 1500, 2000)),
        "lwing": ("left spar strain bridge", "N m", 1.0, (0, 500, 1000, 1500, 2000)),
        "tail_up": ("tail boom bridge, up-down", "N m", 1.0, (-100, -50, 0, 50, 100)),
        "tail_side": ("tail boom bridge, sideways", "N m", 1.0, (-100, -50, 0, 50, 100)),
    }),
    ("airspeed", "reference pitot in the car's slipstream", {
        "airspeed": ("airspeed pressure transducer", "m/s", 1.0, (0, 4, 6, 8, 10)),
    }),
    ("voltages", "precision voltage source on the spare input; vref is the reference", {
        "spare": ("spare ADC input", "V", 1.0, (0.5, 1.0, 1.5, 2.0, 2.5)),
        "vref": ("2.5 V ADC reference check", "V", 1.0, (2.5,) * 5),
    }),
)

# what every sensor reads at rest on the rig, model units (an accelerometer mounted on
# z reads +1 g level, on x or y nothing: rest_levels)
REST = {n: 0.0 for n in sensors.NAMES}
REST.update(accel2=1.0, vref=2.5, spare=1.65)


def rest_levels(axes):
    """REST for the mount: each accelerometer reads +1 g on z, 0 on x or y, level."""
    out = dict(REST)
    for ch in ("accel1", "accel2"):
        out[ch] = 1.0 if axes[ch] == "z" else 0.0
    return out


def _points():
    """[(mark time s, group, {channel: value in model units})], in card order."""
    t, out = LEAD_S, []
    for group, _how, chans in CARD:
        n = len(next(iter(chans.values()))[3])
        for k in range(n):
            t += MOVE_S + SETTLE_S
            out.append((t, group, {c: v[3][k] * v[2] for c, v in chans.items()}))
            t += HOLD_S
    return out


SECONDS = _points()[-1][0] + HOLD_S + TAIL_S


class CalibrationSource:
    """The calibration run as a signal source (docs/ARCHITECTURE.md, "Signal sources").

    moved: {channel: (point index within its group, change in model units)}: the sensor
    slips by that much, steadily, during the hold of that point. reversed: channels wired
    the wrong way round. axes: the gyro and accelerometer mount (sensors.AXES; the rate
    and tilt tables turn each sensor about its own sensitive axis, so the card is the
    same in either mount, only the accelerometers' level reading follows the mount).
    """
    n_channels = 16
    tick_hz = TICK_HZ

    def __init__(self, seed=0, seconds=None, logger_id=None, start_time=None, moved=None,
                 reversed_channels=(), sensor_config=None, faults=(), axes=None,
                 **_ignored):
        moved, reversed_channels = dict(moved or {}), list(reversed_channels)
        for text in faults:                 # `ledl sim --rig-fault`
            kind, channel, value = parse_fault(text)
            if kind == "slip":
                moved[channel] = value
            else:
                reversed_channels.append(channel)
        self.seed, self.logger_id, self.start_time = seed, logger_id, start_time
        self.seconds = float(SECONDS if seconds is None else seconds)
        self.own_flight_seconds = self.seconds     # the run records itself (ledl sim)
        self.points = [p for p in _points() if p[0] + HOLD_S <= self.seconds]
        self.event_marks = [int(round(t * TICK_HZ)) for t, _g, _v in self.points]
        self.moved = dict(moved or {})
        self.cfg = sensor_config or sensors.SensorConfig()
        self.cfg.axes = sensors.resolve_axes(axes if axes is not None else self.cfg.axes)
        self.rest = rest_levels(self.cfg.axes)
        self._conv = sensors.Converter(self.cfg, 1.0 / TICK_HZ,
                                       np.random.default_rng([seed, 22]), logger_id,
                                       reversed_channels)
        self._made = self._sent = self._pending_n = 0
        self._pending = []
        self._eng, self._counts = [], []

    @property
    def axes(self):
        """{channel: body axis} of the gyros and accelerometers (the mount)."""
        return dict(self.cfg.axes)

    def values(self, t):
        """What the rig holds each channel at, model units, shape (len(t), 16)."""
        out = np.empty((len(t), len(sensors.NAMES)))
        for i, c in enumerate(sensors.NAMES):
            knots_t, knots_v = [0.0], [self.rest[c]]
            k = -1
            for tm, _group, vals in self.points:
                if c not in vals:
                    continue
                k += 1
                slip = self.moved.get(c)
                end = vals[c] + (slip[1] if slip and slip[0] == k else 0.0)
                knots_t += [tm - SETTLE_S - MOVE_S, tm - SETTLE_S, tm, tm + HOLD_S]
                knots_v += [knots_v[-1], vals[c], vals[c], end]
            if k >= 0:
                knots_t += [knots_t[-1] + MOVE_S]
                knots_v += [self.rest[c]]
            out[:, i] = np.interp(t, knots_t, knots_v)
        return out

    def next_ticks(self, n):
        """The next n ticks of ADC counts, (n, 16) '<i2'; made in fixed segments, so the
        same seed gives the same ticks whatever block sizes are read."""
        while self._pending_n < n:
            t = (self._made + np.arange(SEGMENT)) / TICK_HZ
            eng = self.values(t)
            counts = self._conv.counts(self._conv.volts(eng), t)
            self._pending.append(counts)
            self._counts.append(counts)
            self._eng.append(eng.astype(np.float32))
            self._made += SEGMENT
            self._pending_n += SEGMENT
        buf = np.concatenate(self._pending)
        out, rest = buf[:n], buf[n:]
        self._pending, self._pending_n = [rest], len(rest)
        self._sent += n
        return np.ascontiguousarray(out, dtype="<i2")

    def truth(self):
        """The values held and the counts of the ticks handed out so far."""
        n = self._sent
        eng = np.concatenate(self._eng)[:n] if self._eng else np.zeros((0, 16))
        t = np.arange(n) / TICK_HZ
        counts = np.concatenate(self._counts)[:n] if self._counts else np.zeros((0, 16), "<i2")
        return {"t": t, "eng": eng, "counts": counts}

    def write_truth(self, path):
        """The rig's truth: the values held, the counts, this logger's true calibration."""
        import json

        import h5py

        tr = self.truth()
        cal = sensors.calibration(self.logger_id)
        with h5py.File(path, "w", track_order=True) as f:
            f.attrs.update({"scenario": "calibration", "seed": self.seed, "tick_hz": TICK_HZ,
                            "seconds": self.seconds, "axes": json.dumps(self.cfg.axes),
                            "logger_id": -1 if self.logger_id is None else int(self.logger_id),
                            "channel_order": json.dumps(list(sensors.NAMES))})
            time = f.create_dataset("time", data=tr["t"])
            time.make_scale("time")
            g = f.create_group("channels", track_order=True)
            for i, n in enumerate(sensors.NAMES):
                d = g.create_dataset(n, data=tr["eng"][:, i])
                d.dims[0].attach_scale(time)
                d.attrs.update(cal[n])
            f.create_dataset("counts", data=tr["counts"])
            f.create_dataset("calibration", data=np.array(
                [(n, c["units"], c["counts_per_unit"], c["offset_counts"])
                 for n, c in cal.items()],
                dtype=[("name", "S12"), ("units", "S8"), ("counts_per_unit", "f8"),
                       ("offset_counts", "f8")]))
            ev = f.create_group("events")
            ev.create_dataset("tick", data=np.array(self.event_marks, dtype="i8"))
            ev.create_dataset("time", data=np.array(self.event_marks, float) / TICK_HZ)

    def sheet(self):
        """The ground crew's calibration sheet (TOML text)."""
        lines = ["# Ground calibration sheet: the known value each channel was held at after",
                 "# each event mark (marks counted from 1 in the recording), as the crew's",
                 "# card says it. Written by the simulated rig (ledl sim --scenario "
                 "calibration).", ""]
        if self.logger_id is not None:
            lines.append(f"logger_id = {int(self.logger_id)}")
        if self.start_time is not None:
            import datetime as dt
            when = dt.datetime.fromtimestamp(float(self.start_time), dt.timezone.utc)
            lines.append(f"date = {when.date().isoformat()}")
        lines += ['crew = "simulated rig"', 'reference_channel = "vref"', ""]
        mark = {}
        for i, (_t, group, _v) in enumerate(self.points):
            mark.setdefault(group, []).append(i + 1)
        for group, how, chans in CARD:
            if group not in mark:
                continue
            marks = mark[group]
            for c, (what, units, _f, vals) in chans.items():
                lines.append(f"[channels.{c}]")
                if c in self.cfg.axes:       # which way the mount had it (seed III)
                    lines.append(f"# mounted on the aircraft's {self.cfg.axes[c]} axis")
                lines.append(f'sensor = "{what}"')
                lines.append(f'serial = "SIM-{c.upper()}-{int(self.logger_id or 0) % 10000:04d}"')
                lines.append(f'method = "{how}"')
                lines.append(f'units = "{units}"')
                lines.append(f"marks = [{', '.join(str(m) for m in marks)}]")
                lines.append(f"values = [{', '.join(_num(v) for v in vals[:len(marks)])}]")
                if c == "vref":
                    lines.append('fit = "scale"       # one value: counts -> volts through 0')
                lines.append("")
        return "\n".join(lines)

    def write_sheet(self, path):
        with open(path, "w") as f:
            f.write(self.sheet())


def parse_fault(text):
    """("slip", channel, (point index, delta)) from "slip:CH:POINT:DELTA" (POINT from 1,
    DELTA in the model's units), ("reversed", channel, None) from "reversed:CH"."""
    parts = str(text).split(":")
    try:
        if parts[0] == "slip" and len(parts) == 4 and int(parts[2]) >= 1:
            kind, value = "slip", (int(parts[2]) - 1, float(parts[3]))
        elif parts[0] == "reversed" and len(parts) == 2:
            kind, value = "reversed", None
        else:
            raise ValueError
    except ValueError:
        raise ValueError(f"rig fault {text!r}: slip:CHANNEL:POINT:DELTA or "
                         "reversed:CHANNEL") from None
    if parts[1] not in sensors.NAMES:
        raise ValueError(f"rig fault {text!r}: no channel {parts[1]!r}")
    return kind, parts[1], value


def _num(v):
    return repr(float(v)) if not float(v).is_integer() else str(int(v))


def calibration_source(seed=0, seconds=None, logger_id=None, **kw):
    return CalibrationSource(seed=seed, seconds=seconds, logger_id=logger_id, **kw)
