"""The calibration file, the conversion it gives and its application on `ledl convert`
(docs/CALIBRATION.md)."""
import datetime as dt
from pathlib import Path

import h5py
import numpy as np
import pytest
import xarray as xr
from click.testing import CliRunner

import pagebuilder as pb
from ledl.analysis.calibration import file as calfile
from ledl.analysis.calibration import convert as cal
from ledl.cli import cli
from ledl.errors import CalibrationError

NOMINAL = Path(__file__).resolve().parents[2] / "model" / "ledlmodel" / "nominal_calibration.toml"
UTC = dt.timezone.utc

FILE = """
logger_id = 305419896
reference_channel = "c14"

[[channels.c0]]
date = 2025-12-01
units = "degree"
conversion = "linear"
coefficients = [-10.0, 0.5]
valid_range = [-20.0, 600.0]
sensor = "rudder pot"
serial = "P-1"
method = "protractor"

[[channels.c0]]
date = 2025-12-13T00:00:00Z
units = "degree"
coefficients = [-20.0, 0.25]
method = "second calibration"

[[channels.c1]]
date = 2025-12-01
units = "m/s"
conversion = "table"
counts = [1.0, 1001.0, 2001.0]
values = [0.0, 10.0, 30.0]

[[channels.c2]]
date = 2025-12-01
units = "m s-2"
conversion = "polynomial"
coefficients = [1.0, 0.01, 1e-6, 2e-9]

[[channels.c3]]
date = 2025-12-01
units = "N m"
coefficients = [0.0, 2.0]
ratiometric = true
vref_counts = 1000.0
"""


def test_round_trip_keeps_every_entry():
    c = calfile.parse(FILE)
    assert [len(c.entries[n]) for n in ("c0", "c1", "c2", "c3")] == [2, 1, 1, 1]
    again = calfile.parse(calfile.dumps(c))
    assert again == c
    assert calfile.parse(calfile.dumps(again)) == c
    nominal = calfile.read(NOMINAL)   # the simulated sensors' datasheet values
    assert len(nominal.entries) == 16 and calfile.parse(calfile.dumps(nominal)) == nominal


def test_the_entry_in_force_is_the_latest_before_the_flight():
    entries = calfile.parse(FILE).entries["c0"]
    e, note = cal.in_force(entries, dt.datetime(2025, 12, 5, tzinfo=UTC))
    assert e.coefficients == (-10.0, 0.5) and note == ""
    e, note = cal.in_force(entries, dt.datetime(2025, 12, 13, 8, tzinfo=UTC))
    assert e.coefficients == (-20.0, 0.25)
    e, note = cal.in_force(entries, dt.datetime(2025, 11, 1, tzinfo=UTC))
    assert e.coefficients == (-10.0, 0.5) and "after the flight" in note
    e, note = cal.in_force(entries, None)
    assert e.coefficients == (-20.0, 0.25) and "unknown" in note


def test_conversions():
    c = calfile.parse(FILE).entries
    x = np.array([1.0, 501.0, 1001.0, 3001.0, np.nan])
    assert np.allclose(cal.convert(c["c1"][0], x), [0, 5, 10, 50, np.nan], equal_nan=True)
    p = c["c2"][0]
    assert np.allclose(cal.convert(p, x[:4]), 1 + 0.01 * x[:4] + 1e-6 * x[:4] ** 2
                       + 2e-9 * x[:4] ** 3)
    r = c["c3"][0]                  # ratiometric: the reference reads 1 % high -> so do counts
    assert np.allclose(cal.convert(r, np.array([505.0]), np.array([1010.0])), [1000.0])


@pytest.mark.parametrize("change, words", [
    ('units = "g"', "gram"), ('units = "deg"', "degree"), ('units = "furlong"', "UDUNITS"),
    ('conversion = "spline"', "conversion"), ("coefficients = [1.0]", "2 numbers"),
    ("colour = 3", "unknown key"), ("ratiometric = true", "vref_counts"),
    ("valid_range = [5.0, 1.0]", "valid_range"), ("date = 5", "date")])
def test_bad_entries_are_refused_with_the_reason(change, words):
    key = change.split(" = ")[0]
    lines = [ln for ln in FILE.splitlines()[:14] if not ln.startswith(key + " =")]
    with pytest.raises(CalibrationError, match=words):
        calfile.parse("\n".join(lines + [change]))


def _convert(dump_file, *args):
    return CliRunner().invoke(cli, ["convert", str(dump_file), *args])


def test_convert_applies_the_folder_calibration_and_keeps_the_counts(dump_file):
    (dump_file.parent / "calibration.toml").write_text(FILE)
    r = _convert(dump_file)
    assert r.exit_code == 0, r.output
    with h5py.File(dump_file.parent / "flight-002.h5") as f:
        c0 = f["c0"]
        assert c0.dtype == np.float64 and c0.attrs["units"] == "degree"
        assert f["c0_counts"].dtype == np.int16 and f["c0_counts"].attrs["units"] == "count"
        counts = f["c0_counts"][:]
        ok = counts != -32768
        # the flight is of 2025-12-13 04:26: the second calibration is in force
        assert np.allclose(c0[:][ok], -20 + 0.25 * counts[ok])
        assert np.isnan(c0[:][~ok]).all() and (~ok).sum() == 5      # the gap
        assert list(c0.attrs["calibration_coefficients"]) == [-20.0, 0.25]
        assert c0.attrs["calibration_date"] == "2025-12-13"
        assert "second calibration" in c0.attrs["calibration"]
        assert f["c5"].dtype == np.int16 and f["c5"].attrs["units"] == "count"
        assert "none" in f["c5"].attrs["calibration"] and "c5_counts" not in f
        ref = np.where(ok, f["c14"][:], np.nan)      # c3 against the reference c14
        want = 2.0 * f["c3_counts"][:][ok] * 1000 / cal.smooth_reference(ref, 20)[ok]
        assert np.allclose(f["c3"][:][ok], want)
        assert "c14" in f["c3"].attrs["calibration_ratiometric"]
    with xr.open_dataset(dump_file.parent / "flight-002.h5", engine="h5netcdf") as ds:
        assert ds["c0"].attrs["units"] == "degree" and ds["c1"].attrs["units"] == "m/s"
        assert ds["c0_counts"].attrs["units"] == "count"
        assert np.isnan(ds["c0"].values[70:75]).all()


