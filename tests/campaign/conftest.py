"""Fixtures for the campaign tests: cheap synthetic flight files (campaignfiles.py) and,
for the one roll-up against the truth, flight-model flights (tests/analysis/flightgen.py)."""
import sys
from pathlib import Path

sys.path[:0] = [str(Path(__file__).parent), str(Path(__file__).parents[1] / "analysis")]
