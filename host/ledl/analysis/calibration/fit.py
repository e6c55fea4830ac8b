"""Fitting a channel's calibration from a calibration recording (`ledl calibrate`).

The crew holds a sensor at known values one after the other and presses the event mark
at each (calsheet.py says which value after which mark). For each point the steady
stretch after its mark (from STEADY_AFTER_MARK_S after it, HOLD_S long, ending early at the next
mark) gives the mean counts; least squares through the points gives the conversion
(value = c0 + c1*counts, a polynomial of order 2-3, or a scale through zero for a single
reference value), and the fit is refused, with the reason, when

  * there are too few points (a line needs 3: two always fit),
  * a mark is missing or its stretch is short (a gap, the next mark too soon),
  * a point was not steady: the reading moved during the hold by more than the tolerance,
  * the counts are not monotone in the value,
  * the sensor reads reversed (counts fall as the value rises, or the other way, against
    the channel's previous calibration or, without one, the usual rising sense),
  * a point lies off the fit by more than the tolerance.

The tolerance (a sheet's `tolerance`, else TOLERANCE of the points' span) is in the
channel's units. Pure functions over arrays; `read_recording` is the one that reads a file.
"""
import dataclasses

import numpy as np

from ...errors import CalibrationError, FitRefused
from ...vocab import MAX_UNIX
from . import convert as calibration
from .file import Entry

STEADY_AFTER_MARK_S = 0.5       # after the mark, before the stretch
HOLD_S = 2.0         # the stretch
MIN_SAMPLES = 10
TOLERANCE = 0.01     # of the points' span (scale fit: of the value)
MEAN_S = 0.5         # steadiness: the moving mean over this may move at most the tolerance
FULL = 4096


@dataclasses.dataclass
class Recording:
    """What a fit needs from a calibration flight."""
    time: np.ndarray                    # s
    rate_hz: float
    counts: dict                        # channel -> float counts (NaN in gaps)
    marks: dict                         # mark number -> time, s
    reference_channel: str = "vref"
    logger_id: int = None
    flight: int = None
    start_time: float = None            # Unix s


@dataclasses.dataclass
class Point:
    mark: int
    value: float
    counts: float                       # mean over the stretch
    std: float
    moved: float = 0.0                  # units, peak-to-peak of the moving mean
    residual: float = 0.0               # units, fit minus value


@dataclasses.dataclass
class Fit:
    channel: str
    units: str
    points: list
    coefficients: tuple
    tolerance: float
    rms: float
    max_residual: float
    vref_counts: float = None

    def lines(self):
        out = [f"{self.channel}: {len(self.points)} points, value = "
               + " + ".join(f"{c:.6g}*counts^{i}" if i > 1 else
                            (f"{c:.6g}*counts" if i == 1 else f"{c:.6g}")
                            for i, c in enumerate(self.coefficients))
               + f" {self.units}, residuals rms {self.rms:.3g} max {self.max_residual:.3g}"]
        if len(self.coefficients) >= 2 and self.coefficients[1]:
            c0, c1 = self.coefficients[0], self.coefficients[1]
            out.append(f"  {1 / c1:.6g} counts per {self.units}, zero at {-c0 / c1:.2f} counts")
        out.append(f"  tolerance {self.tolerance:.3g} {self.units}; per point:")
        for p in self.points:
            out.append(f"    mark {p.mark:>3}: {p.value:>10.4g} {self.units}  "
                       f"{p.counts:9.2f} counts (sd {p.std:.2f})  residual {p.residual:+.3g}"
                       f"  moved {p.moved:.3g}")
        return out


def stretch(time, marks, number, settle=STEADY_AFTER_MARK_S, hold=HOLD_S):
    """Boolean selection of the steady stretch after mark `number`."""
    t0 = marks[number] + settle
    later = [t for t in marks.values() if t > marks[number]]
    t1 = min([t0 + hold] + later)
    return (time >= t0) & (time < t1)


def _moving_range(x, n):
    if len(x) < n:
        return float(np.ptp(x)) if len(x) else 0.0
    m = np.convolve(x, np.ones(n) / n, mode="valid")
    return float(np.ptp(m))


def reference_counts(rec, marks):
    """The reference channel's mean (smoothed) reading over the points' stretches."""
    sel = np.zeros(len(rec.time), bool)
    for m in marks:
        sel |= stretch(rec.time, rec.marks, m)
    return float(np.nanmean(_reference(rec)[sel]))


