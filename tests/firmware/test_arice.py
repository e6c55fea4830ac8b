# The adaptive encoding (encoding 3, "arice") on the unix port: recorded flights round
# trip through a small bit-by-bit decoder written from docs/FORMAT.md, no page costs
# more than 12 bits a sample (plus the credit), power cuts keep every commit (the
# stream's tail rides in the slot), and the recorder allocates nothing per frame,
# commits included, with any encoding. Byte identity with the host's reference encoder
# and the numpy decoder are in tests/host/test_host_arice.py.
import array
import gc
import micropython
from mpytest import run
from ledlfw import pages
from ledlfw.arice import CREDIT_BITS
from ledlfw.pages import ENC_ARICE
from ledlfw.recorder import Recorder
from ledlfw.ring import Ring, page_address
from fakeboard import RamMemory

NCH = 16


class Bits:
    def __init__(self, data, n_bits):
        self.data = data
        self.n = n_bits
        self.pos = 0

    def take(self, n):
        v = 0
        for _ in range(n):
            assert self.pos < self.n, "read past the stream"
            v = (v << 1) | (self.data[self.pos >> 3] >> (7 - (self.pos & 7))) & 1
            self.pos += 1
        return v


def _zz(e):
    return 2 * e if e >= 0 else -2 * e - 1


