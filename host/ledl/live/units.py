"""Counts to engineering units for the live view, with the logger folder's calibration.

`load(folder, logger_id, names)` returns a converter with `convert(name, counts, vref)
-> values` and `units[name]`. It reads `<folder>/calibration.toml` through the
calibration package (ledl.analysis.calibration, issue 12) when both are
there; otherwise, and for every channel the file does not cover, values stay counts
(units "count"). Nothing else in live/ knows how a calibration is stored.
"""
import time
from pathlib import Path

import numpy as np

from ..analysis.calibration.file import FILE_NAME



class Counts:
    """No calibration: every channel in ADC counts."""

    def __init__(self, names, source="none"):
        self.names = list(names)
        self.units = {n: "count" for n in self.names}
        self.source = source

    def convert(self, name, counts, vref=None):
        return np.asarray(counts, float)

    def calibrated(self, name):
        return False


class Calibrated(Counts):
    def __init__(self, names, flight_cal, source):
        super().__init__(names, source)
        self.cal = flight_cal
        for name in self.names:
            if name in flight_cal.channels:
                self.units[name] = flight_cal.channels[name].entry.units

    def calibrated(self, name):
        return name in self.cal.channels

    def convert(self, name, counts, vref=None):
        if not self.calibrated(name):
            return np.asarray(counts, float)
        if self.cal.needs_reference(name) and vref is None:
            return np.full(np.shape(counts), np.nan)
        return np.asarray(self.cal.convert(name, counts, vref), float)


def load(path, logger_id, names, when=None):
    """The converter for a logger: `path` is its folder (OUT/<logger-id>/) or a
    calibration file; None or a missing file gives counts. Raises LedlError subclasses
    of the calibration package for a file that is there but wrong."""
    if path is None:
        return Counts(names)
    path = Path(path)
    if path.is_dir():
        path = path / FILE_NAME
    if not path.exists():
        return Counts(names)
    try:
        from ..analysis.calibration import convert as calibration, file as calfile
    except ImportError:  # the calibration package is not in this installation
        return Counts(names, f"{path} (not read: no calibration support installed)")
    cal = calfile.read(path)
    if cal.logger_id is not None and logger_id is not None and cal.logger_id != logger_id:
        raise calfile.CalibrationError(f"{path} is logger {cal.logger_id}'s calibration, "
                                       f"not logger {logger_id}'s")
    flight_cal = calibration.for_flight(cal, time.time() if when is None else when, path,
                                        names)
    return Calibrated(names, flight_cal, str(path))
