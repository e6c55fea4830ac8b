"""The calibration file: one TOML file per logger, `OUT/<logger-id>/calibration.toml`
(docs/CALIBRATION.md), read with tomllib and written by hand (comments and layout a
person can edit).

    logger_id = 1279590401
    reference_channel = "vref"

    [[channels.rudder]]
    date = 2026-12-15T09:12:00Z      # in force from then on (a date: from 00:00 UTC)
    units = "degree"                 # UDUNITS
    conversion = "linear"            # linear | polynomial | table
    coefficients = [-151.2, 0.0738]  # value = c0 + c1*counts (+ c2*counts^2 + c3*counts^3)
    valid_range = [-30.0, 30.0]
    sensor = "rudder position potentiometer"
    serial = "P-0417"
    method = "ledl calibrate flight 1: 5 points, rms 0.01 degree"
    ratiometric = true               # counts * vref_counts / vref, before converting
    vref_counts = 3101.7

Several entries per channel are several calibrations over a campaign; a flight uses the
latest one dated on or before its start (calibration.py). Parsing checks everything and
says which entry is wrong; `dumps(parse(text))` gives the same entries back.
"""
import dataclasses
import datetime as dt
import json
import math
import re
import tomllib

from ...errors import CalibrationError

CONVERSIONS = ("linear", "polynomial", "table")
MAX_ORDER = 3
FILE_NAME = "calibration.toml"

# unit symbols accepted (UDUNITS-2 names), combined as "N m", "m s-2", "degree/s"
_SYMBOLS = {"1", "count", "percent", "m", "mm", "cm", "km", "s", "ms", "min", "h", "kg",
            "g", "N", "kN", "Pa", "hPa", "kPa", "bar", "mbar", "V", "mV", "A", "mA", "W",
            "J", "K", "degC", "Hz", "rad", "radian", "degree", "ohm", "kt", "knot"}
_TERM = re.compile(r"^(?P<sym>[A-Za-z]+)\^?(?P<exp>-?\d+)?$")
_NUMBER = re.compile(r"^(?:\d+(?:\.\d+)?(?:e-?\d+)?|10\^-?\d+)$")
# what people write that UDUNITS reads otherwise (or not at all), and the fix
_WRONG = {"g": "'g' is gram in UDUNITS; for an acceleration write 'm s-2' "
               "(1 g = 9.80665 m s-2)",
          "deg": "write 'degree'", "deg/s": "write 'degree/s'", "Nm": "write 'N m'",
          "G": "write 'm s-2' (1 g = 9.80665 m s-2)", "counts": "write 'count'"}

# the crew's units on a calibration sheet -> (UDUNITS units, factor to them)
CREW_UNITS = {"g": ("m s-2", 9.80665), "G": ("m s-2", 9.80665), "m/s2": ("m s-2", 1.0),
              "m/s^2": ("m s-2", 1.0), "deg": ("degree", 1.0), "degrees": ("degree", 1.0),
              "deg/s": ("degree/s", 1.0), "dps": ("degree/s", 1.0),
              "rad/s": ("rad/s", 1.0), "Nm": ("N m", 1.0), "N.m": ("N m", 1.0),
              "kt": ("m/s", 0.514444), "kts": ("m/s", 0.514444), "knot": ("m/s", 0.514444),
              "km/h": ("m/s", 1 / 3.6), "mph": ("m/s", 0.44704), "volt": ("V", 1.0),
              "microstrain": ("1e-6", 1.0), "ustrain": ("1e-6", 1.0)}


def udunits_problem(units):
    """None if `units` reads as a UDUNITS unit string, else what is wrong with it."""
    if not isinstance(units, str) or not units.strip():
        return "units must be a non-empty string"
    if units in _WRONG:
        return f"units {units!r}: {_WRONG[units]}"
    for part in re.split(r"[ .*/]+", units.strip()):
        m = _TERM.match(part)
        if not (_NUMBER.match(part) or (m and m["sym"] in _SYMBOLS)):
            return f"units {units!r}: {part!r} is not a unit ledl knows as UDUNITS"
    return None


