"""The truth file and the calibration: counts convert back to engineering units."""

import h5py
import numpy as np
import pytest

from ledlmodel import calibration, scenario_source
from ledlmodel.tune import calm
from ledlmodel.sensors import NAMES, SensorConfig


def test_calibration_has_every_channel_in_table_order():
    cal = calibration()
    assert list(cal) == list(NAMES) and len(cal) == 16
    for c in cal.values():
        assert set(c) == {"units", "counts_per_unit", "offset_counts"}


def test_counts_convert_back_to_engineering_units():
    """Without noise, (counts - offset) / gain is the true value to half a count, once
    the analog filter has settled on a slow signal (steady turn, after 30 s)."""
    from ledlmodel import FlightSource
    src = FlightSource("steady-turn", params=calm(), sensor_config=SensorConfig(noise=False))
    c = src.next_ticks(int(src.seconds * 200)).astype(float)
    tr = src.truth()
    cal = calibration()
    sel = (tr["t"] > 30) & (tr["t"] < 40)
    for i, n in enumerate(NAMES):
        back = (c[sel, i] - cal[n]["offset_counts"]) / cal[n]["counts_per_unit"]
        lsb = 1 / cal[n]["counts_per_unit"]
        assert np.abs(back - tr["eng"][sel, i]).max() < 0.5 * lsb + 0.02 * np.ptp(
            tr["eng"][sel, i]) + 1e-9, n


def test_truth_file(tmp_path):
    src = scenario_source("day", seed=2)
    counts = src.next_ticks(5000)
    path = tmp_path / "truth.h5"
    src.write_truth(path)
    with h5py.File(path, "r") as f:
        assert f.attrs["scenario"] == "day" and f.attrs["seed"] == 2
        assert len(f["time"]) == 5000
        assert np.array_equal(f["counts"][:], counts)
        for name in ("beta", "p", "r", "phi", "u", "alpha", "q", "theta"):
            assert len(f["states"][name]) == 5000
        for name in ("de", "dr", "da"):
            assert name in f["inputs"]
        assert f["channels"]["gyro1"].attrs["axis"] == "z"
        assert f["channels"]["rwing"].attrs["units"] == "N m"
        st = f["modes/structural"][:]
        assert len(st) == 10 and st["freq_hz"][0] == pytest.approx(0.559)
        assert "short_period_freq_hz" in f["modes/rigid"].attrs
        assert list(f["events/tick"][:]) == src.event_marks[:len(f["events/tick"])]
        assert f["parameters"].attrs["airframe.Ix"] == 3920.0
        cal = {r["name"].decode(): r for r in f["calibration"][:]}
        assert cal["airspeed"]["counts_per_unit"] == pytest.approx(
            calibration()["airspeed"]["counts_per_unit"])
        assert f["states"]["beta"].dims[0][0].name == "/time"
