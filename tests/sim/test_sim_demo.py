"""The demo end to end (fast: 20x speed, a 10 s flight): simulator, `ledl download`,
HDF5, summary, debrief pack."""

import importlib.util

import pytest

from ledlsim import demo
from ledlsim.logger_proc import FIRMWARE_MAIN

pytestmark = pytest.mark.skipif(
    not FIRMWARE_MAIN.exists() or importlib.util.find_spec("ledl.cli") is None,
    reason="needs the firmware and the host tools")


def test_demo_downloads_and_summarises(tmp_path, capfd):
    out = tmp_path / "demo-out"
    assert demo.main(["--out", str(out), "--flight", "10", "--speed", "20"]) == 0
    text = capfd.readouterr().out
    files = list(out.rglob("*.h5"))
    assert len(files) == 1
    assert "rwing" in text and "airspeed" in text and "200 frames" in text
    assert "debrief pack: open file://" in text
    assert (files[0].parent / "report" / "index.html").is_file()
