"""The fit from a calibration recording on synthetic recordings (calfit.py): the steady
stretch after each mark, least squares, and each refusal with its reason."""
import datetime as dt

import numpy as np
import pytest

from ledl.analysis.calibration import file as calfile, fit as calfit, sheet as calsheet
from ledl.errors import FitRefused

RATE = 20.0


def recording(values, counts_of, hold=4.0, noise=0.8, seed=0, slip=None, vref=3100.0):
    """A recording holding `values` one after the other, a mark 1 s into each hold."""
    rng = np.random.default_rng(seed)
    n = int(len(values) * (hold + 2) * RATE)
    t = np.arange(n) / RATE
    x = np.full(n, np.nan)
    marks = {}
    for k, v in enumerate(values):
        t0 = k * (hold + 2) + 1.0
        sel = (t >= t0) & (t < t0 + hold + 2)
        target = np.full(sel.sum(), float(v))
        if slip and slip[0] == k:
            target += slip[1] * np.clip((t[sel] - t0 - 1.0) / hold, 0, 1)
        x[sel] = counts_of(target)
        marks[k + 1] = t0 + 1.0
    x[np.isnan(x)] = counts_of(np.array([values[0]]))[0]
    x = x + rng.standard_normal(n) * noise
    ref = np.full(n, vref) + rng.standard_normal(n) * 0.3
    return calfit.Recording(t, RATE, {"pot": x, "vref": ref}, marks, logger_id=3, flight=1,
                            start_time=1765600000.0)


def sheet_channel(values, **kw):
    return calsheet.channel("pot", {"units": kw.pop("units", "deg"), "values": list(values),
                                    **kw})


VALUES = (-10, -5, 0, 5, 10)


def test_a_line_is_recovered_with_its_residuals():
    rec = recording(VALUES, lambda v: 2000 + 45.0 * v)
    fit = calfit.fit_channel(rec, sheet_channel(VALUES), list(rec.marks))
    c0, c1 = fit.coefficients
    assert 1 / c1 == pytest.approx(45.0, rel=0.002) and -c0 / c1 == pytest.approx(2000, abs=0.5)
    assert fit.max_residual < 0.02 and len(fit.points) == 5
    when = dt.datetime(2025, 12, 13, tzinfo=dt.timezone.utc)
    e = calfit.entry(fit, sheet_channel(VALUES), rec, when)
    assert e.units == "degree" and e.conversion == "linear" and e.valid_range[0] < -40
    text = calfile.dumps(calfile.CalFile({"pot": [e]}, 3))
    assert calfile.parse(text).entries["pot"] == [e]


def test_a_curved_sensor_takes_a_polynomial():
    curve = lambda v: 2000 + 45.0 * v + 0.6 * v ** 2     # noqa: E731
    values = (-10, -6, -2, 2, 6, 10)
    rec = recording(values, curve)
    with pytest.raises(FitRefused, match="off the line"):
        calfit.fit_channel(rec, sheet_channel(values), list(rec.marks))
    fit = calfit.fit_channel(rec, sheet_channel(values, fit="polynomial", order=3),
                             list(rec.marks))
    assert len(fit.coefficients) == 4 and fit.max_residual < 0.05


def test_g_on_the_sheet_is_m_s_2_in_the_file():
    rec = recording((-1, 0, 1), lambda v: 2000 + 400.0 * v)
    fit = calfit.fit_channel(rec, sheet_channel((-1, 0, 1), units="g"), [1, 2, 3])
    assert fit.units == "m s-2"
    assert 1 / fit.coefficients[1] == pytest.approx(400 / 9.80665, rel=0.002)


@pytest.mark.parametrize("held, gain, slip, sheet, words", [
    ((-10, 10), 45.0, None, (-10, 10), "too few points: 2"),
    (VALUES, 45.0, (2, 1.0), VALUES, "not steady: after mark 3"),
    (VALUES, 45.0, None, (-10, -5, 5, 0, 10), "non-monotone"),
    (VALUES, -45.0, None, VALUES, "reversed sensor"),
    ((-10, -5, 0, 5, 12), 45.0, None, VALUES, "point off the line: mark 5"),
    ((-10, -5, 1, 5, 10), 45.0, None, VALUES, "point off the line: mark 3"),
])
def test_bad_fits_are_refused_with_the_reason(held, gain, slip, sheet, words):
    rec = recording(held, lambda v: 2000 + gain * v, slip=slip)
    with pytest.raises(FitRefused, match=words):
        calfit.fit_channel(rec, sheet_channel(sheet), list(rec.marks))


def test_reversed_is_judged_against_the_previous_calibration_or_the_sheet():
    rec = recording(VALUES, lambda v: 2000 - 45.0 * v)
    fit = calfit.fit_channel(rec, sheet_channel(VALUES), list(rec.marks), expect_rising=False)
    assert fit.coefficients[1] < 0
    calfit.fit_channel(rec, sheet_channel(VALUES, expect="falling"), list(rec.marks))
    rec = recording(VALUES, lambda v: 2000 + 45.0 * v)
    with pytest.raises(FitRefused, match="previous calibration"):
        calfit.fit_channel(rec, sheet_channel(VALUES), list(rec.marks), expect_rising=False)


def test_missing_marks_and_short_stretches():
    rec = recording(VALUES, lambda v: 2000 + 45.0 * v)
    with pytest.raises(FitRefused, match="mark 9 is not in the recording"):
        calfit.fit_channel(rec, sheet_channel(VALUES), [1, 2, 3, 4, 9])
    sel = (rec.time > rec.marks[2]) & (rec.time < rec.marks[2] + 3)
    rec.counts["pot"][sel] = np.nan                                  # a gap
    with pytest.raises(FitRefused, match="mark 2 has only 0 samples"):
        calfit.fit_channel(rec, sheet_channel(VALUES), list(rec.marks))


def test_a_refit_replaces_its_own_entry_and_keeps_older_ones():
    utc = dt.timezone.utc
    old = calfile.Entry("pot", dt.datetime(2025, 1, 1, tzinfo=utc), "degree",
                        coefficients=(0.0, 1.0))
    new = calfile.Entry("pot", dt.datetime(2025, 6, 1, tzinfo=utc), "degree",
                        coefficients=(0.0, 2.0))
    cal = calfile.CalFile({"pot": [old]})
    cal.add(new)
    cal.add(calfile.Entry("pot", new.date, "degree", coefficients=(0.0, 3.0)))
    assert [e.coefficients[1] for e in cal.entries["pot"]] == [1.0, 3.0]