def test_force_applies_a_new_calibration_and_another_file_can_be_chosen(dump_file, tmp_path):
    folder = dump_file.parent
    assert _convert(dump_file).exit_code == 0
    with h5py.File(folder / "flight-001.h5") as f:
        assert f["c0"].attrs["units"] == "count"
    (folder / "calibration.toml").write_text(FILE)
    assert _convert(dump_file).exit_code != 0        # outputs exist
    assert _convert(dump_file, "--force").exit_code == 0
    with h5py.File(folder / "flight-001.h5") as f:
        assert f["c0"].attrs["units"] == "degree"
    other = tmp_path / "other.toml"
    other.write_text(FILE.replace('"degree"', '"rad"'))
    r = _convert(dump_file, "--force", "--calibration", str(other))
    assert r.exit_code == 0, r.output
    with h5py.File(folder / "flight-001.h5") as f:
        assert f["c0"].attrs["units"] == "rad"
        assert f.attrs["calibration_file"] == str(other)


def test_a_bad_calibration_file_is_one_line_and_nothing_is_lost(dump_file):
    (dump_file.parent / "calibration.toml").write_text(FILE.replace('"N m"', '"Nm"'))
    before = dump_file.read_bytes()
    r = _convert(dump_file)
    assert r.exit_code == 1 and "N m" in r.output and "Traceback" not in r.output
    assert dump_file.read_bytes() == before
    (dump_file.parent / "calibration.toml").write_text(FILE.replace("305419896", "7"))
    r = _convert(dump_file)
    assert r.exit_code == 1 and "logger 7" in r.output


def test_csv_export_has_units_and_iso_times(dump_file, tmp_path):
    (dump_file.parent / "calibration.toml").write_text(FILE)
    assert _convert(dump_file).exit_code == 0
    h5 = dump_file.parent / "flight-002.h5"
    r = CliRunner().invoke(cli, ["export", str(h5), "--csv"])
    assert r.exit_code == 0, r.output
    lines = h5.with_suffix(".csv").read_text().splitlines()
    head = lines[0].split(",")
    assert head[:4] == ["time [UTC]", "time [s]", "c0 [degree]", "c1 [m/s]"]
    assert "c5 [count]" in head and not any("_counts" in h for h in head)
    assert len(lines) == 1 + 135
    first = lines[1].split(",")
    assert first[0] == "2025-12-13T04:26:40.250Z" and first[1] == "0.000"
    assert lines[1 + 72].split(",")[2] == ""          # the gap: empty cells
    r = CliRunner().invoke(cli, ["export", str(h5), "--csv"])
    assert r.exit_code != 0 and "exists" in r.output
    assert pb.LOGGER_ID == 305419896


def test_the_units_ledl_writes_are_udunits():
    """What the parser accepts, the crew units it translates to and the nominal file's
    parse in UDUNITS-2 (CF readers); what it refuses as not UDUNITS does not."""
    udunits = pytest.importorskip("pyudunits2")
    system = udunits.UnitSystem.from_udunits2_xml()
    written = {u for u, _f in calfile.CREW_UNITS.values()}
    written |= {e.units for es in calfile.read(NOMINAL).entries.values() for e in es}
    written |= {"degree", "degree/s", "m s-2", "N m", "m/s", "V", "count", "rad", "1e-6",
                "kPa", "degC", "Hz"}
    for units in sorted(written):
        assert calfile.udunits_problem(units) is None, units
        system.unit(units)                                  # raises if not UDUNITS
    for units in ("deg", "deg/s", "furl", "m/ss"):
        assert calfile.udunits_problem(units) is not None
        with pytest.raises(Exception):  # noqa: B017 (pyudunits2 raises its own kinds)
            system.unit(units)


def test_csv_per_manoeuvre(dump_file):
    assert _convert(dump_file).exit_code == 0
    h5 = dump_file.parent / "flight-001.h5"
    from ledl.analysis.manoeuvres.find import Manoeuvre
    from ledl.analysis.manoeuvres.table import write_manoeuvre_table

    # a manoeuvre table (issue 13's), in place of the one convert found (none here)
    write_manoeuvre_table(h5, [Manoeuvre(1.0, 2.0, "rudder_doublet", verdict="estimation"),
                               Manoeuvre(4.0, 6.0, "steady_turn", verdict="qualitative")])
    out = dump_file.parent / "f1.csv"
    r = CliRunner().invoke(cli, ["export", str(h5), "--csv", "--out", str(out),
                                 "--per-manoeuvre"])
    assert r.exit_code == 0, r.output
    parts = sorted(dump_file.parent.glob("f1-m*.csv"))
    assert [p.name for p in parts] == ["f1-m01-rudder_doublet.csv", "f1-m02-steady_turn.csv"]
    assert len(parts[1].read_text().splitlines()) == 1 + 41     # 4.0 .. 6.0 s at 20 Hz
    assert len(out.read_text().splitlines()) == 1 + 150
