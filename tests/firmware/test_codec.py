# The compressed encoding (encoding 2) on the unix port: round trips through a small
# bit-by-bit decoder written from docs/FORMAT.md, pages that never cost more than plain,
# and no allocation while encoding. Byte identity with the host's reference encoder and
# decoding with numpy are in tests/host/test_host_codec.py.
import array
import micropython
from mpytest import run
from ledlfw import pages
from ledlfw.codec import Coder, ENC_RICE
from ledlfw.recorder import Recorder
from ledlfw.ring import Ring, page_address
from fakeboard import RamMemory

NCH = 16


class Bits:
    def __init__(self, data, pos):
        self.data = data
        self.pos = pos * 8

    def take(self, n):
        v = 0
        for _ in range(n):
            v = (v << 1) | (self.data[self.pos >> 3] >> (7 - (self.pos & 7))) & 1
            self.pos += 1
        return v

    def unary(self):
        q = 0
        while self.take(1) == 0:
            q += 1
        return q


def _sx(v):
    return v - 65536 if v & 0x8000 else v


def decode(payload, n_frames, nch):
    """FORMAT.md "encoding 2", one bit at a time: frame-major lists of samples."""
    if n_frames == 0:
        return []
    out = [[_sx(payload[2 * c] | payload[2 * c + 1] << 8) for c in range(nch)]]
    hist = [[v, v, v] for v in out[0]]
    pos = 2 * nch
    while len(out) < n_frames:
        b = Bits(payload, pos)
        n = b.take(8)
        params = [b.take(6) for _ in range(nch)]
        low = [[b.take(p & 15) for _ in range(n)] if p & 15 != 15 else None for p in params]
        res = []
        for c, p in enumerate(params):
            k = p & 15
            if k == 15:
                res.append([0] * n)
                continue
            u = [(b.unary() << k) | low[c][j] for j in range(n)]
            res.append([(v >> 1) if v & 1 == 0 else -(v >> 1) - 1 for v in u])
        for j in range(n):
            frame = []
            for c, p in enumerate(params):
                x1, x2, x3 = hist[c]
                pred = (0, x1, 2 * x1 - x2, 3 * x1 - 3 * x2 + x3)[p >> 4]
                x = pred + res[c][j]
                hist[c] = [x, x1, x2]
                frame.append(x)
            out.append(frame)
        pos = (b.pos + 7) >> 3
    assert pos == len(payload), (pos, len(payload))
    return out


class Lcg:
    def __init__(self, seed):
        self.s = seed

    def next(self):
        self.s = (self.s * 1103515245 + 12345) & 0x7FFFFFFF
        return self.s >> 8