def measure(rec, ch, marks, vref_counts=None):
    """[(mark, mean counts, sd, moving-mean range in counts)] of a channel's points;
    counts corrected to the reference reading vref_counts (ratiometric) when given."""
    x = rec.counts[ch.name]
    if vref_counts is not None:
        x = x * (vref_counts / _reference(rec))
    out = []
    n_mean = max(2, int(round(MEAN_S * rec.rate_hz)))
    for m in marks:
        sel = stretch(rec.time, rec.marks, m)
        v = x[sel]
        v = v[np.isfinite(v)]
        if len(v) < MIN_SAMPLES:
            raise FitRefused(f"{ch.name}: not steady: mark {m} has only {len(v)} samples "
                             f"in its stretch (a gap, or the next mark too soon)")
        out.append((m, float(v.mean()), float(v.std()), _moving_range(v, n_mean)))
    return out


def _reference(rec):
    ref = rec.reference_channel
    if ref not in rec.counts:
        raise FitRefused(f"ratiometric, but the recording has no {ref} channel in counts")
    return calibration.smooth_reference(rec.counts[ref], rec.rate_hz)


def _fit_poly(c, v, ch):
    if ch.fit == "scale":
        return (0.0, float(np.dot(c, v) / np.dot(c, c)))
    cs = np.polynomial.polynomial.polyfit(c, v, ch.order)
    return tuple(float(x) for x in cs)


def check_points(ch):
    """The number of points the sheet channel's fit needs; FitRefused with fewer."""
    need = {"scale": 1, "linear": 3, "polynomial": ch.order + 2}[ch.fit]
    if len(ch.values) < need:
        raise FitRefused(f"{ch.name}: too few points: {len(ch.values)} (a {ch.fit} fit "
                         f"needs at least {need})")
    return need


def fit_channel(rec, ch, marks, expect_rising=None):
    """Fit one sheet channel (calsheet.SheetChannel) on the recording; FitRefused with
    the reason when the fit is bad. expect_rising: the sense of the previous calibration
    (True: counts rise with the value), None: the usual rising sense or the sheet's."""
    need = check_points(ch)
    missing = [m for m in marks if m not in rec.marks]
    if missing:
        have = ", ".join(map(str, sorted(rec.marks)[:12]))
        raise FitRefused(f"{ch.name}: mark {missing[0]} is not in the recording (it has "
                         f"{len(rec.marks)} marks{': ' + have if have else ''})")
    vref = reference_counts(rec, marks) if ch.ratiometric else None
    meas = measure(rec, ch, marks, vref)
    c = np.array([m[1] for m in meas])
    v = np.array(ch.values, float)
    span = float(np.ptp(v)) if ch.fit != "scale" else float(np.abs(v).max())
    tol = ch.tolerance if ch.tolerance is not None else TOLERANCE * span
    if span == 0:
        raise FitRefused(f"{ch.name}: every point has the same value: nothing to fit")
    coeffs = _fit_poly(c, v, ch)
    slope = np.polynomial.polynomial.polyval(c, np.polynomial.polynomial.polyder(coeffs))
    pts = [Point(m, float(val), cm, sd, float(rng * abs(s)))
           for (m, cm, sd, rng), val, s in zip(meas, v, slope)]
    for p in pts:
        if p.moved > tol:
            raise FitRefused(f"{ch.name}: not steady: after mark {p.mark} ({p.value:g} "
                             f"{ch.units}) the reading moved {p.moved:.3g} {ch.units} during "
                             f"the hold (tolerance {tol:.3g})")
    if ch.fit != "scale":
        order = np.argsort(v, kind="stable")
        pairs = [(pts[i], pts[j]) for i, j in zip(order, order[1:]) if v[j] > v[i]]
        dc = np.array([hi.counts - lo.counts for lo, hi in pairs])
        if not (np.all(dc > 0) or np.all(dc < 0)):
            sense = np.sign(np.median(dc)) or 1.0
            lo, hi = pairs[int(np.argmax(np.sign(dc) != sense))]
            raise FitRefused(f"{ch.name}: non-monotone: {hi.value:g} {ch.units} (mark "
                             f"{hi.mark}) reads {hi.counts:.1f} counts, {lo.value:g} "
                             f"{ch.units} (mark {lo.mark}) {lo.counts:.1f}")
        rising = bool(np.all(dc > 0))
        want = {"rising": True, "falling": False}.get(ch.expect, expect_rising)
        want = True if want is None else want
        if rising != want:
            why = "its previous calibration" if expect_rising is not None else "the usual sense"
            raise FitRefused(
                f"{ch.name}: reversed sensor: counts {'rise' if rising else 'fall'} as the "
                f"value rises, {why} has them {'rise' if want else 'fall'} (check the wiring"
                f" and the sheet; a sheet's expect = \"{'rising' if rising else 'falling'}\""
                " accepts it)")
    fitted = np.polynomial.polynomial.polyval(c, coeffs)
    for p, f in zip(pts, fitted):
        p.residual = float(f - p.value)
    res = np.array([p.residual for p in pts])
    if np.abs(res).max() > tol:
        k, off = _culprit(c, v, ch, res, need)
        where = "line through the others" if len(pts) > need else "fit"
        raise FitRefused(f"{ch.name}: point off the line: mark {pts[k].mark} ({pts[k].value:g}"
                         f" {ch.units}) is {off:.3g} {ch.units} off the {where}"
                         f" (tolerance {tol:.3g})")
    return Fit(ch.name, ch.units, pts, coeffs, tol, float(np.sqrt(np.mean(res ** 2))),
               float(np.abs(res).max()), vref)


