"""Run the firmware's own tests (tests/firmware/test_*.py) on the MicroPython unix port."""
import subprocess
from pathlib import Path

import pytest

from micropython_runner import ROOT, micropython_cmd, micropython_env

FIRMWARE_TESTS = sorted((ROOT / "tests" / "firmware").glob("test_*.py"))


@pytest.mark.parametrize("script", FIRMWARE_TESTS, ids=lambda p: p.stem)
def test_on_micropython(script: Path, tmp_path):
    proc = subprocess.run(micropython_cmd() + [str(script)], env=micropython_env(),
                          cwd=tmp_path, capture_output=True, text=True, timeout=300)
    report = proc.stdout + proc.stderr
    assert proc.returncode == 0, report
    assert " passed, 0 failed" in proc.stdout, report
