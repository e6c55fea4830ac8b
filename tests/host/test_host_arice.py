"""The adaptive encoding (encoding 3, "arice") from the host side: the numpy decoder
against the reference encoder (property tests), the reference against the firmware's
recorder on the MicroPython unix port (byte for byte, tails included), damaged pages,
the flight decoder with mixed encodings, and `ledl codec`.
"""
import numpy as np
import pytest
from click.testing import CliRunner
from hypothesis import given, settings, strategies as st
from hypothesis.extra import numpy as hnp

from ledl.cli import cli
from ledl.errors import FormatError
from ledl.store import arice, codec
from ledl.store.decode import decode_pages
from ledl.store.pages import PageStatus
from test_host_codec import checked_pages, firmware_memory, kinds, sim_flight

NCH = 16


def _decoded(pages, nch):
    out = []
    for p in pages:
        if p.encoding == arice.ENC_ARICE:
            out.append(arice.decode_payload(*arice.page_bits(p), p.n_frames, nch))
        else:
            out.append(np.frombuffer(bytes(p.payload), "<i2").reshape(-1, nch))
    return np.concatenate(out) if out else np.zeros((0, nch), np.int16)


def _kinds():
    rng = np.random.default_rng(4)
    yield from kinds()
    yield "noise12", rng.integers(0, 4096, (400, NCH))
    t = np.arange(400)[:, None]
    yield "spikes", np.where((t * 7 + np.arange(NCH)) % 5 == 0, 4095,
                             rng.integers(0, 40, (400, NCH)))


# --- numpy decoder vs reference encoder ----------------------------------------------
@pytest.mark.parametrize("kind", [k for k, _ in _kinds()])
def test_round_trip(kind):
    x = dict(_kinds())[kind].astype(np.int16)
    pages = arice.encode_pages(x, 10)
    assert np.array_equal(_decoded(pages, NCH), x)
    for p in pages:
        if p.encoding == arice.ENC_ARICE:  # never above 12 bits a sample plus the credit
            bits = arice.page_bits(p)[1]
            assert bits <= 12 * NCH * p.n_frames + arice.CREDIT_BITS + 12, kind
    encs = {p.encoding for p in pages}
    if kind in ("random", "extreme"):
        assert encs == {1}  # not 12-bit counts: plain pages
    elif kind == "noise-burst":
        assert encs == {1, 3}
    else:
        assert encs == {3}


@settings(max_examples=60, deadline=None)
@given(hnp.arrays(np.int16, st.tuples(st.integers(1, 130), st.integers(1, 5)),
                  elements=st.integers(-50, 4200)),
       st.integers(1, 25))
def test_round_trip_any_int16(x, block):
    pages = arice.encode_pages(x, block)
    assert np.array_equal(_decoded(pages, x.shape[1]), x)


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(1, 16), st.integers(1, 300))
def test_round_trip_random_walks(seed, nch, n):
    rng = np.random.default_rng(seed)
    steps = rng.integers(-2, 3, (n, nch)) * rng.integers(1, 300)
    x = np.clip(2048 + np.cumsum(steps, axis=0), 0, 4095).astype(np.int16)
    pages = arice.encode_pages(x, 10)
    assert np.array_equal(_decoded(pages, nch), x)


def test_many_pages_decode_together_as_one_by_one():
    x = sim_flight(seconds=60)
    pages = [p for p in arice.encode_pages(x, 10) if p.encoding == arice.ENC_ARICE]
    assert len(pages) > 3
    together = arice.decode_many([arice.page_bits(p) + (p.n_frames,) for p in pages], NCH)
    for p, got in zip(pages, together):
        alone = arice.decode_payload(*arice.page_bits(p), p.n_frames, NCH)
        assert np.array_equal(got, alone)


def test_short_long_or_wrong_streams_are_format_errors():
    x = sim_flight(seconds=5)
    page = arice.encode_pages(x, 10)[0]
    payload, bits = arice.page_bits(page)
    for args in ((payload[:-3], bits - 24, page.n_frames),  # cut short
                 (payload + b"\0", bits + 8, page.n_frames),  # a byte too many
                 (payload, bits, page.n_frames + 1),  # a frame more than there is
                 (payload[:10], 80, 1),  # shorter than a first frame
                 (payload, bits, 0)):  # bits without frames
        with pytest.raises(FormatError):
            arice.decode_payload(*args, NCH)