def _culprit(c, v, ch, res, need):
    """(index, deviation) of the point farthest off the fit through the other points
    (one bad point pulls a least-squares line towards itself, so its own residual need
    not be the largest); with no point to spare, the largest residual."""
    if len(c) <= need:
        k = int(np.argmax(np.abs(res)))
        return k, float(abs(res[k]))
    dev = []
    for k in range(len(c)):
        keep = np.arange(len(c)) != k
        cs = _fit_poly(c[keep], v[keep], ch)
        dev.append(abs(float(np.polynomial.polynomial.polyval(c[k], cs)) - v[k]))
    k = int(np.argmax(dev))
    return k, dev[k]


def entry(fit, ch, rec, when, note=""):
    """The calibration file entry for a fit (calfile.Entry), dated `when`."""
    c0 = fit.coefficients
    ends = np.polynomial.polynomial.polyval(np.array([1.0, FULL - 2.0]), c0)
    method = f"ledl calibrate: logger {rec.logger_id} flight {rec.flight}, " \
             f"{len(fit.points)} points at marks {fit.points[0].mark}-{fit.points[-1].mark}, " \
             f"rms {fit.rms:.3g} {fit.units}"
    if ch.method:
        method += f"; {ch.method}"
    if note:
        method += f"; {note}"
    e = Entry(ch.name, when, fit.units, "linear" if len(c0) == 2 else "polynomial",
              coefficients=tuple(c0), sensor=ch.sensor, serial=ch.serial, method=method,
              ratiometric=ch.ratiometric, vref_counts=fit.vref_counts,
              fit={"points": len(fit.points), "rms": fit.rms,
                   "max_residual": fit.max_residual, "tolerance": fit.tolerance})
    e.valid_range = tuple(sorted(float(x) for x in ends))  # where the ADC clips
    return e


def read_recording(path):
    """A Recording from a flight HDF5 (raw counts: <ch>_counts when calibrated). A
    damaged time axis is refused as the shared reader refuses it; odd attributes (rate,
    start time) and datasets that are no 1-D numbers are left out."""
    import h5py

    from ..flightdata import check_flight

    check_flight(path)
    try:
        h5 = h5py.File(path, "r")
    except OSError as exc:
        raise CalibrationError(f"{path}: not a flight file ({exc})") from None
    with h5:
        if "time" not in h5:
            raise CalibrationError(f"{path}: not a ledl flight file (no time)")
        time = h5["time"][:]
        counts = {}
        for name, d in h5.items():
            if name.endswith("_counts") or getattr(d, "shape", None) != time.shape \
                    or d.dtype.kind not in "iuf":
                continue
            raw = h5.get(name + "_counts")
            src = raw if raw is not None else d
            units = src.attrs.get("units", "")
            units = units.decode() if isinstance(units, bytes) else units
            if units != "count":
                continue
            if src.dtype.kind not in "iuf" or src.shape != time.shape:
                continue
            x = src[:].astype(float)
            x[src[:] == _number(src.attrs.get("_FillValue"), -32768)] = np.nan
            counts[name] = x
        marks = {}
        if "mark_time" in h5 and "mark_number" in h5:
            for n, t in zip(h5["mark_number"][:], h5["mark_time"][:]):
                if np.isfinite(t) and np.isfinite(n):
                    marks[int(n)] = float(t)
        a = h5.attrs
        rate = _number(a.get("rate_hz"), None)
        if rate is None or not rate > 0:
            rate = 1 / np.median(np.diff(time)) if len(time) > 1 else 20.0
        start = _number(a.get("start_time_unix"), None)
        start = start if start is not None and 0 <= start < MAX_UNIX else None
        return Recording(time, rate, counts, marks, logger_id=_int(a.get("logger_id")),
                         flight=_int(a.get("flight")), start_time=start)


def _number(v, default):
    """A finite float from an attribute, else `default`."""
    try:
        v = float(np.asarray(v).ravel()[0])
    except (TypeError, ValueError, IndexError):
        return default
    return v if np.isfinite(v) else default


def _int(v):
    try:
        return None if v is None else int(v)
    except (TypeError, ValueError):
        return None
