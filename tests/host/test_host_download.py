"""Download through a pty to the fake logger: plan, stream, verify, re-read, resume."""
import pytest

import pagebuilder as pb
from ledl import formats as f
from ledl.link.client import Client
from ledl.store.verify import load
from ledl.transfer.download import download, plan, runs
from ledl.store.dump import dump_path, read_dump
from ledl.errors import DeviceError

BAUD = 115200  # a pty has no speed; the baud only sets the timeouts


@pytest.fixture
def client(fake_logger):
    with Client.open(fake_logger.port, BAUD) as c:
        yield c


def test_identify_and_list(client, pages):
    ident = client.identify()
    assert ident.logger_id == pb.LOGGER_ID and ident.page_size == 2048
    flights = client.list_flights()
    assert [(fl.flight, fl.first_seq, fl.last_seq) for fl in flights] == [(1, 10, 13), (2, 14, 17)]
    assert flights[0].flags.header


def test_commands(client):
    assert client.start() == 7
    assert client.stop() == (7, 1234)
    with pytest.raises(DeviceError) as err:
        client.mark()
    assert err.value.code == f.ErrorCode.NOT_RECORDING
    assert client.ping(b"abc") == b"abc"
    with pytest.raises(DeviceError, match="UNKNOWN"):
        client.status()  # the fake does not implement STATUS


def test_read_pages_stream(client):
    items = list(client.read_pages(10, 3, chunk=512))
    kinds = [t for t, _ in items]
    assert kinds.count(f.Reply.PAGE_DATA) == 12 and kinds[-1] == f.Reply.READ_DONE
    items = list(client.read_pages(300, 2))
    assert [t for t, _ in items] == [f.Reply.NO_PAGE, f.Reply.NO_PAGE, f.Reply.READ_DONE]


def test_full_download(client, tmp_path, pages):
    seen = []
    report = download(client, tmp_path, progress=seen.append)
    assert report.fetched == len(pages) and report.reread == 0 and not report.bad
    assert report.config_read and report.dump_path == dump_path(tmp_path, pb.LOGGER_ID)
    dump = read_dump(report.dump_path)
    assert dump.config() == {"logger_id": pb.LOGGER_ID}
    assert [rec.data for rec in dump.page_records()] == [raw for _, raw in pages]
    assert seen[-1].done_bytes == 2048 * (len(pages) + 1) and seen[-1].eta_s == 0
    assert 0 < report.efficiency


# The re-read tests fix the packet size at a page (as --chunk 2048 does): the adaptive
# size's climb from small packets (test_host_adapt.py) would move the packet boundaries.
WHOLE = 2048


def test_corrupted_packet_is_reread_alone(client, fake_logger, tmp_path, pages):
    fake_logger.corrupt_once, fake_logger.corrupt_mask = {12, 15}, 0x81  # two bits each
    report = download(client, tmp_path, chunk=WHOLE)
    assert report.fetched == len(pages) and report.reread == 2 and not report.unread
    assert report.lost_packets == 2 and report.duplicate_bytes == 0
    # only the lost packets' bytes are asked for again, by address
    again = [f.ReadMemoryArgs.parse(p) for t, p in fake_logger.commands
             if t == f.Cmd.READ_MEMORY][1:]
    assert sorted((a.address, a.length) for a in again) == [
        (f.page_address(12), 2048), (f.page_address(15), 2048)]


def test_one_flipped_bit_is_repaired_not_reread(client, fake_logger, tmp_path, pages):
    fake_logger.corrupt_once = {12, 15}
    report = download(client, tmp_path, chunk=WHOLE)
    assert report.fetched == len(pages) and report.reread == 0
    assert report.repaired_packets == 2 and report.lost_packets == 0
    dump = read_dump(report.dump_path)
    assert [rec.data for rec in dump.page_records()] == [raw for _, raw in pages]


def test_corrupted_length_of_the_last_page_still_finds_read_done(client, fake_logger, tmp_path,
                                                                 pages):
    # The last page's length field grows by 256: the receiver waits for bytes that never
    # come; when the line goes quiet it drops that start and finds READ_DONE behind it.
    fake_logger.corrupt_once, fake_logger.corrupt_offset = {17}, 5
    report = download(client, tmp_path, read_config=False, chunk=WHOLE)
    assert report.fetched == len(pages) and report.reread == 1


