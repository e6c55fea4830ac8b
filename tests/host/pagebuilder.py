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
                      "cutoff_hz": 4.979, "delay_s": 0.0296},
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


def flight_pages(flight, first_seq, n_frames, n_channels=16, per_page=None, gap=None,
                 marks=(), end=True, header=True, start_time=1765600000.25):
    """[(seq, page bytes)] of a whole flight as the firmware would lay it out.

    gap: (frame, frames) not sampled: a GAP event closes the page it interrupts and
    the next page starts after it. marks: frames that get a MARK (source 2).
    """
    per_page = per_page or 1920 // (2 * n_channels)
    pages, seq = [], first_seq
    if header:
        pages.append((seq, build_page(seq, flight, kind=1, n_channels=n_channels,
                                      header=flight_header(flight, n_channels, start_time))))
    seq += 1 if header else 0
    frame, mark_no = 0, 0
    total = n_frames + (gap[1] if gap else 0)
    while frame < total or (end and frame == 0 and total == 0):
        stop = min(frame + per_page, total)
        if gap and frame < gap[0] < stop:
            stop = gap[0]
        events = []
        for m in marks:
            if frame <= m < stop:
                mark_no += 1
                events.append((m, MARK, 2, mark_no))
        if gap and stop == gap[0]:
            events.append((gap[0], GAP, 0, gap[1]))
        if end and stop >= total:
            events.append((total, END, 0, 0))
        n = stop - frame
        pages.append((seq, build_page(seq, flight, first_frame=frame,
                                      samples=ramp(n, n_channels, frame), events=events,
                                      n_channels=n_channels)))
        seq += 1
        frame = stop + (gap[1] if gap and stop == gap[0] else 0)
        if total == 0:
            break
    return pages


def memory_image(pages, config=None):
    """The 512 KiB memory with `pages` [(seq, bytes)] at their ring addresses."""
    mem = bytearray(524288)
    if config is not None:
        mem[0:2048] = config_area(config)
    for seq, raw in pages:
        address = 2048 * (1 + seq % 255)
        mem[address:address + 2048] = raw
    return mem
