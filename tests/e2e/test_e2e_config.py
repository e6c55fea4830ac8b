"""`ledl config`, `ledl clock` and `ledl start` against the real firmware: the channel
axes, ring mode, encoding and notes reach the next flight's header; the clock too."""
import json

import h5py
from click.testing import CliRunner

from ledl.cli import cli
from ledlsim.server import SimLogger


def _ledl(*args):
    return CliRunner().invoke(cli, [str(a) for a in args])


def test_config_reaches_the_next_flights_header(tmp_path):
    with SimLogger(speed=40) as sim:
        shown = _ledl("config", "--port", sim.port)
        assert shown.exit_code == 0 and json.loads(shown.output)["encoding"] == "arice"
        r = _ledl("config", "--port", sim.port, "--axis", "gyro1=y", "--axis", "accel2=none",
                  "--notes", "towed glide", "--stop-when-full", "--encoding", "plain")
        assert r.exit_code == 0, r.output
        cfg = json.loads(r.output)
        assert cfg["channels"][4]["axis"] == "y" and cfg["channels"][7]["axis"] is None
        assert cfg["ring"] is False and cfg["encoding"] == "plain"
        bad = _ledl("config", "--port", sim.port, "--axis", "nosuch=x")
        assert bad.exit_code == 2 and "no channel named nosuch" in bad.output
        assert _ledl("start", "--port", sim.port).exit_code == 0
        busy = _ledl("config", "--port", sim.port, "--notes", "x")
        assert busy.exit_code != 0 and "recording" in busy.output.lower()
        assert _ledl("stop", "--port", sim.port).exit_code == 0
        assert _ledl("clock", "--port", sim.port).output.strip() == "clock set"
        r = _ledl("download", "--no-report", "--port", sim.port, "--out", tmp_path)
        assert r.exit_code == 0, r.output
    with h5py.File(next(tmp_path.glob("*/flight-001.h5"))) as f:
        header = json.loads(f.attrs["header_json"])
        assert f.attrs["notes"] == "towed glide" and header["ring"] is False
        assert f["gyro1"].attrs["sensor_axis"] == "y"
        assert header["start_time"] is not None  # `ledl start` set the clock first