def decode(payload, n_bits, n_frames, nch):
    """FORMAT.md "encoding 3", one bit at a time: frame-major lists of samples."""
    if n_frames == 0:
        assert n_bits == 0
        return []
    b = Bits(payload, n_bits)
    first = [b.take(12) for _ in range(nch)]
    out = [first]
    st = [[x, 0, 0, 8, 1, 0, 0, 0, 0] for x in first]  # x, d1, d2, A, N, s0..s3
    excess = -CREDIT_BITS
    for _f in range(1, n_frames):
        frame = []
        for c in range(nch):
            h, d1, d2, a, m, s0, s1, s2, s3 = st[c]
            s = [s0, s1, s2, s3]
            order = 1
            for p in (2, 3, 0):
                if s[p] < s[order]:
                    order = p
            k = 0
            while (m << (k + 1)) < a:
                k += 1
            start = b.pos
            if k >= 11 or excess > 0:
                x = b.take(12)
            else:
                q = 0
                while q < 12 and b.take(1) == 0:
                    q += 1
                if q == 12:
                    x = b.take(12)
                else:
                    u = (q << k) | b.take(k)
                    e = (u >> 1) if u & 1 == 0 else -(u >> 1) - 1
                    x = (0, h, h + d1, h + d1 + d2)[order] + e
                excess += b.pos - start - 12
            e1 = x - h
            e2 = e1 - d1
            us = [_zz(x), _zz(e1), _zz(e2), _zz(e2 - d2)]
            a += us[order]
            m += 1
            if m >= 16:
                a >>= 1
                m >>= 1
            st[c] = [x, e1, e2, a, m] + [s[p] + us[p] - (s[p] >> 5) for p in range(4)]
            frame.append(x)
        out.append(frame)
    assert n_bits - b.pos < 8, (n_bits, b.pos)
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
        if kind == "random16":
            out.append([r.next() % 65536 - 32768 for _ in range(NCH)])
        elif kind == "noise12":
            out.append([r.next() % 4096 for _ in range(NCH)])
        elif kind == "constant":
            out.append([1234 + c for c in range(NCH)])
        elif kind == "step":
            out.append([4095 if (f // 25 + c) % 2 else 0 for c in range(NCH)])
        elif kind == "spikes":
            out.append([4095 if (f * 7 + c) % 5 == 0 else r.next() % 40 for c in range(NCH)])
        else:  # flight-like: slow swings, a line, noise; 12-bit counts
            out.append([max(0, min(4095, 2048 + (c * 97 + f * (c + 3)) % 600
                                   + (r.next() % 9) - 4)) for c in range(NCH)])
    return out


def _sx(v):
    return v - 65536 if v & 0x8000 else v


class _Queue:
    def __init__(self, frames):
        self.samples = array.array("H", [v & 0xFFFF for fr in frames for v in fr])


def _recorder(encoding="arice", commit_frames=10, memory=None):
    memory = memory or RamMemory()
    ring = Ring(memory, 0, 1)
    rec = Recorder(memory, ring, NCH, 0x4C450007)
    rec.begin_flight(1, b'{"flight":1}', True, commit_frames, encoding)
    return memory, ring, rec


def _data_pages(memory, ring, strict=True):
    """[(encoding, first_frame, frames, bits)] of every committed data page, seq order."""
    out = []
    for seq in range(ring.next_seq):
        page = bytearray(pages.PAGE_SIZE)
        memory.read(page_address(seq), page)
        at = pages.newest_slot(page)
        if at < 0:
            assert not strict, seq
            continue
        kind, enc, nch, _id, _f, _s, first = pages.fixed_fields(page)
        n_frames, plen, _e, _c = pages.slot_fields(page, at)
        if kind != pages.KIND_DATA:
            continue
        payload = page[128:128 + min(plen, pages.PAYLOAD_SIZE)]
        if enc == ENC_ARICE:
            payload += pages.stream_spill(page, plen)
            tail_bits = page[at + 6]
            bits = 8 * plen + tail_bits
            frames = decode(payload + bytes([page[at + 7]]), bits, n_frames, nch)
        else:
            assert enc == pages.ENC_PLAIN and plen == 2 * nch * n_frames, enc
            bits = 16 * nch * n_frames
            frames = [[_sx(payload[2 * (f * nch + c)] | payload[2 * (f * nch + c) + 1] << 8)
                       for c in range(nch)] for f in range(n_frames)]
        out.append((enc, first, frames, bits))
    return out


def _record(frames, encoding="arice", commit_frames=10):
    memory, ring, rec = _recorder(encoding, commit_frames)
    q = _Queue(frames)
    for f in range(len(frames)):
        rec.add_frame(f, q.samples, f * NCH)
    rec.end_flight(len(frames))
    return _data_pages(memory, ring)


def _joined(got):
    out = []
    for _enc, first, frames, _bits in got:
        assert first == len(out), (first, len(out))
        out.extend(frames)
    return out


def test_recorded_flights_round_trip_in_whole_pages():
    for kind in ("random16", "noise12", "constant", "step", "spikes", "flight"):
        frames = _frames(kind, 700, seed=3)
        got = _record(frames)
        assert _joined(got) == frames, kind
        encs = set(g[0] for g in got if g[2])
        if kind == "random16":
            assert encs == {pages.ENC_PLAIN}, (kind, encs)  # not 12-bit counts: plain
        else:
            assert encs == {ENC_ARICE}, (kind, encs)


def test_no_page_costs_more_than_12_bits_a_sample():
    for kind in ("noise12", "step", "spikes", "flight", "constant"):
        for enc, _first, frames, bits in _record(_frames(kind, 900, seed=4)):
            if enc == ENC_ARICE and frames:
                assert bits <= 12 * NCH * len(frames) + CREDIT_BITS + 12, (kind, bits)


def test_compressed_pages_hold_more_flight():
    frames = _frames("flight", 1200, seed=9)
    plain = [g for g in _record(frames, "plain") if g[2]]
    ar = [g for g in _record(frames, "arice") if g[2]]
    assert len(plain) == 20 and len(ar) * 2 <= len(plain), (len(plain), len(ar))


def test_out_of_range_frames_switch_to_plain_pages_and_back():
    frames = _frames("flight", 300, seed=5) + _frames("random16", 130, seed=6) \
        + _frames("flight", 300, seed=7)
    got = _record(frames)
    assert _joined(got) == frames
    encs = [g[0] for g in got if g[2]]
    assert encs[0] == ENC_ARICE and pages.ENC_PLAIN in encs and encs[-1] == ENC_ARICE, encs


def test_every_commit_frames_a_commit():
    for cf in (1, 3, 10, 60):
        memory, ring, rec = _recorder("arice", cf)
        q = _Queue(_frames("flight", 400))
        for f in range(395):
            rec.add_frame(f, q.samples, f * NCH)
            assert rec.committed_end == (f + 1) // cf * cf, (cf, f, rec.committed_end)


def test_events_and_gaps_between_frames():
    memory, ring, rec = _recorder("arice", 10)
    frames = _frames("flight", 400, seed=8)
    q = _Queue(frames)
    kept = []
    for f in range(400):
        if 120 <= f < 127:
            continue  # a gap
        rec.add_frame(f, q.samples, f * NCH)
        kept.append(frames[f])
        if f % 37 == 5:
            rec.add_event(f + 1, pages.EV_MARK, pages.SRC_HOST, f)
    rec.end_flight(400)
    got = _data_pages(memory, ring)
    out = []
    for _enc, first, fr, _b in got:
        out.extend(fr)
    assert out == kept


def test_power_cuts_keep_every_commit():
    """Cut the memory's writes at many points (inside the stream, a slot, the magic):
    what survives is a clean prefix of the frames, bit for bit, and holds at least
    everything committed before the cut: the tail bits in the slot make a commit exact."""
    from ledlfw.board_unix import PowerCut
    frames = _frames("flight", 1200, seed=9)
    q = _Queue(frames)
    for cut in list(range(2100, 2700, 11)) + list(range(3000, 15000, 409)):
        gc.collect()
        memory = RamMemory(cut_after_bytes=cut)
        committed = 0
        try:
            _m, _r, rec = _recorder("arice", 10, memory)
            for f in range(len(frames)):
                rec.add_frame(f, q.samples, f * NCH)
                committed = rec.committed_end
            raise AssertionError("no cut")
        except PowerCut:
            pass
        memory.budget = -1
        survived = []
        for _enc, first, fr, _b in _data_pages(memory, Ring(memory, 0, 1), strict=False):
            assert first == len(survived), (cut, first, len(survived))
            survived.extend(fr)
        assert len(survived) >= committed, (cut, len(survived), committed)
        assert survived == frames[:len(survived)], cut


def _tables(memory, ring):
    """[(encoding, n_events, claimed slots, events)] of every committed data page."""
    out = []
    for seq in range(ring.next_seq):
        page = bytearray(pages.PAGE_SIZE)
        memory.read(page_address(seq), page)
        at = pages.newest_slot(page)
        kind, enc = page[5], page[6]
        if at < 0 or kind != pages.KIND_DATA:
            continue
        _n, plen, n_events, _c = pages.slot_fields(page, at)
        n_bytes = plen + (page[at + 6] > 0)
        claimed = max(0, (n_bytes - pages.PAYLOAD_SIZE + 7) // 8)
        assert enc == ENC_ARICE or claimed == 0, (enc, plen)
        out.append((enc, n_events, claimed, pages.events(page, n_events)))
    return out


def test_streams_claim_the_event_slots_nobody_uses():
    """Full pages of hard data run their stream on into the event table, slot 9 first,
    8 bytes a slot: more frames a page than the payload alone holds."""
    for kind in ("noise12", "spikes", "flight"):
        memory, ring, rec = _recorder("arice", 10)
        frames = _frames(kind, 900, seed=4)
        q = _Queue(frames)
        for f in range(900):
            rec.add_frame(f, q.samples, f * NCH)
        rec.end_flight(900)
        tables = _tables(memory, ring)
        assert max(t[2] for t in tables) >= 5, (kind, tables)
        assert all(n + c <= pages.MAX_EVENTS for _e, n, c, _ev in tables), tables
        assert _joined(_data_pages(memory, ring)) == frames, kind
    # 12 bits a sample: 1920 bytes hold 80 frames of 16 channels, the slots one more
    assert _data_pages(memory, ring)[0][2] and \
        len(_record(_frames("noise12", 200, seed=2))[0][2]) == 81


def test_events_and_a_claiming_stream_share_the_table():
    """Marks land in slots 0, 1, ... while the stream claims slots 9, 8, ...; when the
    next event or frame would collide the page closes, and nothing is lost: every frame
    and every event comes back, in order."""
    memory, ring, rec = _recorder("arice", 10)
    frames = _frames("noise12", 700, seed=6)
    q = _Queue(frames)
    made = []
    for f in range(700):
        rec.add_frame(f, q.samples, f * NCH)
        burst = 12 if f == 400 else (1 if f % 13 == 4 else 0)
        for _ in range(burst):
            made.append((f + 1, pages.EV_MARK, pages.SRC_HOST, len(made) + 1))
            rec.add_event(*made[-1])
    rec.end_flight(700)
    tables = _tables(memory, ring)
    got = [tuple(e) for t in tables for e in t[3]]
    assert got == made + [(700, pages.EV_END, 0, 0)], got
    assert all(n + c <= pages.MAX_EVENTS for _e, n, c, _ev in tables), tables
    assert any(n > 0 and c > 0 and n + c == pages.MAX_EVENTS for _e, n, c, _ev in tables)
    assert _joined(_data_pages(memory, ring)) == frames


def test_power_cuts_while_the_stream_is_in_the_event_table():
    """Cuts around the ends of pages whose streams claim slots (the commits that write
    the event table): a clean prefix survives, holding every committed frame."""
    from ledlfw.board_unix import PowerCut
    frames = _frames("noise12", 260, seed=3)
    q = _Queue(frames)
    for cut in list(range(4500, 4950, 7)) + list(range(7400, 7850, 17)):
        gc.collect()
        memory = RamMemory(cut_after_bytes=cut)
        committed = 0
        try:
            _m, _r, rec = _recorder("arice", 10, memory)
            for f in range(len(frames)):
                rec.add_frame(f, q.samples, f * NCH)
                if f % 30 == 29:
                    rec.add_event(f + 1, pages.EV_MARK, pages.SRC_HOST, f)
                committed = rec.committed_end
            raise AssertionError("no cut")
        except PowerCut:
            pass
        memory.budget = -1
        survived = []
        for _enc, first, fr, _b in _data_pages(memory, Ring(memory, 0, 1), strict=False):
            assert first == len(survived), (cut, first, len(survived))
            survived.extend(fr)
        assert len(survived) >= committed, (cut, len(survived), committed)
        assert survived == frames[:len(survived)], cut


def _no_allocation(encoding, kind):
    memory, ring, rec = _recorder(encoding, 10)
    frames = _frames(kind, 400, seed=12)
    q = _Queue(frames)
    add = rec.add_frame
    samples = q.samples
    for f in range(3):
        add(f, samples, f * NCH)
    micropython.heap_lock()
    try:
        for f in range(3, 400):  # commits every 10 frames, several pages opened and closed
            add(f, samples, f * NCH)
    finally:
        micropython.heap_unlock()
    assert rec.committed_end == 400 and ring.next_seq > 2, (encoding, ring.next_seq)


def test_recording_allocates_nothing_commits_included():
    for encoding in ("arice", "rice", "plain"):
        for kind in ("flight", "noise12"):
            _no_allocation(encoding, kind)


def test_the_logger_main_loop_allocates_nothing():
    """Sampling, filtering, the frame queue and the recorder with the default encoding,
    commits and page changes included, under heap_lock (FakeBoard's ADC)."""
    from ledlfw.logger import Logger
    from fakeboard import FakeBoard
    board = FakeBoard()
    lg = Logger(board)
    assert lg.config["encoding"] == "arice"
    lg.start()
    tick = lg.sampler.tick
    drain = lg.drain
    levels = board.adc.levels
    for t in range(40):
        tick()
    drain()
    micropython.heap_lock()
    try:
        for t in range(40, 200 * 60):  # a minute: ~120 commits, several pages
            for i in range(16):
                levels[i] = (t * (i + 3) + i * 200) % 4096
            tick()
            if t % 10 == 9:
                drain()
    finally:
        micropython.heap_unlock()
    lg.stop()
    assert lg.recorder.committed_end >= 1190 and lg.ring.next_seq > 4, lg.ring.next_seq


def test_slots_match_the_page_module():
    from ledlfw import slots
    page = bytearray(pages.PAGE_SIZE)
    pages.init_header(page, pages.KIND_DATA, ENC_ARICE, NCH, 7, 1, 5, 100)
    for i in range(128, 600):
        page[i] = (i * 37) & 255
    pages.put_event(page, 0, 101, pages.EV_MARK, 2, 1)
    other = bytearray(page)
    for commit in (0, 1, 2, 255):
        a = pages.fill_slot(page, commit, 33, 470, 1)
        b = slots.fill_slot(other, commit, 33, 470, 1)
        assert a == b and page == other, commit
    at = slots.fill_slot(other, 3, 33, 470, 1, 5, 0xA8)
    assert other[at + 6] == 5 and other[at + 7] == 0xA8 and pages.newest_slot(other) == at


if __name__ == "__main__":
    run(globals())
