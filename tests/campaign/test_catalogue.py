"""The catalogue (OUT/campaign.sqlite): an index of the files, made again from them alone
the same way twice; a flight converted or estimated again replaces its rows; a damaged
file is reported and skipped; the schema migrates forward."""
import shutil
import sqlite3

import h5py
import pytest
from click.testing import CliRunner

import campaignfiles as cf
from ledl.campaign import catalogue, schema, tags
from ledl.cli import cli


def _content(root):
    db = schema.connect(root / schema.FILE_NAME)
    try:
        return schema.content(db)
    finally:
        db.close()


def _rows(root, sql, args=()):
    db = sqlite3.connect(root / schema.FILE_NAME)
    try:
        return db.execute(sql, args).fetchall()
    finally:
        db.close()


@pytest.fixture(scope="module")
def template(tmp_path_factory):
    root = tmp_path_factory.mktemp("campaign")
    cf.campaign_folder(root, 6)
    return root


@pytest.fixture
def folder(template, tmp_path):
    """A fresh copy of six synthetic flights (made once for the module)."""
    shutil.copytree(template, tmp_path / "out")
    return tmp_path / "out"


def test_rebuilt_twice_the_same_and_deleting_it_loses_nothing(folder):
    tags.write_tags(folder / "7" / "flight-002.h5", {"liftwire": "short"})
    first = catalogue.update(folder)
    assert (first.flights, first.read, first.skipped) == (6, 6, [])
    updated = _content(folder)
    (folder / schema.FILE_NAME).unlink()
    catalogue.rebuild(folder)
    once = _content(folder)
    catalogue.rebuild(folder)
    assert once == _content(folder) == updated
    assert len(once["manoeuvres"][1]) == 6 * len(cf.CARD)
    assert ("7/flight-002.h5", "liftwire", "short") in once["tags"][1]
    assert not list(folder.glob(".campaign.sqlite*"))


def test_only_changed_files_are_read(folder):
    catalogue.update(folder)
    path = folder / "7" / "flight-003.h5"
    path.touch()                             # newer, same bytes: hashed, not read
    again = catalogue.update(folder)
    assert (again.read, again.unchanged) == (0, 6)
    cf.write_synthetic(path, 3, speed=8.9, seed=99)
    again = catalogue.update(folder)
    assert (again.read, again.unchanged, again.flights) == (1, 5, 6)


def test_a_flight_converted_again_replaces_its_rows(folder):
    catalogue.update(folder)
    path = folder / "7" / "flight-004.h5"
    verdicts = ["refly", "qualitative", "estimation", "estimation", "refly"]
    cf.write_synthetic(path, 4, speed=6.7, verdicts=verdicts)
    catalogue.update(folder)
    got = _rows(folder, "SELECT number, verdict FROM manoeuvres WHERE flight = ? "
                        "ORDER BY number", ("7/flight-004.h5",))
    assert got == list(enumerate(verdicts, 1))
    assert _rows(folder, "SELECT COUNT(*) FROM manoeuvres")[0][0] == 6 * len(cf.CARD)
    assert _rows(folder, "SELECT COUNT(*) FROM flights")[0][0] == 6


def test_a_flight_estimated_again_replaces_its_estimates(folder):
    catalogue.update(folder)
    path = folder / "7" / "flight-005.h5"
    from ledl.analysis.estimate.results import write_hdf5

    write_hdf5(path, {"lag": cf.estimate_data({"Cn_beta": (0.0003, 1e-5)}, 7.8)})
    catalogue.update(folder)
    rows = _rows(folder, "SELECT parameter, estimate, bound FROM estimates WHERE flight = ? "
                         "AND model = 'lag'", ("7/flight-005.h5",))
    assert rows == [("Cn_beta", 0.0003, 1e-5)]


def test_tags_survive_a_conversion_that_rewrites_the_file(folder):
    path = folder / "7" / "flight-001.h5"
    tags.write_tags(path, {"liftwire": "long"})
    catalogue.update(folder)
    cf.write_synthetic(path, 1, seed=5)      # convert --force: a new file, no tags
    report = catalogue.update(folder)
    assert any("kept across its re-conversion" in n for n in report.notes)
    with h5py.File(path, "r") as h5:
        assert tags.read_tags(dict(h5.attrs)) == {"liftwire": "long"}
    assert _rows(folder, "SELECT key, value FROM tags") == [("liftwire", "long")]
    assert catalogue.update(folder).read == 0


