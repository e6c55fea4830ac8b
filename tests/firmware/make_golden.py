# Writes the golden vectors (tests/golden/) from the real firmware on the unix port:
#   pages.bin       concatenated 2048-byte pages
#   pages.json      what each page must decode to
#   exchanges.json  protocol requests and the logger's reply packets, as hex
#   rice_pages.bin, rice_pages.json  the same for a flight in the compressed encoding 2,
#                   plain pages mixed in (a burst of 16-bit noise does not compress)
#   arice_pages.bin, arice_pages.json  the same flight in encoding 3 (the default), plain
#                   pages for the burst (not 12-bit counts); commit slots carry the tails
# Usage: micropython make_golden.py OUTDIR   (tests/test_golden.py checks that a fresh
# run reproduces the committed files byte for byte)
import array
import json
import struct
import sys
from ledlfw import pages
from ledlfw.logger import Logger
from ledlfw.ring import page_address
from fakeboard import FakeBoard, packet, parse_packets, plain


def _levels(board, tick):
    # every input a different deterministic pattern, full 12-bit range included
    for i in range(16):
        board.adc.levels[i] = (tick * (i + 1) * 7 + i * 251) % 4096 if i < 15 else 4095


def _record(lg, board, ticks, fail=None, mark_at=None):
    for t in range(ticks):
        _levels(board, t)
        board.adc.failing = fail is not None and fail[0] <= t < fail[1]
        board.ms += 5
        lg.sampler.tick()
        if t % 10 == 9:
            lg.drain()
        if mark_at is not None and t == mark_at:
            lg.mark(pages.SRC_HOST)
    lg.drain()


def _page(board, seq):
    a = page_address(seq)
    return bytes(board.memory.data[a:a + pages.PAGE_SIZE])


def _describe(page, status, samples=True):
    d = {"status": status}
    if status == "empty":
        return d
    kind, enc, nch, logger_id, flight, seq, first = pages.fixed_fields(page)
    d.update(kind=kind, encoding=enc, n_channels=nch, logger_id=logger_id, flight=flight,
             seq=seq, first_frame=first)
    at = pages.newest_slot(page)
    if at < 0:
        return d
    n_frames, plen, n_events, commit = pages.slot_fields(page, at)
    d.update(n_frames=n_frames, payload_len=plen, commit=commit, slot="AB"[at == pages.SLOT_B],
             events=[list(e) for e in pages.events(page, n_events)])
    if kind == pages.KIND_DATA:
        if samples:
            d["samples"] = [list(struct.unpack_from("<%dh" % nch, page, 128 + 2 * nch * f))
                            for f in range(n_frames)]
    else:
        d["header"] = json.loads(page[128:128 + plen])
    return d


def make_pages(board, lg):
    lg.set_clock(1765600000250)
    lg.start()
    _record(lg, board, 200 * 4, fail=(300, 330), mark_at=150)  # 4 s, a gap, a mark
    lg.stop()
    lg.start()
    _record(lg, board, 200 * 2)  # flight 2 is cut: no STOP
    lg.recorder.commit()
    out = []
    for seq in range(lg.ring.next_seq):
        out.append((_page(board, seq), "valid"))
    # a damaged page (one flipped payload bit), an empty page, and a page whose newest
    # slot is torn so that the older commit must be used
    bad = bytearray(_page(board, 1))
    bad[700] ^= 0x04
    out.append((bytes(bad), "damaged"))
    out.append((bytes(pages.PAGE_SIZE), "empty"))
    torn = bytearray(_page(board, 1))
    at = pages.newest_slot(torn)
    torn[at + 9] ^= 0xFF
    out.append((bytes(torn), "valid"))
    return out


def make_exchanges(board, lg):
    asks = [
        ("identify", 0x01, b""), ("status", 0x02, b""), ("list_flights", 0x03, b""),
        ("read_pages", 0x04, struct.pack("<IHH", 1, 2, 1024)),
        ("read_pages_missing", 0x04, struct.pack("<IHH", 200, 1, 0)),
        ("read_memory", 0x05, struct.pack("<IIH", 0, 64, 32)),
        ("get_config", 0x0A, b""), ("erase_token", 0x0C, b""),
        ("erase_bad_token", 0x0D, struct.pack("<II", 1, 0xFFFFFFFF)),
        ("ping", 0x0F, b"light eagle"), ("unknown", 0x55, b""),
        ("bad_args", 0x04, b"\x00"),
    ]
    out = []
    for seq, (name, ptype, payload) in enumerate(asks, 1):
        req = packet(ptype, seq, payload)
        board.uart.inbox.extend(req)
        for _ in range(100):
            lg.server.poll()
            if not lg.server.busy():
                break
        sent = board.uart.take()
        replies = ["".join("%02x" % b for b in p) for p in _split(sent)]
        out.append({"name": name, "request": "".join("%02x" % b for b in req),
                    "replies": replies})
    return out


