"""The rp2 board module (firmware/ledlfw/board_rp2.py), unchanged, on the MicroPython unix
port against the simulated parts (sim/ledlsim/parts): tests/rp2/board/test_*.py."""
import os
import subprocess
from pathlib import Path

import pytest

from micropython_runner import BIN, ROOT

BOARD_TESTS = sorted((ROOT / "tests" / "rp2" / "board").glob("test_*.py"))
PARTS = ROOT / "sim" / "ledlsim" / "parts"


def rp2_env():
    env = dict(os.environ)
    env["MICROPYPATH"] = os.pathsep.join(str(p) for p in (
        PARTS / "mpy", PARTS, ROOT / "firmware", ROOT / "tests" / "firmware",
        ROOT / "tests" / "rp2" / "board"))
    return env


@pytest.mark.parametrize("script", BOARD_TESTS, ids=lambda p: p.stem)
def test_rp2_board_on_micropython(script: Path, tmp_path):
    proc = subprocess.run([str(BIN / "micropython"), "-X", "heapsize=8M", str(script)],
                          env=rp2_env(), cwd=tmp_path, capture_output=True, text=True,
                          timeout=300)
    report = proc.stdout + proc.stderr
    assert proc.returncode == 0, report
    assert " passed, 0 failed" in proc.stdout, report