# --- firmware vs reference: the same bytes -------------------------------------------
def _fw_pages(memory):
    return sorted((p for p in checked_pages(memory) if p.valid and p.kind == 2
                   and p.n_frames), key=lambda p: p.seq)


def _ref_pages(pages):
    out = []
    for p in pages:
        payload = arice.page_bits(p)[0] if p.encoding == arice.ENC_ARICE else bytes(p.payload)
        out.append((p.encoding, p.first_frame, p.n_frames, payload))
    return out


@pytest.mark.parametrize("kind", ["random", "constant", "step", "noise12", "spikes",
                                  "noise-burst", "flight"])
def test_firmware_and_reference_encoders_write_the_same_pages(tmp_path, kind):
    x = sim_flight(seconds=60) if kind == "flight" else dict(_kinds())[kind]
    fw = _fw_pages(firmware_memory(tmp_path, x, "arice"))
    assert [(p.encoding, p.first_frame, p.n_frames, p.payload) for p in fw] == \
        _ref_pages(arice.encode_pages(x, 10))


def test_firmware_commit_frames_and_channel_counts(tmp_path):
    x = sim_flight(seconds=40)
    for cf, nch in ((1, 16), (7, 3), (60, 16), (10, 1)):
        y = x[:, :nch]
        fw = _fw_pages(firmware_memory(tmp_path, y, "arice", cf))
        assert [p.payload for p in fw] == [r[3] for r in _ref_pages(arice.encode_pages(y, cf))], \
            (cf, nch)


def test_one_flipped_bit_damages_exactly_one_page(tmp_path):
    x = np.concatenate([sim_flight(seconds=60), dict(_kinds())["noise-burst"]])
    memory = firmware_memory(tmp_path, x.astype(np.int16), "arice")
    good = checked_pages(memory)
    flights, damaged = decode_pages(good)
    assert not damaged and np.array_equal(flights[0].samples, x)
    targets = [i for i, p in enumerate(good) if p.valid and p.kind == 2 and p.n_frames]
    assert {good[i].encoding for i in targets} == {1, 3}
    rng = np.random.default_rng(3)
    for i in targets:
        bad = bytearray(memory)
        r = int(rng.integers(0, len(good[i].payload) - 1))  # a covered stream byte
        at = 2048 * (i + 1) + _stream_offset(good[i], r)
        bad[at] ^= 1 << int(rng.integers(0, 8))
        pages = checked_pages(bytes(bad))
        assert [j for j, p in enumerate(pages) if p.status is PageStatus.DAMAGED] == [i]
        flights, damaged = decode_pages(pages)
        kept = np.ones(len(x), bool)
        kept[good[i].first_frame:good[i].first_frame + good[i].n_frames] = False
        n = min(len(flights[0].samples), len(x))  # (a damaged last page shortens it)
        assert np.array_equal(flights[0].samples[:n][kept[:n]], x[:n][kept[:n]])


def _stream_offset(page, r):
    """Page offset of byte r of a page's payload (an arice stream's may be in its event
    slots)."""
    if page.encoding != arice.ENC_ARICE or r < 1920:
        return 128 + r
    return int(arice.spill_offsets(r + 1)[-1])


def test_streams_claim_event_slots_from_the_last_one_down(tmp_path):
    """Near-incompressible data: full pages carry their stream on into the event table,
    8 bytes a slot from slot 9 down; the END event still has its slot 0, and a flipped
    bit in a claimed slot damages the page while one in a free slot does not."""
    x = dict(_kinds())["noise12"]
    memory = firmware_memory(tmp_path, x, "arice")
    pages = checked_pages(memory)
    data = [(i, p) for i, p in enumerate(pages) if p.valid and p.kind == 2 and p.n_frames]
    full = [(i, p) for i, p in data if len(p.payload) > 1920]
    assert len(full) >= 3, [len(p.payload) for _i, p in data]
    flights, damaged = decode_pages(pages)
    assert not damaged and np.array_equal(flights[0].samples, x) and flights[0].ended
    i, p = full[0]
    raw = memory[2048 * (i + 1):2048 * (i + 2)]
    n = len(p.payload) - (p.payload_bits % 8 > 0)  # whole bytes the commit covers
    assert arice.stream_bytes(raw, n) == p.payload[:n]
    assert raw[48 + 72:48 + 80] == p.payload[1920:1928]  # slot 9 holds bytes 1920..1927
    claimed = arice.claimed_slots(len(p.payload))
    assert 0 < claimed <= 10 - len(p.events)
    for offset, hurts in ((48 + 72 + 3, True), (48 + 8 * (10 - claimed) - 8, False)):
        bad = bytearray(memory)
        bad[2048 * (i + 1) + offset] ^= 0x10
        status = checked_pages(bytes(bad))[i].status
        assert (status is PageStatus.DAMAGED) == hurts, (offset, status)


