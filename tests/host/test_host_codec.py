"""The compressed encoding (encoding 2) from the host side: the numpy decoder against the
reference encoder (property tests), the reference encoder against the firmware's own
recorder on the MicroPython unix port (byte for byte), page checking, and `ledl codec`.
"""
import subprocess

import numpy as np
import pytest
from click.testing import CliRunner
from hypothesis import given, settings, strategies as st
from hypothesis.extra import numpy as hnp

from ledl.store import codec
from ledl.cli import cli
from ledl.store.decode import decode_pages
from ledl.errors import FormatError
from ledl.store.pages import PageStatus, check_page
from micropython_runner import micropython_cmd, micropython_env

# Records frames with the firmware's Recorder (RAM memory) and writes the memory image.
RECORD = """
import sys, array
from ledlfw.recorder import Recorder
from ledlfw.ring import Ring
from fakeboard import RamMemory
src, dst, enc, cf = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
with open(src, "rb") as f:
    data = f.read()
nch = data[0]
samples = array.array("H", data[4:])
memory = RamMemory()
rec = Recorder(memory, Ring(memory, 0, 1), nch, 7)
rec.begin_flight(1, b"{}", True, cf, enc)
n = len(samples) // nch
for f in range(n):
    rec.add_frame(f, samples, f * nch)
rec.end_flight(n)
with open(dst, "wb") as f:
    f.write(memory.data)
"""


