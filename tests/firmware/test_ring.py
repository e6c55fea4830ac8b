# Pages in the ring: wrap-around, stop-when-full, and rebuilding after power cuts.
import random
import struct
from mpytest import run
from ledlfw import pages
from ledlfw.board_unix import PowerCut
from ledlfw.logger import Logger
from ledlfw.ring import RING_PAGES, page_address
from ledlfw.commands import CommandError
from fakeboard import FakeBoard, RamMemory, run_ticks, plain

FRAMES_PER_PAGE = 60


def _page(memory, seq):
    buf = bytearray(pages.PAGE_SIZE)
    memory.read(page_address(seq), buf)
    return buf


def _decoded(memory, seq):
    """(flight, first_frame, samples of channel 0, events) of a valid page, else None."""
    page = _page(memory, seq)
    at = pages.newest_slot(page)
    if at < 0:
        return None
    n_frames, plen, n_events, _c = pages.slot_fields(page, at)
    kind, enc, nch, _id, flight, s, first = pages.fixed_fields(page)
    assert s == seq
    ch0 = [struct.unpack_from("<H", page, 128 + 2 * nch * f)[0] for f in range(n_frames)]
    return flight, first, ch0, pages.events(page, n_events)


def _ramp_logger(memory=None):
    board = FakeBoard(memory)
    lg = plain(Logger(board))
    return board, lg


def _record(board, lg, seconds, level_of_frame=None):
    lg.start()
    run_ticks(lg, board, int(seconds * 200))
    lg.stop()


def test_a_flight_is_a_header_page_and_full_data_pages():
    board, lg = _ramp_logger()
    _record(board, lg, 10)
    flights = lg.flight_list()
    assert flights == [(1, 3, 0, 4, 5, 200)], flights
    page = _page(board.memory, 0)
    at = pages.newest_slot(page)
    n_frames, plen, _e, _c = pages.slot_fields(page, at)
    import json
    header = json.loads(bytes(page[128:128 + plen]))
    assert header["flight"] == 1 and len(header["channels"]) == 16
    assert header["channels"][4]["axis"] == "z"
    assert [(_decoded(board.memory, s)[1], len(_decoded(board.memory, s)[2]))
            for s in range(1, 5)] == [(0, 60), (60, 60), (120, 60), (180, 20)]
    assert _decoded(board.memory, 4)[3] == [(200, pages.EV_END, 0, 0)]


def test_ring_wraps_and_overwrites_the_oldest_pages():
    board, lg = _ramp_logger()
    _record(board, lg, 3 * 250)  # 250 data pages + header: fills the ring
    _record(board, lg, 3 * 20)  # 1 + 20 pages more: overwrites seqs 0..16
    assert lg.ring.next_seq == 251 + 21  # the END event fits in a full page
    assert not lg.ring.has(0) and not lg.ring.has(16) and lg.ring.has(17)
    flights = lg.flight_list()
    assert [f[0] for f in flights] == [1, 2]
    assert flights[0][1] & 1 == 0  # flight 1 lost its header page
    assert flights[0][2] == 17 and flights[1][2:4] == (251, 271)
    # after a restart the same state comes back from the memory alone
    lg2 = Logger(FakeBoard(board.memory))
    assert lg2.flight_list() == flights
    assert lg2.ring.next_seq == lg.ring.next_seq and lg2.ring.next_flight == 3


def test_stop_when_full_stops_and_refuses_to_start():
    board, lg = _ramp_logger()
    lg.set_config({"ring": False})
    lg.start()
    run_ticks(lg, board, 200 * 3 * 260)  # longer than the ring holds
    assert not lg.recording and lg.full
    assert lg.ring.used() == RING_PAGES
    e = None
    try:
        lg.start()
    except CommandError as err:
        e = err
    assert e is not None and e.code == 6
    assert lg.flight_list()[0][5] == 254 * FRAMES_PER_PAGE