def make_live_exchanges(board, lg, first_seq):
    """LIVE (docs/PROTOCOL.md): a stream of idle frames at 20 a second, a rate that is
    refused, and the stop. Appended after the other exchanges, which stay as they were."""
    out = []
    asks = [("live", 0x11, b"\x14", 60), ("live_bad_rate", 0x11, b"\x03", 0),
            ("live_stop", 0x11, b"\x00", 0)]
    for seq, (name, ptype, payload, ticks) in enumerate(asks, first_seq):
        req = packet(ptype, seq, payload)
        board.uart.inbox.extend(req)
        for _ in range(100):
            lg.server.poll()
            if not lg.server.busy():
                break
        for t in range(ticks):  # idle sampling: the main loop's work after every frame
            _levels(board, t)
            board.ms += 5
            lg.sampler.tick()
            if t % 10 == 9:
                lg.drain()
                lg.server.poll()
        sent = board.uart.take()
        replies = ["".join("%02x" % b for b in p) for p in _split(sent)]
        out.append({"name": name, "request": "".join("%02x" % b for b in req),
                    "replies": replies})
    return out


def _split(data):
    packets = []
    i = 0
    for t, s, p in parse_packets(data):
        n = 10 + len(p)
        packets.append(data[i:i + n])
        i += n
    assert i == len(data)
    return packets


def _rice_frame(f, rnd):
    if 400 <= f < 520:  # noise over the whole int16 range: plain pages
        return [(rnd() & 0xFFFF) - 32768 for _ in range(16)]
    return [(2048 + (f * (c + 1) * 7) % 500 + (rnd() & 7) if c < 15 else 4095)
            for c in range(16)]


def make_rice_pages(encoding="rice"):
    board = FakeBoard(logger_id=0x4C450007)
    lg = Logger(board)
    rec = lg.recorder
    rec.begin_flight(1, b'{"format":1,"flight":1,"rate_hz":20}', True, 10, encoding)
    state = [7]

    def rnd():
        state[0] = (state[0] * 1103515245 + 12345) & 0x7FFFFFFF
        return state[0] >> 7

    slot = array.array("H", bytes(32))
    frames = {}
    for f in range(700):
        if 300 <= f < 307:
            continue  # a gap
        frames[f] = _rice_frame(f, rnd)
        for c in range(16):
            slot[c] = frames[f][c] & 0xFFFF
        rec.add_frame(f, slot, 0)
        if f == 150:
            rec.add_event(151, pages.EV_MARK, pages.SRC_HOST, 1)
    rec.end_flight(700)
    out = [(_page(board, seq), "valid") for seq in range(lg.ring.next_seq)]
    bad = bytearray(out[2][0])
    bad[300] ^= 0x20
    out.append((bytes(bad), "damaged"))
    torn = bytearray(out[2][0])
    torn[pages.newest_slot(torn) + 9] ^= 0xFF
    out.append((bytes(torn), "valid"))
    desc = []
    for page, status in out:
        d = _describe(page, status, samples=False)
        if "n_frames" in d and d["kind"] == pages.KIND_DATA:
            d["samples"] = [frames[d["first_frame"] + i] for i in range(d["n_frames"])]
        desc.append(d)
    return out, desc


def main(outdir):
    board = FakeBoard(logger_id=0x4C450007)
    lg = plain(Logger(board))  # pages.bin is the plain encoding; rice_pages.bin the other
    made = make_pages(board, lg)
    with open(outdir + "/pages.bin", "wb") as f:
        for page, _status in made:
            f.write(page)
    desc = [_describe(p, s) for p, s in made]
    with open(outdir + "/pages.json", "w") as f:
        f.write(json.dumps(desc))
    lg.stop()
    with open(outdir + "/exchanges.json", "w") as f:
        exchanges = make_exchanges(board, lg)
        exchanges += make_live_exchanges(board, lg, len(exchanges) + 1)
        f.write(json.dumps(exchanges))
    made, desc = make_rice_pages()
    with open(outdir + "/rice_pages.bin", "wb") as f:
        for page, _status in made:
            f.write(page)
    with open(outdir + "/rice_pages.json", "w") as f:
        f.write(json.dumps(desc))
    made, desc = make_rice_pages("arice")
    with open(outdir + "/arice_pages.bin", "wb") as f:
        for page, _status in made:
            f.write(page)
    with open(outdir + "/arice_pages.json", "w") as f:
        f.write(json.dumps(desc))


main(sys.argv[1])
