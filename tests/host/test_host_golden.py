"""The firmware's golden page vectors (tests/golden/), checked from the host side.

tests/golden/pages.bin: concatenated 2048-byte pages; tests/golden/pages.json: one entry
per page (seq, flight, kind, n_frames, first_frame, events, status, samples sha256 or
list). Skips until the firmware side has produced them.
"""
import hashlib
import json
from pathlib import Path

import numpy as np
import pytest

from ledl.pages import check_page

GOLDEN = Path(__file__).resolve().parents[1] / "golden"
BIN, META = GOLDEN / "pages.bin", GOLDEN / "pages.json"


def _entries():
    if not (BIN.exists() and META.exists()):
        return []
    meta = json.loads(META.read_text())
    return meta["pages"] if isinstance(meta, dict) else meta


ENTRIES = _entries()


@pytest.mark.skipif(not ENTRIES, reason="no golden pages in tests/golden yet")
@pytest.mark.parametrize("index", range(len(ENTRIES)))
def test_golden_page(index):
    entry = ENTRIES[index]
    raw = BIN.read_bytes()[index * 2048:(index + 1) * 2048]
    info = check_page(raw)
    assert info.status.value == entry.get("status", "valid")
    if not info.valid:
        return
    for key in ("seq", "flight", "kind", "n_frames", "first_frame"):
        if key in entry:
            assert getattr(info, key) == entry[key], key
    if "events" in entry:
        assert [list(e) for e in info.events] == [_event(e) for e in entry["events"]]
    samples = entry.get("samples")
    if isinstance(samples, str):
        assert hashlib.sha256(info.payload).hexdigest() == samples
    elif samples is not None:
        got = np.frombuffer(info.payload, "<i2").reshape(info.n_frames, info.n_channels)
        assert got.tolist() == samples


def _event(e):
    if isinstance(e, dict):
        return [e["frame"], e["kind"], e.get("source", 0), e.get("value", 0)]
    return list(e)


def test_every_golden_page_file_checks():
    """Any other *.page / *.bin in tests/golden must be whole pages the checker accepts."""
    files = sorted(GOLDEN.glob("*.page")) + [p for p in GOLDEN.glob("*.bin") if p != BIN]
    if not files:
        pytest.skip("no golden page files")
    for path in files:
        blob = path.read_bytes()
        if len(blob) % 2048:
            continue  # not a page file (e.g. a packet exchange)
        for i in range(0, len(blob), 2048):
            check_page(blob[i:i + 2048])  # must not raise