def test_lost_read_done_ends_stream_by_timeout(client, fake_logger, tmp_path, pages):
    fake_logger.lose_done_once = True
    report = download(client, tmp_path, read_config=False)
    assert report.fetched == len(pages)


def test_damaged_page_recorded_once_reread(client, fake_logger, tmp_path, pages):
    address = f.page_address(11)
    fake_logger.memory[address + 24 + 11] ^= 0xFF  # tear seq 11's only commit
    report = download(client, tmp_path)
    assert report.bad == [11] and report.fetched == len(pages) - 1
    assert report.reread == 1  # identical bytes twice: damaged in memory, stop
    statuses = [rec.status for rec in read_dump(report.dump_path).page_records()]
    assert statuses.count(f.RecordStatus.DAMAGED) == 1
    _dump, flights, damaged = load(report.dump_path)
    assert damaged[0].seq == 11 and damaged[0].cost.frames == 60


def test_incremental_download_fetches_only_new_and_last_pages(client, fake_logger, tmp_path):
    download(client, tmp_path)
    more = pb.flight_pages(3, 18, 100)
    for seq, raw in more:
        a = f.page_address(seq)
        fake_logger.memory[a:a + 2048] = raw
    report = download(client, tmp_path)
    # Flight 1 ended (END) and flight 2 was cut (not recording, its last page holds all
    # its frames): nothing can grow there; flight 3 is new.
    assert report.fetched == len(more) and report.skipped == 8
    _dump, flights, _ = load(report.dump_path)
    assert [fl.number for fl in flights] == [1, 2, 3]
    again = download(client, tmp_path, everything=True)
    assert again.fetched == 8 + len(more)


def test_plan_and_runs():
    class Fl:
        def __init__(self, a, b):
            self.first_seq, self.last_seq = a, b

    assert plan([Fl(1, 3), Fl(4, 6)], have={2, 3}) == [1, 4, 5, 6]
    assert plan([Fl(1, 3)], have={1, 2, 3}, everything=True) == [1, 2, 3]
    assert runs([1, 4, 5, 6, 9]) == [(1, 1), (4, 3), (9, 1)]


def test_a_copy_is_final_only_when_it_holds_all_its_page_will_hold():
    from types import SimpleNamespace as NS

    from ledl import formats as f
    from ledl.transfer.download import is_final

    def page(seq, first, n, enc=f.Encoding.ARICE, events=()):
        return NS(kind=f.PageKind.DATA, encoding=enc, n_channels=16, n_frames=n, seq=seq,
                  flight=3, first_frame=first, events=list(events), valid=True,
                  has_event=lambda kind, ev=tuple(events): kind in ev)

    recording = NS(last_seq=12, frames=0, flags=NS(recording=True))
    ended = NS(last_seq=12, frames=400, flags=NS(recording=False))
    # a compressed page copied while it was being recorded holds more than a plain page
    # could, and may still grow
    assert not is_final(page(12, 300, 95), recording)
    assert not is_final(page(11, 200, 95), recording)  # no next page known: fetch again
    # the next page starts right after the copy's last frame: the page was closed there
    assert is_final(page(11, 200, 100), recording, page(12, 300, 5))
    # an older commit (fewer frames than the page closed with) is not final
    assert not is_final(page(11, 200, 60), recording, page(12, 300, 5))
    assert is_final(page(12, 300, 100), ended)
    assert not is_final(page(12, 300, 60), ended)
    assert is_final(page(11, 0, 60, enc=f.Encoding.PLAIN), recording)  # a full plain page


# --- planning one request at a time (link/targets.py) ---------------------------------


def _targets(*seqs, config=False):
    from ledl.link.targets import CONFIG, Target

    out = {s: Target(s, f.page_address(s)) for s in seqs}
    if config:
        out[CONFIG] = Target(CONFIG, 0)
    return out


def test_re_reads_go_first_and_ask_for_exactly_the_hole():
    from ledl.link.targets import next_request

    targets = _targets(10, 11, 12)
    t = targets[10]
    t.whole = False
    t.add(0, bytes(2048))
    t.mask[512:768] = bytes(256)  # one lost 256-byte packet
    r = next_request(targets, 256)
    assert (r.kind, r.first, r.count, r.ranges) == ("memory", t.address + 512, 256,
                                                    {10: (512, 768)})
    t.add(512, bytes(256))
    r = next_request(targets, 256)  # then the pages never read, at most 16 packets
    assert (r.kind, r.first, r.count) == ("pages", 11, 2)


