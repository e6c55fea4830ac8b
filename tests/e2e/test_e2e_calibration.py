"""Engineering units end to end: the rig's calibration run on the simulated logger
(`ledl sim --scenario calibration --sheet FILE`), downloaded, fitted with `ledl calibrate`,
then a steady turn on the same logger downloaded in engineering units (docs/CALIBRATION.md).
The simulated sensors' true gains are for checking only."""
import json
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest
import xarray as xr
from click.testing import CliRunner

from ledl.analysis.calibration import file as calfile
from ledl.cli import cli
from ledlmodel import calibration as true_calibration
from ledlmodel import rig
from ledlsim.server import DEFAULT_LOGGER_ID, SimLogger

START = 1765600000
NOMINAL = Path(rig.__file__).with_name("nominal_calibration.toml")
G = {"accel1": 9.80665, "accel2": 9.80665}     # the model's "g" in the host's m s-2


def _ledl(*args):
    return CliRunner().invoke(cli, [str(a) for a in args])


def _sim_process(*args):
    exe = shutil.which("ledl", path=str(Path(sys.executable).parent))
    return subprocess.Popen([exe, "sim", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


@pytest.fixture(scope="module")
def calibrated(tmp_path_factory):
    """`ledl sim --scenario calibration --sheet` downloaded and fitted; then a steady turn
    recorded by the same logger (same memory) and downloaded into the same folder."""
    tmp = tmp_path_factory.mktemp("cal")
    sheet, memory, out = tmp / "sheet.toml", tmp / "memory.bin", tmp / "out"
    proc = _sim_process("--scenario", "calibration", "--sheet", sheet, "--memory", memory,
                        "--speed", "40", "--start-time", str(START))
    try:
        port = proc.stdout.readline().strip()
        assert port.startswith("/dev/"), proc.stderr.read()
        r = _ledl("download", "--no-report", "--port", port, "--out", out)
        assert r.exit_code == 0, r.output + r.stderr
    finally:
        proc.send_signal(signal.SIGTERM)
        proc.communicate(timeout=30)
    folder = out / str(DEFAULT_LOGGER_ID)
    fitted = _ledl("calibrate", folder / "flight-001.h5", "--sheet", sheet)
    assert fitted.exit_code == 0, fitted.output + fitted.stderr
    truth = tmp / "turn-truth.h5"
    with SimLogger(flights=[50], speed=40, scenario="steady-turn", memory=memory,
                   start_time=START + 3600, truth=truth) as sim:
        r = _ledl("download", "--no-report", "--port", sim.port, "--out", out)
        assert r.exit_code == 0, r.output + r.stderr
    return dict(folder=folder, sheet=sheet, fitted=fitted, truth=truth, tmp=tmp)


def test_the_fit_recovers_each_sensor(calibrated):
    cal = calfile.read(calibrated["folder"] / "calibration.toml")
    true = true_calibration(DEFAULT_LOGGER_ID)
    nominal = true_calibration(None)
    assert sorted(cal.entries) == sorted(true)                    # all 16 on the sheet
    worst_gain = worst_offset = 0.0
    for name, entries in cal.entries.items():
        (e,) = entries
        c0, c1 = e.coefficients
        gain, offset = G.get(name, 1.0) / c1, -c0 / c1         # counts per unit, zero counts
        t = true[name]
        worst_gain = max(worst_gain, abs(gain / t["counts_per_unit"] - 1))
        worst_offset = max(worst_offset, abs(offset - t["offset_counts"]))
        assert abs(gain / t["counts_per_unit"] - 1) < 0.005, name
        assert abs(offset - t["offset_counts"]) < 2, name
        assert e.date.timestamp() == START and e.units != "count"
    # the logger's sensors are measurably off their datasheet values
    off = [abs(true[n]["counts_per_unit"] / nominal[n]["counts_per_unit"] - 1)
           for n in true if n != "spare"]
    assert max(off) > 0.02
    print(f"worst gain error {worst_gain:.5f}, worst offset error {worst_offset:.2f} counts")
    out = calibrated["fitted"].output
    assert "residuals rms" in out and "mark  11" in out


def test_a_ratiometric_fit_keeps_the_reference_reading(calibrated, tmp_path):
    other = tmp_path / "ratio.toml"
    r = _ledl("calibrate", calibrated["folder"] / "flight-001.h5", "--channel", "rwing",
              "--points", "0,500,1000,1500,2000", "--marks", "21,22,23,24,25",
              "--units", "N m", "--ratiometric", "--out", other)
    assert r.exit_code == 0, r.stderr
    (e,) = calfile.read(other).entries["rwing"]
    true = true_calibration(DEFAULT_LOGGER_ID)
    assert e.ratiometric and e.vref_counts == pytest.approx(
        2.5 * true["vref"]["counts_per_unit"], abs=0.5)
    assert 1 / e.coefficients[1] == pytest.approx(true["rwing"]["counts_per_unit"], rel=0.005)


def _mean(path, name, t0=30, t1=44, group=""):
    with h5py.File(path) as f:
        t = f["time"][:]
        x = f[group + name][:]
    return float(x[(t > t0) & (t < t1)].mean())


def test_a_steady_turn_reads_its_true_yaw_rate(calibrated):
    flight = calibrated["folder"] / "flight-002.h5"
    true_r = _mean(calibrated["truth"], "gyro1", group="channels/")
    got = _mean(flight, "gyro1")
    assert true_r > 2.5                                           # deg/s, into the turn
    assert abs(got / true_r - 1) < 0.02, (got, true_r)
    with h5py.File(flight) as f:
        order = json.loads(f.attrs["header_json"])["channels"]
        names = [c["name"] for c in order]
        assert len(names) == 16
        for n in names:
            units = f[n].attrs["units"]
            assert units not in ("count", b"count") and f[n].dtype == np.float64, n
            assert f[n + "_counts"].dtype == np.int16
        assert f["gyro1"].attrs["units"] == "degree/s"
        assert f["accel2"].attrs["units"] == "m s-2"
        assert abs(_mean(flight, "accel2") - 9.80665) < 0.1         # ~1 g in the turn
    # the datasheet's nominal calibration reads it measurably wrong
    other = calibrated["tmp"] / "nominal"
    shutil.copytree(calibrated["folder"], other)
    r = _ledl("convert", other / f"logger-{DEFAULT_LOGGER_ID}.dump", "--force",
              "--calibration", NOMINAL)
    assert r.exit_code == 0, r.output + r.stderr
    nominal_r = _mean(other / "flight-002.h5", "gyro1")
    assert abs(nominal_r / true_r - 1) > 0.05, (nominal_r, true_r)
    print(f"yaw rate: true {true_r:.4f}, calibrated {got:.4f}, nominal {nominal_r:.4f} deg/s")


def test_xarray_gives_engineering_units(calibrated):
    with xr.open_dataset(calibrated["folder"] / "flight-002.h5", engine="h5netcdf") as ds:
        assert ds["rudder"].attrs["units"] == "degree"
        assert ds["rwing"].attrs["units"] == "N m"
        assert ds["rudder_counts"].attrs["units"] == "count"
        assert ds["gyro1"].attrs["calibration_date"].startswith("2025-12-13")
        assert float(ds["airspeed"].mean()) == pytest.approx(7.8, abs=0.5)


def test_the_calibration_flight_itself_was_updated_by_the_next_download(calibrated):
    with h5py.File(calibrated["folder"] / "flight-001.h5") as f:
        assert f["rudder"].attrs["units"] == "degree"


def _bad_run(tmp_path, faults):
    sheet = tmp_path / "sheet.toml"            # faults as `ledl sim --rig-fault` takes them
    with SimLogger(speed=40, scenario="calibration", start_time=START, sheet=sheet,
                   rig_faults=faults) as sim:
        r = _ledl("download", "--no-report", "--port", sim.port, "--out", tmp_path)
        assert r.exit_code == 0, r.output + r.stderr
    return tmp_path / str(DEFAULT_LOGGER_ID) / "flight-001.h5", sheet


def test_bad_calibration_runs_are_refused_with_the_reason(tmp_path):
    flight, sheet = _bad_run(tmp_path, ["slip:rudder:4:1.5", "reversed:aileron"])
    r = _ledl("calibrate", flight, "--sheet", sheet)
    assert r.exit_code == 6, r.output + r.stderr
    assert "rudder: not steady: after mark 4" in r.stderr
    assert "aileron: reversed sensor" in r.stderr
    cal = calfile.read(flight.parent / "calibration.toml")
    assert "rudder" not in cal.entries and "aileron" not in cal.entries
    assert len(cal.entries) == 14                                 # the good ones are kept
    for args, words in (
            (("--points", "-10,10", "--marks", "1,5"), "too few points: 2"),
            (("--points", "-10,-5,5,0,10", "--marks", "1,2,3,4,5"), "non-monotone"),
            (("--points", "-10,-5,0,5,12", "--marks", "1,2,3,4,5"), "point off the line"),
            (("--points", "10,5,0,-5,-10", "--marks", "1,2,3,4,5"), "reversed sensor"),
            (("--points", "-10,-5,0,5,10"), "35 marks")):
        r = _ledl("calibrate", flight, "--channel", "elevator", *args)
        assert r.exit_code in (2, 6) and words in r.stderr + r.output, (args, r.stderr)
    r = _ledl("calibrate", flight, "--channel", "elevator", "--points", "-10,-5,0,5,10",
              "--marks", "1,2,3,4,5", "--tolerance", "0.5")
    assert r.exit_code == 0, r.stderr


def test_new_entries_are_added_to_the_file_as_a_person_left_it(calibrated, tmp_path):
    path = tmp_path / "campaign.toml"
    path.write_text("# spring campaign, rudder pot replaced in May  (a person's note)\n"
                    f"logger_id = {DEFAULT_LOGGER_ID}\n\n[[channels.rudder]]\n"
                    'date = 2025-01-01\nunits = "degree"\ncoefficients = [-27.0, 0.0132]\n')
    args = ("calibrate", calibrated["folder"] / "flight-001.h5", "--channel", "rudder",
            "--points", "-10,-5,0,5,10", "--marks", "1,2,3,4,5", "--out", path)
    assert _ledl(*args).exit_code == 0
    text = path.read_text()
    assert text.startswith("# spring campaign") and text.count("[[channels.rudder]]") == 2
    assert [e.date.year for e in calfile.read(path).entries["rudder"]] == [2025, 2025]
    assert _ledl(*args).exit_code == 0                 # a refit of the same recording
    assert len(calfile.read(path).entries["rudder"]) == 2
    assert path.with_name("campaign.toml.bak").read_text() == text


def test_a_bad_rig_fault_is_one_line():
    proc = _sim_process("--scenario", "calibration", "--rig-fault", "slip:rudder")
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 1 and out == "" and "slip:CHANNEL:POINT:DELTA" in err
    assert "Traceback" not in err
    with pytest.raises(ValueError, match="no channel"):
        rig.CalibrationSource(faults=["reversed:tail"])