def test_a_damaged_file_among_good_ones_is_reported_and_skipped(folder):
    (folder / "7" / "flight-007.h5").write_bytes(b"not hdf5 at all" * 50)
    good = (folder / "7" / "flight-002.h5").read_bytes()
    (folder / "7" / "flight-008.h5").write_bytes(good[: len(good) // 3])   # cut short
    r = CliRunner().invoke(cli, ["catalog", str(folder)])
    assert r.exit_code == 0, r.output
    assert "6 flights" in r.output and "2 skipped" in r.output
    assert "warning: skipped 7/flight-007.h5" in r.output
    assert "warning: skipped 7/flight-008.h5" in r.output
    skipped = _rows(folder, "SELECT path FROM provenance WHERE problem IS NOT NULL")
    assert sorted(skipped) == [("7/flight-007.h5",), ("7/flight-008.h5",)]


def test_files_gone_lose_their_rows(folder):
    catalogue.update(folder)
    (folder / "7" / "flight-006.h5").unlink()
    report = catalogue.update(folder)
    assert (report.removed, report.flights) == (1, 5)
    assert not _rows(folder, "SELECT * FROM manoeuvres WHERE flight = '7/flight-006.h5'")


def test_measured_conditions(tmp_path):
    towed = cf.write_synthetic(tmp_path / "7" / "flight-001.h5", 1, speed=6.7, notes="towed")
    powered = cf.write_synthetic(tmp_path / "7" / "flight-002.h5", 2, speed=8.9, powered=True)
    catalogue.update(tmp_path)
    rows = dict((r[0], r[1:]) for r in _rows(
        tmp_path, "SELECT flight, trim_speed, powered, pedal_hz, launch, mount FROM flights"))
    speed, on, hz, launch, mount = rows["7/flight-001.h5"]
    assert abs(speed - 6.7) < 0.02 and on == 0 and hz is None and launch == "towed"
    assert mount == "lateral"
    speed, on, hz, launch, _ = rows["7/flight-002.h5"]
    assert abs(speed - 8.9) < 0.02 and on == 1 and abs(hz - cf.PEDAL_HZ) < 0.05
    assert launch is None
    assert towed.exists() and powered.exists()


def test_schema_migrates_forward_and_refuses_a_newer_one(tmp_path):
    path = tmp_path / schema.FILE_NAME
    old = schema.connect(path, upto=1)
    old.execute("INSERT INTO provenance VALUES ('7/flight-001.h5', 'abc', 1, 2, '0.1.0', "
                "'0.1.0', NULL)")
    old.close()
    db = schema.connect(path)
    assert db.execute("PRAGMA user_version").fetchone()[0] == schema.VERSION == 2
    assert db.execute("SELECT path, sha256 FROM provenance").fetchall() == \
        [("7/flight-001.h5", None)]           # stale: read again at the next update
    assert "tags" in [r[1] for r in db.execute("PRAGMA table_info(flights)")]
    db.execute(f"PRAGMA user_version = {schema.VERSION + 1}")
    db.close()
    with pytest.raises(schema.CatalogueError, match="newer than this ledl"):
        schema.connect(path)
    path.write_bytes(b"garbage" * 200)
    with pytest.raises(schema.CatalogueError, match="not a ledl catalogue"):
        schema.connect(path)


def test_the_roll_up_holds_both_axes_of_a_model_kind(folder):
    """A lateral and a longitudinal lag-model estimate in one flight: Table 6 across
    flights rolls both up (their keys differ, results.result_key), rigid ones stay out."""
    from ledl.analysis.estimate.results import write_hdf5
    from ledl.campaign import summary

    path = folder / "7" / "flight-005.h5"
    lon = cf.estimate_data({"CL_alpha": (6.2, 0.3), "Cm_q": (-35.0, 4.0)}, 7.8)
    lon["axis"] = "longitudinal"
    write_hdf5(path, {"lag": cf.estimate_data({"Cn_beta": (0.0003, 1e-5)}, 7.8),
                      "longitudinal-lag": lon,
                      "longitudinal-rigid": cf.estimate_data({"CL_alpha": (9.0, 0.3)}, 7.8)})
    catalogue.update(folder)
    db = sqlite3.connect(folder / "campaign.sqlite")
    rows = {(r["parameter"], r["estimate"]) for r in summary.estimates(db, "lag")
            if r["flight"] == "7/flight-005.h5"}
    assert rows == {("Cn_beta", 0.0003), ("CL_alpha", 6.2), ("Cm_q", -35.0)}
