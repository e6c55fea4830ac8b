"""Fixtures for the host tests: pages, dumps and a fake logger on a pty."""
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))  # pagebuilder, fakelogger

import pagebuilder as pb  # noqa: E402

from ledl import formats as f  # noqa: E402
from ledl.store.dump import DumpWriter  # noqa: E402


def two_flights():
    """Flight 1: 150 frames with two marks, ended. Flight 2: 130 frames and a gap, cut."""
    first = pb.flight_pages(1, 10, 150, marks=(12, 100))
    second = pb.flight_pages(2, 10 + len(first), 130, gap=(70, 5), end=False)
    return first + second


@pytest.fixture
def pages():
    return two_flights()


@pytest.fixture
def dump_file(tmp_path, pages):
    path = tmp_path / "logger-305419896.dump"
    with DumpWriter(path, pb.LOGGER_ID) as w:
        w.append(0, pb.config_area({"logger_id": pb.LOGGER_ID}), f.RecordStatus.RAW)
        for seq, raw in pages:
            w.append(f.page_address(seq), raw, f.RecordStatus.VERIFIED)
    return path


@pytest.fixture
def fake_logger(pages):
    from fakelogger import FakeLogger

    logger = FakeLogger(pb.memory_image(pages, {"logger_id": pb.LOGGER_ID}))
    yield logger
    logger.close()
