"""Page checking against pages built from FORMAT.md (pagebuilder)."""
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import pagebuilder as pb
from ledl.store.pages import PageStatus, check_config_area, check_page, header_json

DATA = pb.build_page(42, 3, first_frame=120, samples=pb.ramp(60, 16, 120),
                     events=[(130, pb.MARK, 1, 1), (180, pb.GAP, 0, 4)])


def test_valid_data_page():
    info = check_page(DATA)
    assert info.status is PageStatus.VALID
    assert (info.seq, info.flight, info.kind, info.encoding) == (42, 3, 2, 1)
    assert (info.n_channels, info.first_frame, info.n_frames) == (16, 120, 60)
    assert info.events == ((130, 1, 1, 1), (180, 2, 0, 4))
    samples = np.frombuffer(info.payload, "<i2").reshape(60, 16)
    assert (samples == pb.ramp(60, 16, 120)).all()


def test_header_page_json():
    info = check_page(pb.build_page(1, 5, kind=1))
    assert info.valid and info.kind == 1 and info.n_frames == 0
    assert header_json(info)["flight"] == 5


def test_empty_page():
    assert check_page(bytes(2048)).status is PageStatus.EMPTY
    assert check_page(b"\xff" * 2048).status is PageStatus.EMPTY


def test_wrong_size_is_a_format_error():
    from ledl.errors import FormatError

    with pytest.raises(FormatError):
        check_page(bytes(100))


# Header after the magic, slot A (the only commit), the two used events, the payload.
COVERED = list(range(4, 36)) + list(range(48, 64)) + list(range(128, 128 + 1920))


@settings(max_examples=200, deadline=None)
@given(st.sampled_from(COVERED), st.integers(1, 255))
def test_any_flip_in_covered_bytes_damages(position, mask):
    """One changed byte in the header, slots, used events or payload: no valid commit."""
    page = bytearray(DATA)
    page[position] ^= mask
    info = check_page(bytes(page))
    assert info.status is PageStatus.DAMAGED


def test_flip_beyond_coverage_is_ignored():
    page = bytearray(pb.build_page(7, 1, samples=pb.ramp(10)))  # 320 payload bytes
    page[128 + 400] ^= 0xFF  # beyond payload_len
    page[48 + 8 * 5] ^= 0xFF  # an event entry beyond n_events
    info = check_page(bytes(page))
    assert info.valid and info.n_frames == 10


def test_torn_newest_slot_falls_back_to_older_commit():
    # Three commits: 10 frames (slot A, commit 0), 20 (slot B, 1), 30 (slot A, 2).
    page = bytearray(pb.build_page(9, 1, samples=pb.ramp(30), commits=[(10, 0), (20, 0), (30, 0)]))
    assert check_page(bytes(page)).n_frames == 30
    page[24 + 11] ^= 0x01  # tear slot A (commit 2)
    info = check_page(bytes(page))
    assert info.valid and info.n_frames == 20 and info.commit == 1


def test_newest_slot_wins_across_commit_wraparound():
    commits = [(i % 30 + 1, 0) for i in range(257)]  # commit numbers wrap at 256
    page = pb.build_page(9, 1, samples=pb.ramp(30), commits=commits)
    info = check_page(page)
    assert info.commit == 256 % 256 and info.n_frames == commits[-1][0]


@settings(max_examples=50, deadline=None)
@given(st.lists(st.integers(0, 60), min_size=1, max_size=8))
def test_growing_commits_newest_visible(frames):
    frames = sorted(frames)
    page = pb.build_page(3, 1, samples=pb.ramp(frames[-1]), commits=[(n, 0) for n in frames])
    assert check_page(page).n_frames == frames[-1]


def test_inconsistent_payload_len_is_damaged():
    page = pb.build_page(3, 1, samples=pb.ramp(5), n_channels=16)
    bad = pb.build_page(3, 1, samples=pb.ramp(5, 8), n_channels=8)
    assert check_page(page).valid and check_page(bad).valid
    # Claim 16 channels but commit 8-channel sized payload: CRC valid, content not.
    import struct
    import zlib
    raw = bytearray(bad)
    raw[7] = 16
    slot = bytes(raw[24:32])
    raw[32:36] = struct.pack("<I", zlib.crc32(bytes(raw[:24]) + slot + bytes(raw[128:128 + 80])))
    info = check_page(bytes(raw))
    assert info.status is PageStatus.DAMAGED and "payload_len" in info.problem


def test_config_area_newest_generation_wins():
    area = bytearray(pb.config_area({"notes": "old"}, generation=4))
    newer = pb.config_area({"notes": "new"}, generation=5)
    area[1024:] = newer[1024:]
    assert check_config_area(bytes(area))["notes"] == "new"
    area[1024 + 20] ^= 1  # corrupt the newer slot: the old one is the configuration
    assert check_config_area(bytes(area))["notes"] == "old"
    assert check_config_area(bytes(2048)) is None
