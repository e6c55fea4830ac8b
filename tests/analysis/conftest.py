"""Fixtures for the analysis tests: the flight model's `day` flown by the simulated
logger and downloaded through a real pty (once per session), and flight files made
straight from the flight model (flightgen.py) for the variations."""
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

import dayflights as flightgen  # noqa: E402


@pytest.fixture(scope="session")
def day_download(tmp_path_factory):
    """(logger folder, flight file, truth file) of a `day` flight, seed 5, downloaded."""
    from click.testing import CliRunner

    from ledl.cli import cli
    from ledlsim.server import SimLogger

    out = tmp_path_factory.mktemp("day")
    truth = out / "truth.h5"
    seconds = flightgen.day_seconds()
    with SimLogger(flights=[seconds], speed=40, scenario="day", seed=5,
                   start_time=1765600000, truth=truth) as sim:
        r = CliRunner().invoke(cli, ["download", "--no-report",
                                     "--port", sim.port, "--out", str(out)])
        assert r.exit_code == 0, r.output
    h5 = next(out.glob("*/flight-001.h5"))
    return h5.parent, h5, truth


@pytest.fixture(scope="session")
def day_file(tmp_path_factory):
    """A calibrated `day` flight file (seed 0) and the scenario's manoeuvres."""
    path = tmp_path_factory.mktemp("dayfile") / "flight-001.h5"
    return flightgen.day_flight(path, seed=0, calibrated=True)