def _frames(kind, n, seed=1):
    r = Lcg(seed)
    out = []
    for f in range(n):
        if kind == "random":
            out.append([r.next() % 65536 - 32768 for _ in range(NCH)])
        elif kind == "constant":
            out.append([1234 + c for c in range(NCH)])
        elif kind == "step":
            out.append([4095 if (f // 25 + c) % 2 else 0 for c in range(NCH)])
        elif kind == "saturated":
            out.append([4095 if c < 8 else 0 for c in range(NCH)])
        elif kind == "extreme":
            out.append([32767 if (f + c) % 2 else -32768 for c in range(NCH)])
        else:  # flight-like: slow swings, a 2 Hz line, noise; 12-bit counts
            out.append([max(0, min(4095, 2048 + (c * 97 + f * (c + 3)) % 600
                                   + (r.next() % 9) - 4)) for c in range(NCH)])
    return out


def _array(frames):
    return array.array("h", [v for fr in frames for v in fr])


def test_blocks_round_trip():
    for kind in ("random", "constant", "step", "saturated", "extreme", "flight"):
        frames = _frames(kind, 61)
        buf = _array(frames)
        coder = Coder(NCH, 60)
        coder.restart(buf, 0)
        out = bytearray(8000)
        for i in range(2 * NCH):
            out[i] = buf[i // 2] >> (8 * (i & 1)) & 255
        planned = coder.plan(buf, 1, 60)
        end = coder.emit(out, 2 * NCH, buf, 1, 60)
        assert end - 2 * NCH == planned, kind
        assert decode(out[:end], 61, NCH) == frames, kind


class _Queue:
    """Frames as the frame queue hands them over: uint16 slots."""

    def __init__(self, frames):
        self.samples = array.array("H", [v & 0xFFFF for fr in frames for v in fr])


def _recorder(encoding="rice", commit_frames=10):
    memory = RamMemory()
    ring = Ring(memory, 0, 1)
    rec = Recorder(memory, ring, NCH, 0x4C450007)
    rec.begin_flight(1, b'{"flight":1}', True, commit_frames, encoding)
    return memory, ring, rec


def _pages(memory, ring):
    """[(encoding, first_frame, frames)] of every data page, in seq order."""
    out = []
    for seq in range(ring.next_seq):
        page = bytearray(pages.PAGE_SIZE)
        memory.read(page_address(seq), page)
        at = pages.newest_slot(page)
        assert at >= 0, seq
        kind, enc, nch, _id, _f, _s, first = pages.fixed_fields(page)
        n_frames, plen, _e, _c = pages.slot_fields(page, at)
        if kind != pages.KIND_DATA:
            continue
        payload = page[128:128 + plen]
        assert plen <= 2 * nch * n_frames, (seq, plen, n_frames)  # never more than plain
        if enc == ENC_RICE:
            frames = decode(payload, n_frames, nch)
        else:
            assert enc == pages.ENC_PLAIN and plen == 2 * nch * n_frames
            frames = [[_sx(payload[2 * (f * nch + c)] | payload[2 * (f * nch + c) + 1] << 8)
                       for c in range(nch)] for f in range(n_frames)]
        out.append((enc, first, frames))
    return out


def _record(frames, encoding="rice", commit_frames=10):
    memory, ring, rec = _recorder(encoding, commit_frames)
    q = _Queue(frames)
    for f in range(len(frames)):
        rec.add_frame(f, q.samples, f * NCH)
    rec.end_flight(len(frames))
    return _pages(memory, ring)


def _joined(got):
    out = []
    for _enc, first, frames in got:
        assert first == len(out), (first, len(out))
        out.extend(frames)
    return out


def test_recorded_flights_round_trip_in_whole_pages():
    for kind in ("random", "constant", "step", "saturated", "extreme", "flight"):
        frames = _frames(kind, 700, seed=3)
        got = _record(frames)
        assert _joined(got) == frames, kind
        encs = [g[0] for g in got if g[2]]
        if kind in ("random", "extreme"):
            assert set(encs) == {pages.ENC_PLAIN}, (kind, encs)  # does not pay: plain
        else:
            assert set(encs) == {ENC_RICE}, (kind, encs)


def test_noise_bursts_mix_plain_and_compressed_pages_in_one_flight():
    frames = _frames("flight", 300, seed=5) + _frames("random", 130, seed=6) \
        + _frames("flight", 300, seed=7)
    got = _record(frames)
    assert _joined(got) == frames
    encs = [g[0] for g in got if g[2]]
    assert encs[0] == ENC_RICE and pages.ENC_PLAIN in encs and encs[-1] == ENC_RICE, encs


def test_every_commit_frames_a_block_is_committed():
    memory, ring, rec = _recorder("rice", 10)
    q = _Queue(_frames("flight", 200))
    for f in range(95):
        rec.add_frame(f, q.samples, f * NCH)
        assert rec.committed_end == (f + 1) // 10 * 10, (f, rec.committed_end)


def test_compressed_pages_hold_more_flight():
    frames = _frames("flight", 1200, seed=9)
    plain = [g for g in _record(frames, "plain") if g[2]]
    rice = [g for g in _record(frames, "rice") if g[2]]
    assert len(plain) == 20 and len(rice) * 2 <= len(plain), (len(plain), len(rice))


def test_power_cuts_in_compressed_flights_keep_every_commit():
    """The power-cut promise holds for encoding 2: cut the memory's writes at many
    points (inside blocks, slots, magic); what survives is a clean prefix of the frames,
    bit for bit, and holds at least everything committed before the cut."""
    from ledlfw.board_unix import PowerCut
    frames = _frames("flight", 1500, seed=9)
    q = _Queue(frames)
    import gc
    for cut in list(range(2100, 2900, 7)) + list(range(3000, 15000, 397)):
        gc.collect()  # a 512 KiB memory per cut
        memory = RamMemory(cut_after_bytes=cut)
        ring = Ring(memory, 0, 1)
        rec = Recorder(memory, ring, NCH, 0x4C450007)
        committed = 0
        try:
            rec.begin_flight(1, b'{"flight":1}', True, 10, "rice")
            for f in range(len(frames)):
                rec.add_frame(f, q.samples, f * NCH)
                committed = rec.committed_end
            raise AssertionError("no cut")
        except PowerCut:
            pass
        memory.budget = -1
        survived = []
        ring2 = Ring(memory, 0, 1)  # rebuilt from the memory alone
        for seq in range(ring2.next_seq):
            page = bytearray(pages.PAGE_SIZE)
            memory.read(page_address(seq), page)
            at = pages.newest_slot(page)
            if at < 0:
                continue  # the page being opened at the cut: empty, not damaged
            kind, enc, nch, _id, _f, _s, first = pages.fixed_fields(page)
            n_frames, plen, _e, _c = pages.slot_fields(page, at)
            if kind == pages.KIND_DATA:
                assert first == len(survived), (cut, first, len(survived))
                payload = page[128:128 + plen]
                survived.extend(decode(payload, n_frames, nch) if enc == ENC_RICE else
                                [[_sx(payload[2 * (i * nch + c)] |
                                      payload[2 * (i * nch + c) + 1] << 8)
                                  for c in range(nch)] for i in range(n_frames)])
        assert len(survived) >= committed, (cut, len(survived), committed)
        assert survived == frames[:len(survived)], cut


def test_encoding_a_block_allocates_nothing():
    frames = _frames("flight", 61, seed=11)
    buf = _array(frames)
    coder = Coder(NCH, 60)
    out = bytearray(4000)
    coder.restart(buf, 0)
    micropython.heap_lock()
    try:
        for _ in range(5):
            coder.restart(buf, 0)
            coder.plan(buf, 1, 60)
            coder.emit(out, 32, buf, 1, 60)
    finally:
        micropython.heap_unlock()


def test_adding_frames_between_commits_allocates_nothing():
    memory, ring, rec = _recorder("rice", 60)
    q = _Queue(_frames("flight", 60, seed=12))
    rec.add_frame(0, q.samples, 0)
    add = rec.add_frame
    samples = q.samples
    micropython.heap_lock()
    try:
        for f in range(1, 59):
            add(f, samples, f * NCH)
    finally:
        micropython.heap_unlock()
    assert rec.n_pend == 59


run(globals())