def test_bytes_a_running_stream_may_still_bring_are_not_asked_for():
    from ledl.link.targets import Request, next_request

    targets = _targets(*range(10, 30))
    running = Request("pages", 10, 16, 2048, {s: (0, 2048) for s in range(10, 26)})
    for s in range(10, 26):
        targets[s].whole = False
    for s in range(10, 24):  # 14 pages in, a packet (seq 24) on its way, 25 to come
        targets[s].add(0, bytes(2048))
    running.last_index = 13
    coming = running.still_to_come(targets)
    assert coming == {24: (0, 2048), 25: (0, 2048)}
    r = next_request(targets, 2048, coming)
    assert (r.kind, r.first, r.count) == ("pages", 26, 4)
    memory = Request("memory", targets[24].address + 1024, 3072, 512,
                     {24: (1024, 2048), 25: (0, 2048)})
    memory.last_index = 2  # 1536 bytes in: the rest of seq 25 may still come
    assert memory.still_to_come(targets) == {25: (512, 2048)}


def test_nothing_missing_plans_nothing_and_the_config_area_is_a_hole():
    from ledl.link.targets import CONFIG, next_request

    targets = _targets(config=True)
    r = next_request(targets, 512)
    assert (r.kind, r.first, r.count, list(r.ranges)) == ("memory", 0, 2048, [CONFIG])
    targets[CONFIG].add(0, bytes(2048))
    assert next_request(targets, 512) is None


def test_a_stale_stream_fills_the_dump_before_anything_is_asked(client, fake_logger,
                                                                tmp_path, pages):
    from ledl.link.framing import Packet
    from ledl.transfer.download import Downloader, report_lines

    d = Downloader(client, tmp_path, read_config=False)
    raw = dict(pages)
    d.session.stale = [Packet(f.Reply.PAGE_DATA, 99, f.PageData.build(
        dict(seq=seq, offset=offset, data=raw[seq][offset:offset + 1024])))
        for seq in (11, 12) for offset in (0, 1024)]
    d.session.connect = lambda: client.identify()  # keep the prepared stale packets
    report = d.run()
    assert report.fetched == len(pages) and report.stale_bytes == 4096
    asked = [f.ReadPagesArgs.parse(p) for t, p in fake_logger.commands if t == f.Cmd.READ_PAGES]
    assert not any(a.first_seq <= seq < a.first_seq + a.count for a in asked
                   for seq in (11, 12))
    assert any("kept 4096 B" in line for line in report_lines(report))


def test_an_unpaced_line_prints_no_efficiency(client, tmp_path, pages):
    from ledl.transfer.download import report_lines

    report = download(client, tmp_path)  # a pty moves bytes far faster than its baud
    text = "\n".join(report_lines(report))
    assert report.line_overrun > 1 and "efficiency not measured" in text, text
    report.line_bytes = int(report.capacity_bytes * 0.9)  # as on a real 9600-baud line
    assert f"efficiency {report.efficiency:.3f}" in "\n".join(report_lines(report))


def test_a_logger_of_another_geometry_says_what_differs_not_a_refusal_code(client,
                                                                           fake_logger):
    fake_logger.page_size = 4096
    with pytest.raises(DeviceError) as info:
        client.identify()
    assert info.value.code is None  # exit 4, as any DeviceError
    assert str(info.value).startswith(f"logger {pb.LOGGER_ID} reports page size 4096")
    assert "refused" not in str(info.value)


def test_the_configuration_reply_is_waited_for_as_long_as_its_16_channels_take(monkeypatch):
    from ledl.link.client import Client
    from ledl.link.framing import Packet
    from ledl.link.port import Link

    asked = []
    monkeypatch.setattr(Link, "command", lambda self, cmd, payload, expect, size, retries:
                        asked.append(size) or Packet(f.Reply.CONFIG, 1, b"{}"))
    link = Link.__new__(Link)
    link.baud = 9600
    Client(link).get_config()
    # the default 16-channel configuration is 1438 bytes: 1.5 s at 9600 baud
    assert link.reply_timeout(0, asked[0]) > (1438 + f.PACKET_OVERHEAD) * 10 / 9600 + 0.25