def firmware_memory(tmp_path, x, encoding="rice", commit_frames=10):
    """The logger memory after the firmware recorded `x` (frames, nch) as flight 1."""
    script, src, dst = tmp_path / "record.py", tmp_path / "in.bin", tmp_path / "mem.bin"
    script.write_text(RECORD)
    src.write_bytes(bytes([x.shape[1], 0, 0, 0]) + np.asarray(x, "<i2").tobytes())
    proc = subprocess.run(
        micropython_cmd() + [str(script), str(src), str(dst), encoding, str(commit_frames)],
        env=micropython_env(), capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return dst.read_bytes()


def checked_pages(memory):
    return [check_page(memory[i:i + 2048]) for i in range(2048, len(memory), 2048)]


def data_pages(memory):
    pages = [p for p in checked_pages(memory) if p.valid and p.kind == 2 and p.n_frames]
    return sorted(pages, key=lambda p: p.seq)


def firmware_samples(ticks):
    """200 Hz ADC ticks -> 20 Hz samples, as the logger's filter makes them (FORMAT.md)."""
    x = np.clip(ticks.astype(np.int64), 0, 4095)
    y = x[0] << 12
    out = []
    for i in range(len(x)):
        if i:
            y = y + ((((x[i] << 12) - y) * 37) >> 8)
        if i % 10 == 0:
            out.append((y + 2048) >> 12)
    return np.array(out, dtype=np.int16)


def kinds(n=400, nch=16, seed=1):
    rng = np.random.default_rng(seed)
    t = np.arange(n)[:, None]
    yield "random", rng.integers(-32768, 32768, (n, nch))
    yield "constant", np.full((n, nch), 1234) + np.arange(nch)
    yield "step", np.where((t // 25 + np.arange(nch)) % 2, 4095, 0) + 0 * t
    yield "saturated", np.where(np.arange(nch) < 8, 4095, 0) + 0 * t
    yield "extreme", np.where((t + np.arange(nch)) % 2, 32767, -32768)
    yield "noise-burst", np.concatenate([
        np.full((150, nch), 2000) + rng.integers(-3, 4, (150, nch)),
        rng.integers(-32768, 32768, (130, nch)),
        np.full((n - 280, nch), 2000) + rng.integers(-3, 4, (n - 280, nch))])


def sim_flight(name="rudder-doublet", seconds=30, seed=2):
    from ledlsim.signals import get_source
    src = get_source(name, seed)
    return firmware_samples(src.next_ticks(int(seconds * 200)))


def _decoded(pages, nch):
    return np.concatenate([codec.decode_payload(p.payload, p.n_frames, nch)
                           if p.encoding == codec.ENC_RICE else
                           np.frombuffer(bytes(p.payload), "<i2").reshape(-1, nch)
                           for p in pages])


# --- numpy decoder vs reference encoder ----------------------------------------------
@pytest.mark.parametrize("kind", [k for k, _ in kinds()])
def test_round_trip(kind):
    x = dict(kinds())[kind].astype(np.int16)
    pages = codec.encode_pages(x, 10)
    assert np.array_equal(_decoded(pages, 16), x)
    for p in pages:
        assert len(p.payload) <= 2 * 16 * p.n_frames  # never more than plain
    encs = {p.encoding for p in pages}
    if kind in ("random", "extreme"):
        assert encs == {1}
    elif kind == "noise-burst":
        assert encs == {1, 2}
    else:
        assert encs == {2}


def test_round_trip_simulated_flight():
    x = sim_flight()
    m = codec.measure(x, encoding="rice")
    assert m["bits_per_sample"] < 6.5 and m["compressed_pages"] == m["pages"]


@settings(max_examples=60, deadline=None)
@given(hnp.arrays(np.int16, st.tuples(st.integers(1, 130), st.integers(1, 5)),
                  elements=st.integers(-32768, 32767)),
       st.integers(1, 25))
def test_round_trip_any_int16(x, block):
    pages = codec.encode_pages(x, block)
    assert np.array_equal(_decoded(pages, x.shape[1]), x)


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(1, 16), st.integers(1, 200))
def test_round_trip_random_walks(seed, nch, n):
    rng = np.random.default_rng(seed)
    steps = rng.integers(-2, 3, (n, nch)) * rng.integers(1, 300)
    x = np.clip(2048 + np.cumsum(steps, axis=0), 0, 4095).astype(np.int16)
    pages = codec.encode_pages(x, 10)
    assert np.array_equal(_decoded(pages, nch), x)


def test_truncated_or_padded_payloads_are_format_errors():
    x = sim_flight(seconds=5)
    page = codec.encode_pages(x, 10)[0]
    payload = bytes(page.payload)
    with pytest.raises(FormatError):
        codec.decode_payload(payload[:-3], page.n_frames, 16)
    with pytest.raises(FormatError):
        codec.decode_payload(payload + b"\0", page.n_frames, 16)
    with pytest.raises(FormatError):
        codec.decode_payload(payload, page.n_frames + 1, 16)


# --- firmware vs reference: the same bytes -------------------------------------------
@pytest.mark.parametrize("kind", ["random", "constant", "step", "saturated", "extreme",
                                  "noise-burst", "flight"])
def test_firmware_and_reference_encoders_write_the_same_pages(tmp_path, kind):
    x = sim_flight(seconds=60) if kind == "flight" else dict(kinds())[kind]
    fw = data_pages(firmware_memory(tmp_path, x))
    ref = codec.encode_pages(x, 10)
    assert [(p.encoding, p.first_frame, p.n_frames, p.payload) for p in fw] == \
        [(p.encoding, p.first_frame, p.n_frames, bytes(p.payload)) for p in ref]


def test_firmware_block_sizes_follow_commit_frames(tmp_path):
    x = sim_flight(seconds=40)
    for cf in (1, 7, 20, 60):
        fw = data_pages(firmware_memory(tmp_path, x, commit_frames=cf))
        ref = codec.encode_pages(x, cf)
        assert [p.payload for p in fw] == [bytes(p.payload) for p in ref], cf


def test_one_flipped_bit_damages_exactly_one_page(tmp_path):
    x = np.concatenate([sim_flight(seconds=60), dict(kinds())["noise-burst"]])
    memory = firmware_memory(tmp_path, x.astype(np.int16))
    good = checked_pages(memory)
    assert all(p.status is not PageStatus.DAMAGED for p in good)
    flights, damaged = decode_pages(good)
    assert not damaged and np.array_equal(flights[0].samples, x)
    rng = np.random.default_rng(3)
    targets = [i for i, p in enumerate(good) if p.valid and p.kind == 2 and p.n_frames]
    assert {good[i].encoding for i in targets} == {1, 2}
    for i in targets:
        bad = bytearray(memory)
        at = 2048 * (i + 1) + 128 + int(rng.integers(0, len(good[i].payload)))
        bad[at] ^= 1 << int(rng.integers(0, 8))
        pages = checked_pages(bytes(bad))
        assert [j for j, p in enumerate(pages) if p.status is PageStatus.DAMAGED] == [i]
        flights, damaged = decode_pages(pages)
        assert len(damaged) == 1
        lost = [(g.start_frame, g.frames) for g in flights[0].gaps]
        if i != targets[-1]:  # (the last page's frames are simply not there)
            assert lost == [(good[i].first_frame, good[i].n_frames)]
            assert damaged[0].cost.frames == good[i].n_frames
        kept = np.ones(len(x), bool)
        kept[good[i].first_frame:good[i].first_frame + good[i].n_frames] = False
        n = len(flights[0].samples)
        assert np.array_equal(flights[0].samples[kept[:n]], x[:n][kept[:n]])


# --- ledl codec ------------------------------------------------------------------------
def test_ledl_codec_prints_bits_per_sample_last(tmp_path):
    x = sim_flight(seconds=30)
    path = tmp_path / "flight.npy"
    np.save(path, x.T)  # channels x samples
    r = CliRunner().invoke(cli, ["codec", str(path)])
    assert r.exit_code == 0, r.output
    last = r.output.strip().splitlines()[-1]
    bits = float(last.split()[0])
    assert 3 < bits < 6.5 and "bits/sample" in last
    assert abs(bits - codec.measure(x)["bits_per_sample"]) < 0.005


def test_ledl_codec_refuses_what_is_not_int16_channels_by_samples(tmp_path):
    path = tmp_path / "f.npy"
    np.save(path, np.zeros((3, 4, 5), np.int16))
    r = CliRunner().invoke(cli, ["codec", str(path)])
    assert r.exit_code != 0 and "channels x samples" in r.output
    np.save(path, np.zeros((3, 40), np.float64))
    r = CliRunner().invoke(cli, ["codec", str(path)])
    assert r.exit_code != 0 and "int16" in r.output
