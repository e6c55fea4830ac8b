"""The packet size follows the error rate, down and up; one flipped bit is repaired."""
import random

from hypothesis import given, settings
from hypothesis import strategies as st

from ledl.link.adapt import START, ChunkPolicy, efficiency
from ledl.link.framing import Packet, Receiver, encode_packet


def test_clean_line_climbs_to_whole_pages_within_a_few_kilobytes_and_stays():
    p = ChunkPolicy()
    assert p.chunk == START < 2048  # the first packets measure the line cheaply
    sent = 0
    while p.chunk < 2048:
        sent += p.chunk
        p.observe(p.chunk + 16, "clean")
        assert sent <= 12288, p.changes
    climbed = list(p.changes)
    for _ in range(500):
        p.observe(2064, "clean")
    assert p.chunk == 2048 and p.changes == climbed  # no wavering once there


def test_noisy_start_settles_near_the_best_size_at_once():
    # REFERENCE.md section 2: at BER 1e-4 the best chunk is 256 (0.92), 2048 gives 0.51
    rng = random.Random(3)
    p, ber = ChunkPolicy(), 1e-4
    for _ in range(40):
        n = p.chunk + 16
        errors = sum(rng.random() < ber for _ in range(8 * n))
        p.observe(n, "clean" if errors == 0 else "repaired" if errors == 1 else "lost")
        assert p.chunk <= 512, p.changes
    assert efficiency(p.chunk, ber) > 0.85


def test_noisy_line_goes_down_then_back_up():
    p, rng = ChunkPolicy(), random.Random(1)
    ber = 1e-3
    for _ in range(300):
        n = p.chunk + 16
        errors = sum(rng.random() < ber for _ in range(8 * n))
        p.observe(n, "clean" if errors == 0 else "repaired" if errors == 1 else "lost")
    assert p.chunk <= 64, p.chunk
    for _ in range(300):
        p.observe(p.chunk + 16, "clean")
    assert p.chunk == 2048 and len(p.changes) >= 2


def test_fixed_chunk_never_moves():
    p = ChunkPolicy(fixed=256)
    for _ in range(50):
        p.observe(272, "lost")
    assert p.chunk == 256


def test_efficiency_model():
    assert efficiency(2048, 0) == 2048 / 2064
    assert efficiency(256, 1e-4) > efficiency(2048, 1e-4)


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 8 * (6 + 2054 + 4) - 1))
def test_one_flipped_bit_anywhere_after_the_sync_is_repaired(bit):
    payload = bytes(random.Random(bit).randrange(256) for _ in range(2054))
    raw = bytearray(encode_packet(0x84, 7, payload))
    pos = 16 + bit  # after the sync word
    if pos >= 8 * len(raw) or 32 <= pos < 48:
        return  # the length field frames the packet: not repairable
    raw[pos >> 3] ^= 1 << (pos & 7)
    rx = Receiver(correct={0x84})
    rx.feed(bytes(raw))
    assert rx.next_packet() == Packet(0x84, 7, payload) and rx.corrected == 1


def test_two_flipped_bits_are_not_repaired():
    raw = bytearray(encode_packet(0x84, 7, bytes(2054)))
    raw[100] ^= 0x11
    rx = Receiver(correct={0x84})
    rx.feed(bytes(raw))
    assert rx.next_packet() is None and rx.corrected == 0
