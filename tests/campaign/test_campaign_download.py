"""The one end-to-end run of the download hook: a small campaign flown onto one simulated
logger's memory (ledlsim.campaign: a truth per flight), downloaded as a user would with
the nominal calibration in the logger's folder; the catalogue is filled by the download
itself, with the conditions measured from the data matching what was flown, and a second
download reads nothing again."""
import shutil
import sqlite3

import pytest

from ledlmodel import rig
from ledlsim import campaign
from ledlsim.signals import DEFAULT_LOGGER_ID

NOMINAL = rig.__file__.replace("rig.py", "nominal_calibration.toml")
START = 1765612800.0


@pytest.fixture(scope="module")
def downloaded(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("flown")
    memory, truths, out = tmp / "memory.bin", tmp / "truth", tmp / "out"
    specs = [campaign.FlightSpec("rudder-doublet", speed=6.7, powered=False),  # 25 s each
             campaign.FlightSpec("rudder-doublet", speed=6.7, powered=True),
             campaign.FlightSpec("rudder-doublet", speed=8.9, powered=False)]
    flown = campaign.fly(memory, specs, truths, start_time=START)
    (out / str(DEFAULT_LOGGER_ID)).mkdir(parents=True)
    shutil.copyfile(NOMINAL, out / str(DEFAULT_LOGGER_ID) / "calibration.toml")
    campaign.download(memory, out)
    return out, flown, memory


def _rows(out, sql):
    db = sqlite3.connect(out / "campaign.sqlite")
    try:
        return db.execute(sql).fetchall()
    finally:
        db.close()


def test_the_download_fills_the_catalogue_with_the_measured_conditions(downloaded):
    out, flown, _ = downloaded
    rows = _rows(out, "SELECT number, trim_speed, powered FROM flights ORDER BY number")
    assert [r[0] for r in rows] == [f.number for f in flown]
    for (number, speed, powered), f in zip(rows, flown):
        assert speed == pytest.approx(f.spec.speed, abs=0.25), number   # nominal calibration
        assert powered == int(f.spec.powered), number
    verdicts = _rows(out, "SELECT verdict FROM manoeuvres WHERE type = 'rudder_doublet'")
    assert verdicts == [("estimation",)] * len(flown)


def test_a_second_download_reads_nothing_again(downloaded):
    out, flown, memory = downloaded
    before = _rows(out, "SELECT path, sha256, mtime_ns FROM provenance ORDER BY path")
    campaign.download(memory, out)
    assert _rows(out, "SELECT path, sha256, mtime_ns FROM provenance ORDER BY path") == before
    assert len(before) == len(flown)