def test_a_stream_and_events_that_overlap_are_damage(tmp_path):
    """A commit claiming more events than its stream leaves slots for (with a right
    CRC: a firmware fault) is not decoded."""
    from ledl import formats as f
    from ledl.store.pages import check_page
    x = dict(_kinds())["noise12"]
    memory = firmware_memory(tmp_path, x, "arice")
    pages = checked_pages(memory)
    i = next(j for j, p in enumerate(pages) if p.valid and len(p.payload) > 1960)
    raw = bytearray(memory[2048 * (i + 1):2048 * (i + 2)])
    slot = f.SLOT_A_OFFSET if pages[i].commit % 2 == 0 else f.SLOT_B_OFFSET
    assert check_page(bytes(raw)).valid
    raw[slot + 4] = 10 - arice.claimed_slots(len(pages[i].payload)) + 1
    n_events, plen = raw[slot + 4], int.from_bytes(raw[slot + 2:slot + 4], "little")
    crc = f.crc32(raw[:24], raw[slot:slot + 8], raw[48:48 + 8 * n_events],
                  arice.stream_bytes(raw, plen))
    raw[slot + 8:slot + 12] = crc.to_bytes(4, "little")
    other = f.SLOT_B_OFFSET if slot == f.SLOT_A_OFFSET else f.SLOT_A_OFFSET
    raw[other + 8] ^= 0xFF  # the older commit is torn
    assert check_page(bytes(raw)).status is PageStatus.DAMAGED


def test_page_image_places_a_stream_around_the_events():
    stream = bytes(range(256)) * 7 + bytes(range(200))  # 1992 bytes: 9 slots
    assert arice.claimed_slots(len(stream)) == 9
    payload, spill = arice.page_image(stream, 1)
    raw = bytearray(2048)
    raw[128:128 + len(payload)] = payload
    for at, v in spill.items():
        raw[at] = v
    assert min(spill) == 48 + 8 and arice.stream_bytes(raw, len(stream)) == stream
    with pytest.raises(FormatError):
        arice.page_image(stream, 2)


def test_a_stream_that_does_not_hold_its_frames_is_reported_not_fatal(tmp_path):
    """A page whose CRC is right but whose stream is not (a firmware fault): the flight
    decoder reports it and keeps every other page."""
    import dataclasses
    x = sim_flight(seconds=60)
    pages = checked_pages(firmware_memory(tmp_path, x, "arice"))
    i = next(j for j, p in enumerate(pages) if p.valid and p.encoding == 3 and p.n_frames)
    pages[i] = dataclasses.replace(pages[i], payload=pages[i].payload[:-20],
                                   payload_bits=pages[i].payload_bits - 160)
    flights, _damaged = decode_pages(pages)
    f = flights[0]
    assert any(f"page {pages[i].seq}" in p for p in f.problems), f.problems
    lo, n = pages[i].first_frame, pages[i].n_frames
    assert (f.samples[lo:lo + n] == -32768).all()
    assert np.array_equal(f.samples[:lo], x[:lo])


# --- ledl codec ------------------------------------------------------------------------
def test_codec_command_reports_the_default_encoding(tmp_path):
    x = sim_flight(seconds=30)
    np.save(tmp_path / "x.npy", x.T)
    out = CliRunner().invoke(cli, ["codec", str(tmp_path / "x.npy")])
    assert out.exit_code == 0, out.output
    assert "arice" in out.output
    bits = float(out.output.strip().splitlines()[-1].split()[0])
    assert abs(bits - codec.measure(x)["bits_per_sample"]) < 0.005
    old = CliRunner().invoke(cli, ["codec", "--encoding", "rice", str(tmp_path / "x.npy")])
    assert old.exit_code == 0 and float(old.output.strip().splitlines()[-1].split()[0]) > bits