def crew_units(units):
    """(UDUNITS units, factor) for units as a calibration sheet writes them."""
    if units in CREW_UNITS:
        return CREW_UNITS[units]
    problem = udunits_problem(units)
    if problem:
        raise CalibrationError(problem)
    return units, 1.0


@dataclasses.dataclass
class Entry:
    """One calibration of one channel."""
    channel: str
    date: dt.datetime                 # aware (UTC); in force from then on
    units: str
    conversion: str = "linear"
    coefficients: tuple = ()          # linear/polynomial: c0, c1, ... on counts
    table_counts: tuple = ()          # table: counts -> values, interpolated
    table_values: tuple = ()
    valid_range: tuple = None         # (lo, hi) in units
    sensor: str = ""
    serial: str = ""
    method: str = ""
    ratiometric: bool = False
    vref_counts: float = None         # the reference channel's reading when calibrated
    fit: dict = dataclasses.field(default_factory=dict)  # residuals etc., for the record

    @property
    def date_text(self):
        return _date_text(self.date)

@dataclasses.dataclass
class CalFile:
    entries: dict                     # channel -> [Entry], oldest first
    logger_id: int = None
    reference_channel: str = "vref"

    def add(self, entry):
        """Add an entry; one of the same channel and date is replaced (a refit)."""
        old = [e for e in self.entries.get(entry.channel, []) if e.date != entry.date]
        self.entries[entry.channel] = sorted(old + [entry], key=lambda e: e.date)


_ENTRY_KEYS = {"date", "units", "conversion", "coefficients", "counts", "values",
               "valid_range", "sensor", "serial", "method", "ratiometric", "vref_counts",
               "fit"}


def _when(value, where):
    if isinstance(value, dt.datetime):
        return value.replace(tzinfo=dt.timezone.utc) if value.tzinfo is None \
            else value.astimezone(dt.timezone.utc)
    if isinstance(value, dt.date):
        return dt.datetime(value.year, value.month, value.day, tzinfo=dt.timezone.utc)
    raise CalibrationError(f"{where}: date must be a TOML date or date-time, e.g. 2026-12-15")


def _numbers(value, where, what, n=None):
    if not isinstance(value, list) or not all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
            for v in value):
        raise CalibrationError(f"{where}: {what} must be a list of finite numbers")
    if n is not None and len(value) != n:
        raise CalibrationError(f"{where}: {what} must have {n} numbers")
    return tuple(float(v) for v in value)


def _entry(channel, raw, where):
    if not isinstance(raw, dict):
        raise CalibrationError(f"{where}: expected a table ([[channels.{channel}]])")
    unknown = sorted(set(raw) - _ENTRY_KEYS)
    if unknown:
        raise CalibrationError(f"{where}: unknown key {unknown[0]!r} (known: "
                               f"{', '.join(sorted(_ENTRY_KEYS))})")
    for key in ("date", "units"):
        if key not in raw:
            raise CalibrationError(f"{where}: {key} is missing")
    problem = udunits_problem(raw["units"])
    if problem:
        raise CalibrationError(f"{where}: {problem}")
    conv = raw.get("conversion", "linear")
    if conv not in CONVERSIONS:
        raise CalibrationError(f"{where}: conversion must be one of {', '.join(CONVERSIONS)}")
    e = Entry(channel, _when(raw["date"], where), raw["units"], conv)
    if conv == "table":
        e.table_counts = _numbers(raw.get("counts"), where, "counts")
        e.table_values = _numbers(raw.get("values"), where, "values", len(e.table_counts))
        d = [b - a for a, b in zip(e.table_counts, e.table_counts[1:])]
        if len(d) < 1 or not (all(x > 0 for x in d) or all(x < 0 for x in d)):
            raise CalibrationError(f"{where}: a table needs at least 2 points with counts "
                                   "strictly rising or strictly falling")
    else:
        n = 2 if conv == "linear" else None
        e.coefficients = _numbers(raw.get("coefficients"), where, "coefficients", n)
        if not 2 <= len(e.coefficients) <= MAX_ORDER + 1:
            raise CalibrationError(f"{where}: a polynomial has 2 to {MAX_ORDER + 1} "
                                   "coefficients (order 1 to 3)")
        if all(c == 0 for c in e.coefficients[1:]):
            raise CalibrationError(f"{where}: the value does not depend on the counts")
    if "valid_range" in raw:
        lo, hi = _numbers(raw["valid_range"], where, "valid_range", 2)
        if not lo < hi:
            raise CalibrationError(f"{where}: valid_range must be [low, high]")
        e.valid_range = (lo, hi)
    for key in ("sensor", "serial", "method"):
        if not isinstance(raw.get(key, ""), str):
            raise CalibrationError(f"{where}: {key} must be a string")
        setattr(e, key, raw.get(key, ""))
    e.ratiometric = raw.get("ratiometric", False)
    if not isinstance(e.ratiometric, bool):
        raise CalibrationError(f"{where}: ratiometric must be true or false")
    if e.ratiometric:
        v = raw.get("vref_counts")
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not v > 0:
            raise CalibrationError(f"{where}: a ratiometric entry needs vref_counts > 0 "
                                   "(the reference channel's reading when calibrated)")
        e.vref_counts = float(v)
    e.fit = dict(raw.get("fit", {}))
    return e


