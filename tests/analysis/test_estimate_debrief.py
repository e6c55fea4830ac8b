"""The debrief pack's estimate section: each axis's results beside the other, the
method and why, Table 6's layout, warnings, fit plots, the ailerons' adverse yaw."""
from click.testing import CliRunner

import flightgen as fg
from ledl.analysis.debrief.flight import context
from ledl.analysis.debrief.sections import estimate as section
from ledl.cli import cli

STILL = {"atmosphere.sigma_uv": 0, "atmosphere.sigma_w": 0, "control_through_boom": "false"}


def test_the_section_shows_each_axis_its_method_warnings_and_adverse_yaw(tmp_path):
    frames, src = fg.simulate("aileron-doublets", seed=2, overrides=STILL)
    path = fg.write_flight(tmp_path / "flight-001.h5", frames, axes=src.axes)
    r = CliRunner().invoke(cli, ["estimate", str(path), "--compare"])
    assert r.exit_code == 0, r.output
    ctx = context(path, tmp_path / "pack", "flight-001")
    ctx.img_dir.mkdir(parents=True)
    sec = section.section(ctx)
    html = "\n".join(sec.parts)
    assert "Lateral-directional" in html and "output error (still air)" in html
    assert "rigid" in html and "lag" in html and "Cl_da" in html
    assert "adverse: the nose swings against the roll" in html
    assert "Read with care" in html or "No warnings" in html
    assert [f.name for f in sec.files] == ["flight-001-estimate-lag.png"]
    assert sec.files[0].stat().st_size > 10_000


def test_a_flight_without_estimates_has_no_section(tmp_path):
    frames, _ = fg.simulate("rudder-doublet", seed=0, overrides=STILL, seconds=8)
    path = fg.write_flight(tmp_path / "flight-001.h5", frames)
    assert section.section(context(path, tmp_path / "pack", "flight-001")) is None
