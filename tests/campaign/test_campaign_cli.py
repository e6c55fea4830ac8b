"""The campaign commands end to end on synthetic flight files: catalog, campaign (page
and JSON), find, tag, compare; the hooks after convert; bad input in one line."""
import json
import sqlite3
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner

import campaignfiles as cf
from ledl.cli import cli

sys.path.insert(0, str(Path(__file__).parents[1] / "host"))


def run(*args):
    return CliRunner().invoke(cli, [str(a) for a in args])


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    root = tmp_path_factory.mktemp("campaign")
    cf.campaign_folder(root, 8)
    return root


def test_campaign_page_and_json(folder, tmp_path):
    report = folder / "7" / "report"           # a debrief of the logger's folder
    report.mkdir(exist_ok=True)
    (report / "index.html").write_text("day page")
    (report / "flight-001.html").write_text("flight page")
    out = tmp_path / "campaign.json"
    r = run("campaign", folder, "--init", "--json", out)
    assert r.exit_code == 0, r.output
    assert (folder / "testplan.toml").exists()
    data = json.loads(out.read_text())
    assert len(data["flights"]) == 8 and len(data["manoeuvres"]) == 8 * len(cf.CARD)
    m = data["manoeuvres"][0]
    assert {"flight", "type", "verdict", "start", "end"} <= set(m)
    cov = {(c["input"], c["condition"]): c for c in data["coverage"]}
    towed = cov[("rudder_doublet", "towed")]       # flights 1, 3, 5, 7 glide
    assert towed["status"] == "complete" and towed["refly"] == 1
    slow = cov[("aileron_doublet", "powered_15mph")]           # flight 6 alone
    assert (slow["status"], slow["estimation"]) == ("flown (awaiting)", 1)
    assert cov[("elevator_sweep", "towed")]["status"] == "not flown"
    assert cov[("rudder_doublet", "long_liftwire")]["status"] == "not flown"
    d = data["derivatives"]["Cn_beta"]
    assert d["n"] == 8 and abs(d["mean"] - 0.0002) <= 3 * d["mean_bound"]
    assert len(d["per_flight"]) == 8 and {"flight", "estimate", "bound", "speed"} <= \
        set(d["per_flight"][0])
    assert "Cl_p" not in data["derivatives"]                   # held fixed
    page = (folder / "campaign" / "index.html").read_text()
    assert 'href="../7/report/index.html"' in page               # to the day page
    assert 'href="../7/report/flight-001.html"' in page          # to a flight page
    assert 'src="derivatives.png"' in page and (folder / "campaign" / "derivatives.png").exists()
    assert "Table 6 across flights" in page and "Unpowered towed flights" in page
    again = run("campaign", folder, "--init")
    assert again.exit_code == 1 and "exists" in again.output     # the card is kept


def test_find_filters_and_formats(folder):
    r = run("find", folder, "--type", "rudder_doublet", "--verdict", "refly")
    assert r.exit_code == 0, r.output
    assert r.output.strip().endswith("1 manoeuvres") and "7/flight-005.h5 #1" in r.output
    r = run("find", folder, "--type", "rudder_sweep", "--speed", "6.5:7.0", "--json")
    rows = json.loads(r.output)
    assert {x["flight"] for x in rows} == {"7/flight-003.h5", "7/flight-006.h5"}
    r = run("find", folder, "--verdict", "qualitative", "--csv")
    lines = r.output.strip().splitlines()
    assert lines[0].startswith("flight,number,type") and len(lines) == 2    # flight 7


def test_tag_then_find_by_tag(folder):
    path = folder / "7" / "flight-002.h5"
    r = run("tag", path, "liftwire=short", "pilot=anna")
    assert r.exit_code == 0 and "liftwire=short, pilot=anna" in r.output, r.output
    rows = json.loads(run("find", folder, "--tag", "liftwire=short", "--json").output)
    assert {x["flight"] for x in rows} == {"7/flight-002.h5"} and len(rows) == len(cf.CARD)
    assert run("tag", path, "--remove", "pilot").output.strip().endswith("liftwire=short")
    bad = run("tag", path, "liftwire")
    assert bad.exit_code == 1 and bad.output.count("\n") == 1 and "KEY=VALUE" in bad.output


def test_compare_overlays_one_type(folder, tmp_path):
    png = tmp_path / "c.png"
    r = run("compare", folder / "7" / "flight-001.h5", folder / "7" / "flight-002.h5",
            "--type", "rudder_doublet", "--out", png)
    assert r.exit_code == 0, r.output
    assert png.stat().st_size > 10000
    head, *rows = r.output.splitlines()
    assert "flight-001.h5" in head and "flight-002.h5" in head
    powered = next(x for x in rows if x.startswith("powered"))
    assert "no" in powered and "yes (1.99" in powered
    none = run("compare", folder / "7" / "flight-001.h5", "--type", "steady_turn")
    assert none.exit_code == 1 and "no steady_turn" in none.output


def test_bad_input_is_one_line(folder, tmp_path):
    r = run("find", tmp_path / "nowhere")
    assert r.exit_code == 2 and "no such folder" in r.output
    (tmp_path / "testplan.toml").write_text("[conditions.x\n")
    r = run("campaign", tmp_path)
    assert r.exit_code == 1 and "testplan.toml: not TOML" in r.output
    assert "Traceback" not in r.output
    r = run("find", folder, "--speed", "8:7")
    assert r.exit_code == 2


def test_convert_updates_the_catalogue_and_replaces_rows(tmp_path):
    import pagebuilder as pb
    from ledl import formats as f
    from ledl.store.dump import DumpWriter

    dump = tmp_path / "logger-305419896.dump"
    with DumpWriter(dump, pb.LOGGER_ID) as w:
        w.append(0, pb.config_area({"logger_id": pb.LOGGER_ID}), f.RecordStatus.RAW)
        for seq, raw in pb.flight_pages(1, 10, 150) + pb.flight_pages(2, 30, 120):
            w.append(f.page_address(seq), raw, f.RecordStatus.VERIFIED)
    out = tmp_path / "out"
    for force in ((), ("--force",)):
        r = run("convert", dump, "--out", out, *force)
        assert r.exit_code == 0, r.output
        db = sqlite3.connect(out / "campaign.sqlite")
        keys = [k for (k,) in db.execute("SELECT flight FROM flights ORDER BY flight")]
        assert keys == ["305419896/flight-001.h5", "305419896/flight-002.h5"]
        assert db.execute("SELECT COUNT(*) FROM provenance").fetchone()[0] == 2
        db.close()


def test_the_day_page_links_to_the_campaign_page_once_there_is_one(tmp_path):
    from types import SimpleNamespace

    from ledl.analysis.debrief.day import _campaign_link

    page = SimpleNamespace(html=tmp_path / "7" / "report" / "flight-001.html")
    assert _campaign_link([page]) == []
    (tmp_path / "campaign").mkdir()
    (tmp_path / "campaign" / "index.html").write_text("campaign")
    link, = _campaign_link([page])
    assert 'href="../../campaign/index.html"' in link
