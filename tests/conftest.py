"""Shared test fixtures: paths to the repository, the venv's MicroPython, the firmware."""
import os
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
FIRMWARE = ROOT / "firmware"
BIN = Path(sys.executable).parent


def micropython_cmd():
    return [str(BIN / "micropython"), "-X", "heapsize=4M"]


def micropython_env():
    env = dict(os.environ)
    env["MICROPYPATH"] = os.pathsep.join(
        [str(FIRMWARE), str(ROOT / "tests" / "firmware"), ".frozen"])
    return env


@pytest.fixture
def root():
    return ROOT

# tests/firmware/ holds MicroPython scripts; test_firmware.py runs them on the unix port
collect_ignore_glob = ["firmware/*"]
