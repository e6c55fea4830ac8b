"""The ground crew's calibration sheet: which known value each channel was held at after
which event mark of a calibration recording (docs/CALIBRATION.md). TOML:

    logger_id = 1279590401         # optional: checked against the flight
    date = 2026-12-15              # optional
    reference_channel = "vref"     # optional

    [channels.rudder]
    units = "deg"                  # as the card says it: deg, g, deg/s, N m, m/s, V, kt...
    marks = [1, 2, 3, 4, 5]        # mark numbers in the recording (counted from 1)
    values = [-10, -5, 0, 5, 10]
    sensor = "rudder position potentiometer"   # optional, copied into the entry
    serial = "P-0417"              # optional
    method = "protractor on the hinge line"    # optional
    ratiometric = true             # optional: correct against the reference channel
    fit = "linear"                 # linear (default) | polynomial | scale (through 0)
    order = 2                      # polynomial: 2 or 3
    tolerance = 0.2                # optional, sheet units: largest residual/drift accepted
"""
import dataclasses
import math
import tomllib

from ...errors import CalibrationError
from .file import MAX_ORDER, crew_units

FITS = ("linear", "polynomial", "scale")
_KEYS = {"units", "marks", "values", "sensor", "serial", "method", "ratiometric", "fit",
         "order", "tolerance", "expect"}


@dataclasses.dataclass
class SheetChannel:
    name: str
    units: str                 # UDUNITS, after crew_units
    values: tuple              # in `units`
    marks: tuple = None        # mark numbers; None: the flight's marks in order
    sensor: str = ""
    serial: str = ""
    method: str = ""
    ratiometric: bool = False
    fit: str = "linear"
    order: int = 1
    tolerance: float = None    # in `units`
    expect: str = None         # "rising" | "falling": counts against value; None: usual
    sheet_units: str = ""


@dataclasses.dataclass
class Sheet:
    channels: dict
    logger_id: int = None
    reference_channel: str = "vref"
    crew: str = ""


def _num(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def channel(name, raw, where="sheet"):
    """A SheetChannel from a table (a sheet's [channels.NAME], or --points on the CLI)."""
    unknown = sorted(set(raw) - _KEYS)
    if unknown:
        raise CalibrationError(f"{where}: unknown key {unknown[0]!r} (known: "
                               f"{', '.join(sorted(_KEYS))})")
    if "units" not in raw or "values" not in raw:
        raise CalibrationError(f"{where}: needs units and values")
    values = raw["values"]
    if not isinstance(values, list) or not all(_num(v) for v in values):
        raise CalibrationError(f"{where}: values must be a list of numbers")
    marks = raw.get("marks")
    if marks is not None:
        if not isinstance(marks, list) or not all(
                isinstance(m, int) and not isinstance(m, bool) and m >= 1 for m in marks):
            raise CalibrationError(f"{where}: marks must be a list of mark numbers (from 1)")
        if len(marks) != len(values):
            raise CalibrationError(f"{where}: {len(marks)} marks for {len(values)} values")
        if len(set(marks)) != len(marks):
            raise CalibrationError(f"{where}: a mark is listed twice")
    units, factor = crew_units(raw["units"])
    fit = raw.get("fit", "linear")
    if fit not in FITS:
        raise CalibrationError(f"{where}: fit must be one of {', '.join(FITS)}")
    order = raw.get("order", 2 if fit == "polynomial" else 1)
    if not isinstance(order, int) or not (order == 1 if fit != "polynomial"
                                          else 2 <= order <= MAX_ORDER):
        raise CalibrationError(f"{where}: order must be 2 or 3 for a polynomial fit")
    tol = raw.get("tolerance")
    if tol is not None and not (_num(tol) and tol > 0):
        raise CalibrationError(f"{where}: tolerance must be a positive number")
    expect = raw.get("expect")
    if expect not in (None, "rising", "falling"):
        raise CalibrationError(f"{where}: expect must be 'rising' or 'falling'")
    for key in ("sensor", "serial", "method"):
        if not isinstance(raw.get(key, ""), str):
            raise CalibrationError(f"{where}: {key} must be a string")
    if not isinstance(raw.get("ratiometric", False), bool):
        raise CalibrationError(f"{where}: ratiometric must be true or false")
    return SheetChannel(
        name, units, tuple(float(v) * factor for v in values),
        None if marks is None else tuple(marks), raw.get("sensor", ""),
        raw.get("serial", ""), raw.get("method", ""), raw.get("ratiometric", False), fit,
        order, None if tol is None else float(tol) * factor, expect, str(raw["units"]))


def parse(text, source="sheet"):
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise CalibrationError(f"{source}: not valid TOML: {exc}") from None
    chans = raw.get("channels")
    if not isinstance(chans, dict) or not chans:
        raise CalibrationError(f"{source}: no [channels.NAME] tables: nothing to fit")
    lid = raw.get("logger_id")
    if lid is not None and (isinstance(lid, bool) or not isinstance(lid, int)):
        raise CalibrationError(f"{source}: logger_id must be an integer")
    out = Sheet({}, lid, raw.get("reference_channel", "vref"), str(raw.get("crew", "")))
    for name, item in chans.items():
        if not isinstance(item, dict):
            raise CalibrationError(f"{source}: channels.{name} must be a table")
        out.channels[name] = channel(name, item, f"{source}: channels.{name}")
    return out


def read(path):
    try:
        text = open(path, "rb").read().decode("utf-8")
    except FileNotFoundError:
        raise CalibrationError(f"{path}: no such calibration sheet") from None
    except UnicodeDecodeError:
        raise CalibrationError(f"{path}: not a text file") from None
    return parse(text, str(path))
