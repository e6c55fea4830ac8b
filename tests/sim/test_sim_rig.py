"""Each simulated logger's own sensors, the rig's calibration run and its sheet, the nominal
calibration file, and ratiometric correction of a drifting ADC reference."""
import numpy as np
import pytest

from ledl.analysis.calibration import file as calfile, sheet as calsheet
from ledl.analysis.calibration import convert as hostcal
from ledlmodel import FlightSource, calibration, nominal, rig, sensors
from ledlmodel.tune import calm

NOMINAL_FILE = rig.__file__.replace("rig.py", "nominal_calibration.toml")


def test_each_logger_has_its_own_sensors_within_their_tolerances():
    a, b, ideal = sensors.parts(7), sensors.parts(8), sensors.parts(None)
    assert np.array_equal(sensors.parts(7).gain, a.gain)          # seeded by the logger id
    assert not np.allclose(a.gain, b.gain)
    tol = np.array([sensors.TOLERANCE[n] for n in sensors.NAMES])
    for p in (a, b):
        assert np.all(np.abs(p.gain / ideal.gain - 1) <= tol[:, 0] + 1e-12)
        assert np.all(np.abs(p.offset - ideal.offset) <= tol[:, 1] + 1e-12)
        assert abs(p.adc_ref / sensors.VREF - 1) <= sensors.ADC_REF_TOLERANCE
    assert calibration() == calibration(None)
    assert calibration(7)["gyro1"]["counts_per_unit"] != calibration()["gyro1"]["counts_per_unit"]


def test_the_nominal_file_is_the_datasheet_values():
    with open(NOMINAL_FILE) as fh:
        assert fh.read() == nominal.text()       # python -m ledlmodel.nominal made it
    cal = calfile.read(NOMINAL_FILE)
    ideal = calibration(None)
    for name, (e,) in cal.entries.items():
        factor = 9.80665 if ideal[name]["units"] == "g" else 1.0
        counts = np.array([1000.0, 3000.0])
        want = (counts - ideal[name]["offset_counts"]) / ideal[name]["counts_per_unit"]
        assert np.allclose(hostcal.convert(e, counts), want * factor), name


def test_the_rig_holds_what_its_sheet_says():
    src = rig.CalibrationSource(logger_id=5, sensor_config=sensors.SensorConfig(noise=False))
    counts = src.next_ticks(int(src.seconds * 200))
    sheet = calsheet.parse(src.sheet())
    assert sorted(sheet.channels) == sorted(sensors.NAMES)
    assert len(src.event_marks) == 35
    true = calibration(5)
    for name, ch in sheet.channels.items():
        i = sensors.NAMES.index(name)
        factor = 9.80665 if true[name]["units"] == "g" else 1.0
        for mark, value in zip(ch.marks, ch.values):
            tick = src.event_marks[mark - 1]
            held = counts[tick + 100:tick + 500, i].astype(float)   # 0.5-2.5 s after
            back = (held.mean() - true[name]["offset_counts"]) / true[name]["counts_per_unit"]
            assert back * factor == pytest.approx(value, abs=0.6 / true[name][
                "counts_per_unit"] * factor), (name, mark)
            assert np.ptp(held) <= 1


def test_ratiometric_correction_cancels_a_drifting_reference():
    """The ADC's reference falls 2 % a minute: every count reads high by as much, and the
    2.5 V vref channel sees it. Corrected against vref, the loads read true."""
    lid = 11
    src = FlightSource("steady-turn", params=calm(), logger_id=lid,
                       sensor_config=sensors.SensorConfig(adc_ref_drift_per_min=-0.02))
    counts = src.next_ticks(60 * 200).astype(float)
    tr = src.truth()
    true = calibration(lid)
    col = sensors.NAMES.index
    vref = hostcal.smooth_reference(counts[:, col("vref")], 200)
    vref_cal = 2.5 * true["vref"]["counts_per_unit"]          # what it read when calibrated
    end = tr["t"] > 50
    for name in ("rwing", "gyro1", "airspeed"):
        t = true[name]
        coeffs = [-t["offset_counts"] / t["counts_per_unit"], 1 / t["counts_per_unit"]]
        plain = calfile.Entry(name, None, "1", coefficients=tuple(coeffs))
        ratio = calfile.Entry(name, None, "1", coefficients=tuple(coeffs), ratiometric=True,
                              vref_counts=vref_cal)
        x = counts[:, col(name)]
        err_plain = np.mean(hostcal.convert(plain, x)[end] - tr["eng"][end, col(name)])
        err_ratio = np.mean(hostcal.convert(ratio, x, vref)[end] - tr["eng"][end, col(name)])
        lsb = 1 / t["counts_per_unit"]
        assert abs(err_plain) > 15 * lsb, (name, err_plain)          # the drift reads as load
        assert abs(err_ratio) < 1.5 * lsb, (name, err_ratio)


def test_same_seed_same_run_whatever_the_block_size():
    a = rig.CalibrationSource(seed=3, logger_id=9).next_ticks(9000)
    src = rig.CalibrationSource(seed=3, logger_id=9)
    b = np.concatenate([src.next_ticks(n) for n in (1, 199, 4000, 4800)])
    assert np.array_equal(a, b)
    assert np.array_equal(src.truth()["counts"], b) and len(src.truth()["eng"]) == 9000
