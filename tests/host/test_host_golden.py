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

from ledl.store import arice, codec
from ledl.store.decode import decode_pages
from ledl.store.pages import check_page

GOLDEN = Path(__file__).resolve().parents[1] / "golden"
BIN, META = GOLDEN / "pages.bin", GOLDEN / "pages.json"
# the compressed encoding (encoding 2), plain pages mixed in
RICE_BIN, RICE_META = GOLDEN / "rice_pages.bin", GOLDEN / "rice_pages.json"
# the same flight in the adaptive encoding (encoding 3, the firmware's default)
ARICE_BIN, ARICE_META = GOLDEN / "arice_pages.bin", GOLDEN / "arice_pages.json"
# encoding 3 as the firmware wrote it before streams claimed unused event slots (kept,
# not regenerated): such pages must decode unchanged
ARICE0_BIN, ARICE0_META = GOLDEN / "arice_pages_v0.bin", GOLDEN / "arice_pages_v0.json"


def _entries(bin_path, meta_path):
    if not (bin_path.exists() and meta_path.exists()):
        return []
    meta = json.loads(meta_path.read_text())
    meta = meta["pages"] if isinstance(meta, dict) else meta
    return [(bin_path, i, entry) for i, entry in enumerate(meta)]


ENTRIES = _entries(BIN, META) + _entries(RICE_BIN, RICE_META) + \
    _entries(ARICE_BIN, ARICE_META) + _entries(ARICE0_BIN, ARICE0_META)


@pytest.mark.skipif(not ENTRIES, reason="no golden pages in tests/golden yet")
@pytest.mark.parametrize("index", range(len(ENTRIES)))
def test_golden_page(index):
    path, at, entry = ENTRIES[index]
    raw = path.read_bytes()[at * 2048:(at + 1) * 2048]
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
        if info.encoding == codec.ENC_RICE:
            got = codec.decode_payload(info.payload, info.n_frames, info.n_channels)
        elif info.encoding == arice.ENC_ARICE:
            got = arice.decode_payload(info.payload, info.payload_bits, info.n_frames,
                                       info.n_channels)
        else:
            got = np.frombuffer(info.payload, "<i2").reshape(info.n_frames, info.n_channels)
        assert got.tolist() == samples
    if "encoding" in entry:
        assert info.encoding == entry["encoding"]


@pytest.mark.parametrize("bin_path, meta_path, encoding", [
    (RICE_BIN, RICE_META, codec.ENC_RICE), (ARICE_BIN, ARICE_META, arice.ENC_ARICE),
    (ARICE0_BIN, ARICE0_META, arice.ENC_ARICE)])
def test_golden_compressed_flight_decodes_whole_with_its_gap_and_mark(bin_path, meta_path,
                                                                      encoding):
    if not bin_path.exists():
        pytest.skip("no compressed golden pages")
    blob = bin_path.read_bytes()
    meta = json.loads(meta_path.read_text())
    pages = [check_page(blob[i:i + 2048]) for i in range(0, len(blob), 2048)]
    valid = [p for p, e in zip(pages, meta) if e["status"] == "valid"][:-1]  # not the torn copy
    assert {p.encoding for p in valid if p.kind == 2} == {1, encoding}
    (flight,), damaged = decode_pages(valid)
    assert not damaged and flight.ended and len(flight.samples) == 700
    assert [(g.start_frame, g.frames, g.cause) for g in flight.gaps] == [(300, 7, "not sampled")]
    assert [(m.frame, m.number) for m in flight.marks] == [(151, 1)]
    expected = {}
    for e in meta[:-2]:
        for i, frame in enumerate(e.get("samples") or []):
            expected[e["first_frame"] + i] = frame
    assert sorted(expected) == [f for f in range(700) if not 300 <= f < 307]
    got = flight.samples.tolist()
    assert all(got[f] == v for f, v in expected.items())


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


def test_golden_adaptive_pages_carry_their_tails_in_the_slot():
    blob = ARICE_BIN.read_bytes()
    pages = [check_page(blob[i:i + 2048]) for i in range(0, len(blob), 2048)]
    streams = [p for p in pages if p.valid and p.encoding == arice.ENC_ARICE]
    assert any(p.payload_bits % 8 for p in streams)  # a commit ending inside a byte


def test_golden_arice_streams_claim_event_slots_beside_events():
    """The regenerated encoding-3 flight has pages whose stream runs into the event
    table, one of them beside an event; the pre-claim vectors never do."""
    def spills(bin_path):
        blob = bin_path.read_bytes()
        out = []
        for i in range(0, len(blob), 2048):
            p = check_page(blob[i:i + 2048])
            if p.valid and p.encoding == arice.ENC_ARICE and p.kind == 2:
                out.append((arice.claimed_slots(len(p.payload)), len(p.events)))
        return out
    new = spills(ARICE_BIN)
    assert any(c > 0 and e > 0 for c, e in new), new
    assert all(c + e <= 10 for c, e in new), new
    assert all(c == 0 for c, _e in spills(ARICE0_BIN))
