"""The gyro and accelerometer mount through the whole chain (`ledl sim --axes`), the rig's
calibration in the longitudinal mount, and a campaign of flights on one memory, each with
its own truth (ledlsim.campaign). One logger memory per test, downloaded unpaced."""
import json

import h5py
import numpy as np
import pytest
from click.testing import CliRunner

from ledl.cli import cli
from ledlsim import campaign, server
from ledlsim.logger_proc import LoggerDied
from ledlsim.server import DEFAULT_LOGGER_ID, SimLogger

START = 1765600000
LATERAL = {"gyro1": "z", "gyro2": "x", "accel1": "y", "accel2": "z"}
LONGITUDINAL = {"gyro1": "y", "gyro2": "x", "accel1": "x", "accel2": "z"}


def _ledl(*args):
    r = CliRunner().invoke(cli, [str(a) for a in args])
    assert r.exit_code == 0, r.output + r.stderr
    return r


def _download(memory, out):
    with SimLogger(baud=0, memory=memory) as sim:
        _ledl("download", "--port", sim.port, "--out", out, "--no-report")
    return out / str(DEFAULT_LOGGER_ID)


def _axes(path):
    with h5py.File(path) as f:
        return {n: f[n].attrs["sensor_axis"] for n in LATERAL}


def test_the_longitudinal_mount_from_the_rig_to_the_flight_file(tmp_path):
    memory, sheet, out = tmp_path / "memory.bin", tmp_path / "sheet.toml", tmp_path / "out"
    args = server.build_parser().parse_args(["--scenario", "calibration", "--axes",
                                             "longitudinal"])
    assert args.axes == "longitudinal"
    with SimLogger(baud=0, scenario="calibration", axes="longitudinal", memory=memory,
                   start_time=START, sheet=sheet):
        pass
    assert "# mounted on the aircraft's y axis" in sheet.read_text()
    folder = _download(memory, out)
    assert _axes(folder / "flight-001.h5") == LONGITUDINAL
    _ledl("calibrate", folder / "flight-001.h5", "--sheet", sheet)   # fits in this mount
    # elevator doublets fly the longitudinal mount of their own; a rudder doublet after
    # them on the same logger is back in the lateral one
    truth = tmp_path / "truth.h5"
    with SimLogger(baud=0, flights=[25], scenario="elevator-doublets", memory=memory,
                   start_time=START + 3600, truth=truth):
        pass
    with SimLogger(baud=0, flights=[12], scenario="rudder-doublet", memory=memory,
                   start_time=START + 7200):
        pass
    _download(memory, out)
    assert _axes(folder / "flight-003.h5") == LATERAL
    with h5py.File(folder / "flight-002.h5") as f, h5py.File(truth) as t:
        assert {n: f[n].attrs["sensor_axis"] for n in LATERAL} == LONGITUDINAL
        assert json.loads(t.attrs["axes"]) == LONGITUDINAL
        assert f["gyro1"].attrs["units"] == "degree/s"            # calibrated
        time, q = f["time"][:], f["gyro1"][:]
        ax = f["accel1"][:]
        first = (time > 10) & (time < 14)                          # the first doublet
        assert np.ptp(q[first]) > 8                                # pitch rate, deg/s
        assert abs(np.mean(ax[time < 9])) < 0.3                    # m s-2 along x
        true_q = t["channels/gyro1"][:][::10][: len(q)]
    assert np.corrcoef(q[first], true_q[first])[0, 1] > 0.95


def test_a_campaign_on_one_memory_with_a_truth_per_flight(tmp_path):
    memory, truths, out = tmp_path / "memory.bin", tmp_path / "truth", tmp_path / "out"
    specs = campaign.matrix(scenarios=("rudder-doublet",), speeds=(6.7, 8.9),
                            powered=(False, True), seconds=12)[1:]
    specs.append(campaign.FlightSpec("elevator-doublets", speed=7.8, seconds=12, seed=3))
    flown = campaign.fly(memory, specs, truths, start_time=START)
    assert [f.number for f in flown] == [1, 2, 3, 4]
    more = campaign.fly(memory, [campaign.FlightSpec("rudder-doublet", 7.8, seconds=8)],
                        truths)
    assert more[0].number == 5 and more[0].start_time == flown[-1].start_time + campaign.GAP_S
    listed = campaign.manifest(truths)
    assert [f.spec for f in listed] == [f.spec for f in flown + more]
    folder = campaign.download(memory, out)
    for f in listed:
        path = folder / f"flight-{f.number:03d}.h5"
        with h5py.File(path) as h5, h5py.File(f.truth) as t:
            assert h5.attrs["start_time"].startswith("2025-12-13")
            start = json.loads(h5.attrs["header_json"])["start_time"]
            assert start == pytest.approx(f.start_time, abs=1)
            p = t["parameters"].attrs
            assert p["airframe.speed"] == f.spec.speed
            assert bool(t.attrs["powered"]) == bool(f.spec.powered)
            # the airspeed the logger recorded is the truth's, in counts
            cal = t["channels/airspeed"].attrs
            v = (h5["airspeed"][:].mean() - cal["offset_counts"]) / cal["counts_per_unit"]
            assert v == pytest.approx(f.spec.speed, abs=0.1)
            mount = LONGITUDINAL if f.spec.scenario == "elevator-doublets" else LATERAL
            assert {n: h5[n].attrs["sensor_axis"] for n in LATERAL} == mount
    with pytest.raises(ValueError, match="do not fit one memory"):
        campaign.fly(tmp_path / "m2.bin", campaign.matrix(seeds=range(3)), tmp_path / "t2")


def test_the_mount_needs_a_flight_model_scenario(capsys):
    assert server.main(["--axes", "longitudinal"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["ledl sim: --axes needs a flight-model scenario, not 'synthetic'"]


def test_the_firmware_refuses_a_mount_for_a_channel_it_has_not(tmp_path):
    with pytest.raises(LoggerDied, match="no channel nope"):
        SimLogger(baud=0, extra_args=("--axis", "nope=y")).start()
