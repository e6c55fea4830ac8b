"""Paths and a command line for running scripts on the MicroPython unix port in tests."""
import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FIRMWARE = ROOT / "firmware"
BIN = Path(sys.executable).parent


def micropython_cmd():
    return [str(BIN / "micropython"), "-X", "heapsize=16M"]


def micropython_env():
    env = dict(os.environ)
    env["MICROPYPATH"] = os.pathsep.join(
        [str(FIRMWARE), str(ROOT / "tests" / "firmware"), ".frozen"])
    return env
