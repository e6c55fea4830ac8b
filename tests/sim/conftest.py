"""Fixtures for the simulator tests."""

import pytest

from simhelpers import Ptys



@pytest.fixture
def ptys():
    p = Ptys()
    yield p
    p.close()