def parse(text, source="calibration file"):
    """CalFile from TOML text; CalibrationError naming the file and entry when wrong."""
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise CalibrationError(f"{source}: not valid TOML: {exc}") from None
    unknown = sorted(set(raw) - {"logger_id", "reference_channel", "channels"})
    if unknown:
        raise CalibrationError(f"{source}: unknown key {unknown[0]!r}")
    lid = raw.get("logger_id")
    if lid is not None and (isinstance(lid, bool) or not isinstance(lid, int)):
        raise CalibrationError(f"{source}: logger_id must be an integer")
    ref = raw.get("reference_channel", "vref")
    chans = raw.get("channels", {})
    if not isinstance(chans, dict):
        raise CalibrationError(f"{source}: channels must be tables ([[channels.NAME]])")
    out = CalFile({}, lid, ref)
    for name, items in chans.items():
        items = items if isinstance(items, list) else [items]
        dates = {}
        for i, item in enumerate(items):
            e = _entry(name, item, f"{source}: channels.{name}[{i}]")
            if e.ratiometric and name == ref:
                raise CalibrationError(f"{source}: channels.{name}[{i}]: the reference "
                                       "channel cannot be ratiometric to itself")
            if e.date in dates:  # which one would hold is anybody's guess: say so
                raise CalibrationError(f"{source}: channels.{name}[{i}] has the date of "
                                       f"channels.{name}[{dates[e.date]}] ({e.date_text}): "
                                       "two calibrations in force at once; remove one")
            dates[e.date] = i
            out.add(e)
    return out


def read(path):
    """The CalFile in `path`; CalibrationError for a missing, empty, FIFO or device
    path, text that is not UTF-8, or any entry parse refuses."""
    from ...store.guard import regular_input

    regular_input(path, "calibration file", CalibrationError)
    with open(path, "rb") as fh:
        data = fh.read()
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        raise CalibrationError(f"{path}: not a text file") from None
    cal = parse(text, str(path))
    if not cal.entries:
        raise CalibrationError(f"{path}: no calibration in it (empty, or no "
                               "[[channels.NAME]] entry): fix it or remove it")
    return cal


def check_channels(cal, names, source, flight=None):
    """CalibrationError when `cal` calibrates a channel that is not one of `names` (a
    flight's channels): a misspelt name would leave the channel in counts unsaid."""
    import difflib

    unknown = sorted(set(cal.entries) - set(names))
    if unknown:
        near = difflib.get_close_matches(unknown[0], names, n=1)
        hint = f" (misspelt {near[0]!r}?)" if near else ""
        of = f"flight {flight}'s" if flight is not None else "the flight's"
        raise CalibrationError(f"{source}: channels.{unknown[0]} is not one of {of} "
                               f"channels{hint}: {', '.join(names)}")


