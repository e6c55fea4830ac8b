"""Builds ring pages, config areas and packets straight from docs/FORMAT.md with `struct`.

Deliberately independent of ledl.formats so that tests check the host against the
document, not against itself. Replaced by the firmware's golden vectors where they exist.
"""
import json
import struct
import zlib

import numpy as np

PAGE_SIZE, HEADER_SIZE, PAYLOAD_SIZE = 2048, 128, 1920
MARK, GAP, END = 1, 2, 3
LOGGER_ID = 0x12345678


def channel_table(n):
    return [{"name": f"c{i}", "input": i, "axis": None, "desc": f"channel {i}"} for i in range(n)]


def flight_header(flight, n_channels=16, start_time=1765600000.25, **extra):
    obj = {"format": 1, "fw": "0.1.0", "logger_id": LOGGER_ID, "flight": flight,
           "rate_hz": 20, "oversample": 10, "adc_bits": 12,
           "filter": {"type": "single-pole IIR", "alpha": [37, 256],
                      "cutoff_hz": 4.975, "delay_s": 0.0296},
           "start_time": start_time, "ring": True, "commit_frames": 10,
           "notes": "test flight", "channels": channel_table(n_channels)}
    obj.update(extra)
    return obj


def build_page(seq, flight, kind=2, first_frame=0, samples=None, header=None, events=(),
               n_channels=16, logger_id=LOGGER_ID, commits=None, encoding=None):
    """A page as the firmware writes it.

    samples: (n_frames, n_channels) int array for a data page; header: dict for kind 1.
    events: (frame, kind, source, value) tuples. commits: list of (n_frames, n_events)
    prefixes in commit order (default: one commit covering everything); the last two
    end up in slots (commit k in slot k % 2).
    """
    if kind == 1:
        payload = json.dumps(header or flight_header(flight, n_channels)).encode()
        n_frames, enc = 0, 0
    else:
        samples = np.zeros((0, n_channels)) if samples is None else np.asarray(samples)
        payload = samples.astype("<i2").tobytes()
        n_frames, enc = len(samples), 1
    enc = enc if encoding is None else encoding
    head = struct.pack("<4sBBBBIHHII", b"LEDP", 1, kind, enc, n_channels, logger_id,
                       flight, 0, seq, first_frame)
    table = b"".join(struct.pack("<IBBH", *e) for e in events)
    page = bytearray(PAGE_SIZE)
    page[0:24] = head
    page[48:48 + len(table)] = table
    page[128:128 + len(payload)] = payload
    commits = commits or [(n_frames, len(events))]
    for number, (nf, ne) in enumerate(commits):
        plen = len(payload) if kind == 1 else nf * n_channels * 2
        slot = struct.pack("<HHBBH", nf, plen, ne, number % 256, 0)
        crc = zlib.crc32(head + slot + table[:8 * ne] + payload[:plen])
        offset = 24 + 12 * (number % 2)
        page[offset:offset + 12] = slot + struct.pack("<I", crc)
    return bytes(page)


def ramp(n_frames, n_channels=16, first_frame=0):
    """Distinct, recognisable samples: 16*frame + channel (mod 4096)."""
    f = np.arange(first_frame, first_frame + n_frames)[:, None]
    return ((f * n_channels + np.arange(n_channels)[None, :]) % 4096).astype(np.int16)


def config_area(obj, generation=1, other=None):
    """The 2048-byte configuration page with `obj` in one slot."""
    area = bytearray(2048)
    text = json.dumps(obj).encode()
    head = struct.pack("<4sBBHI", b"LECF", 1, 0, len(text), generation)
    slot = head + struct.pack("<I", zlib.crc32(head + text)) + text
    area[(generation % 2) * 1024:(generation % 2) * 1024 + len(slot)] = slot
    return bytes(area)


def packet(ptype, seq, payload=b""):
    body = struct.pack("<BBH", ptype, seq, len(payload)) + payload
    return b"\xeb\x90" + body + struct.pack("<I", zlib.crc32(body))
