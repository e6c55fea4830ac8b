"""Shared by the safety tests (issue 25): small dumps and flight files made in tmp_path
from tests/host/pagebuilder.py, the CLI runner and the one-line-error check."""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parents[1] / "host"))  # pagebuilder
sys.path.insert(0, str(Path(__file__).parent))  # safetyfiles