# -- writing -------------------------------------------------------------------------------

def _date_text(d):
    d = d.astimezone(dt.timezone.utc)
    if (d.hour, d.minute, d.second, d.microsecond) == (0, 0, 0, 0):
        return d.date().isoformat()
    return d.replace(microsecond=0).isoformat().replace("+00:00", "Z")


def _value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return repr(v) if math.isfinite(v) else ("nan" if v != v else
                                                  ("inf" if v > 0 else "-inf"))
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k} = {_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(f"cannot write {v!r} as TOML")


def entry_text(e):
    """TOML text of one entry, a [[channels.NAME]] table."""
    lines = [f"[[channels.{e.channel}]]", f"date = {e.date_text}",
             f"units = {_value(e.units)}", f"conversion = {_value(e.conversion)}"]
    if e.conversion == "table":
        lines.append(f"counts = {_value([float(v) for v in e.table_counts])}")
        lines.append(f"values = {_value([float(v) for v in e.table_values])}")
    else:
        lines.append(f"coefficients = {_value([float(v) for v in e.coefficients])}")
    if e.valid_range is not None:
        lines.append(f"valid_range = {_value([float(v) for v in e.valid_range])}")
    for key in ("sensor", "serial", "method"):
        if getattr(e, key):
            lines.append(f"{key} = {_value(getattr(e, key))}")
    if e.ratiometric:
        lines.append("ratiometric = true")
        lines.append(f"vref_counts = {_value(float(e.vref_counts))}")
    if e.fit:
        lines.append(f"fit = {_value(e.fit)}")
    return "\n".join(lines) + "\n"


def dumps(cal):
    """TOML text of a CalFile (entries oldest first per channel)."""
    lines = ["# ledl calibration file (docs/CALIBRATION.md). Each [[channels.NAME]] entry is",
             "# in force from its date; a flight uses the latest one on or before its start.",
             "# value = c0 + c1*counts + ... (counts first scaled by vref_counts/vref when",
             "# ratiometric). Edit freely; `ledl convert --force` applies it again.", ""]
    if cal.logger_id is not None:
        lines.append(f"logger_id = {int(cal.logger_id)}")
    lines += [f"reference_channel = {_value(cal.reference_channel)}", ""]
    for entries in cal.entries.values():
        lines += [entry_text(e) for e in entries]
    return "\n".join(lines)


def add_entries(path, entries, logger_id=None, reference_channel="vref"):
    """Add entries to the calibration file at `path` (created if absent). New entries
    are appended to the text as it is, so a person's comments and layout stay; only a
    refit (an entry of the same channel and date) rewrites the file, after keeping the
    old one as `<name>.bak`. Returns the CalFile now in the file."""
    from pathlib import Path

    path = Path(path)
    if not path.exists():
        cal = CalFile({}, logger_id, reference_channel)
        for e in entries:
            cal.add(e)
        write(path, cal)
        return cal
    old_text = path.read_text()
    cal = parse(old_text, str(path))
    refit = any(e.date == old.date for e in entries for old in cal.entries.get(e.channel, []))
    for e in entries:
        cal.add(e)
    if refit:
        _write_text(path.parent / (path.name + ".bak"), old_text)
        write(path, cal)
        return cal
    text = old_text.rstrip("\n") + "\n\n" + "\n".join(entry_text(e) for e in entries)
    if parse(text, str(path)) != cal:                 # appending must mean adding
        raise CalibrationError(f"{path}: cannot add to it as written; move it away")
    _write_text(path, text)
    return cal


def _write_text(path, text):
    from ...store import guard
    from ...store.atomic import write_text

    write_text(path, text, force=True, replaces=(guard.TOML,))


def write(path, cal):
    """Write atomically (store/atomic.py): a reader never sees half a file."""
    _write_text(path, dumps(cal))
    return path