def test_events_marks_and_gaps_are_recorded_with_frames():
    board, lg = _ramp_logger()
    lg.start()
    run_ticks(lg, board, 200)  # frames 0..19 (frame 20 is next)
    frame, number = lg.mark(2)
    assert (frame, number) == (20, 1)
    board.adc.failing = True
    run_ticks(lg, board, 30)  # frames 20..22 lost
    board.adc.failing = False
    run_ticks(lg, board, 170)
    lg.stop()
    evs = []
    for seq in range(0, 4):
        d = _decoded(board.memory, seq)
        if d:
            evs.extend(d[3])
    assert (20, pages.EV_MARK, 2, 1) in evs
    gaps = [e for e in evs if e[1] == pages.EV_GAP]
    assert gaps == [(20, pages.EV_GAP, 0, 4)], gaps  # frame 23's window held failures too
    assert _decoded(board.memory, 2)[1] == 24  # the page after the gap starts after it


def _expected_ch0(memory):
    """frame -> channel-0 value of every valid page of flight 1."""
    got = {}
    for seq in range(RING_PAGES):
        d = _decoded(memory, seq)
        if d and d[0] == 1:
            for i, v in enumerate(d[2]):
                got[d[1] + i] = v
    return got


def test_power_cut_at_random_points_keeps_everything_committed():
    random.seed(7)
    cuts = [random.getrandbits(16) % 40000 + 2100 for _ in range(20)]
    # and every third byte across the first page's opening and first commits, so that
    # cuts inside a slot, an event entry and the magic are all tried
    cuts += list(range(2040, 2048 + 128 + 3 * 332 + 64, 3))
    for cut in cuts:
        memory = RamMemory()
        board = FakeBoard(memory)
        lg = plain(Logger(board))
        memory.budget = cut  # the power cut counts from here
        committed = -1
        try:
            lg.start()
            for i in range(200 * 60):
                board.adc.levels[0] = i // 10 % 4096  # channel 0 = frame index
                board.ms += 5
                lg.sampler.tick()
                if i % 10 == 9:
                    lg.drain()
                    committed = lg.recorder.committed_end
            raise AssertionError("no cut happened")
        except PowerCut:
            pass
        memory.budget = -1
        # power back: rebuild from memory alone
        board2 = FakeBoard(memory)
        lg2 = Logger(board2)
        got = _expected_ch0(memory)
        frames = sorted(got)
        assert frames == list(range(len(frames))), "frames not a prefix"
        assert len(frames) >= committed, (cut, len(frames), committed)
        assert len(frames) >= lg.sampler.frame - 10 - 1, (cut, len(frames), lg.sampler.frame)
        for f in frames:
            assert abs(got[f] - f % 4096) <= 1, (f, got[f])  # the filter lags a ramp by 0.6
        flights = lg2.flight_list()
        if flights:
            assert flights[0][5] == len(frames), (flights, len(frames))
        else:  # cut inside the flight's header page: the flight never began
            assert not frames and cut < 4 + 2048, cut  # claim + header page
        # a new flight after the restart gets the next numbers and keeps the old one
        lg2.start()
        run_ticks(lg2, board2, 100)
        lg2.stop()
        assert [f[0] for f in lg2.flight_list()] == ([1, 2] if flights else [1]), \
            (cut, lg2.flight_list(), flights)
        if flights:
            assert _expected_ch0(memory) == got, cut


def test_torn_page_is_caught_by_its_crc():
    board, lg = _ramp_logger()
    _record(board, lg, 6)
    page = _page(board.memory, 1)
    assert pages.newest_slot(page) >= 0
    board.memory.data[page_address(1) + 500] ^= 0x10  # one flipped bit in the payload
    assert pages.newest_slot(_page(board.memory, 1)) < 0
    board.memory.data[page_address(1) + pages.SLOT_A + 3] ^= 1  # and a torn slot
    assert pages.newest_slot(_page(board.memory, 1)) < 0


def test_erase_frees_pages_and_numbers_keep_growing():
    board, lg = _ramp_logger()
    _record(board, lg, 10)
    _record(board, lg, 10)
    n = lg.erase(4)
    assert n == 5 and [f[0] for f in lg.flight_list()] == [2]
    lg.erase(0xFFFFFFFF)
    assert lg.ring.used() == 0
    lg2 = Logger(FakeBoard(board.memory))
    assert lg2.ring.next_seq == 10 and lg2.ring.next_flight == 3
    lg2.start()
    assert lg2.flight == 3


run(globals())
