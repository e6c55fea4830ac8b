"""The append-only dump: write, read, torn tails, best copy of a page."""
import pytest

import pagebuilder as pb
from ledl import formats as f
from ledl.store.verify import load
from ledl.store.dump import DumpWriter, read_dump
from ledl.store.verify import assess
from ledl.errors import DumpError


def test_round_trip(dump_file, pages):
    dump = read_dump(dump_file)
    assert dump.logger_id == pb.LOGGER_ID and dump.page_size == 2048 and not dump.torn
    assert len(dump.records) == 1 + len(pages)
    assert dump.config() == {"logger_id": pb.LOGGER_ID}
    assert [info.seq for info, _ in dump.best_pages()] == [s for s, _ in pages]


def test_file_layout_matches_format(dump_file):
    blob = dump_file.read_bytes()
    assert blob[:8] == b"LEDLDUMP" and blob[8:12] == b"\x01\x00\x00\x08"
    assert int.from_bytes(blob[12:16], "little") == pb.LOGGER_ID
    assert blob[16:20] == b"PGRC" and blob[28] == 2  # first record: raw config area
    n = int.from_bytes(blob[24:28], "little")
    assert int.from_bytes(blob[32 + n:36 + n], "little") == f.crc32(blob[16:32 + n])


@pytest.mark.parametrize("cut", [1, 10, 17, 1000, 2067])
def test_torn_last_record_is_reported_and_the_rest_used(dump_file, pages, cut):
    blob = dump_file.read_bytes()
    dump_file.write_bytes(blob[:-cut])
    dump = read_dump(dump_file)
    assert dump.torn and len(dump.damage) == 1 and dump.damage[0].at_end
    intact = [r for r in dump.records if not r.salvaged]
    assert len(intact) == len(pages)  # the last record is damaged, all others intact
    if cut <= 4:  # only the CRC is torn: the page's own commit CRC still holds
        assert [r.salvaged for r in dump.records][-1]


def test_corrupt_record_costs_only_that_record(dump_file, pages):
    blob = bytearray(dump_file.read_bytes())
    blob[16 + 2068 + 16 + 5] ^= 1  # the second record: a page header byte under its CRC
    dump_file.write_bytes(bytes(blob))
    dump = read_dump(dump_file)
    assert len(dump.records) == len(pages)  # config + every page but the first
    (d,) = dump.damage
    assert (d.start, d.end) == (16 + 2068, 16 + 2 * 2068)
    assert [c.seq for c in d.claims if c.seq is not None] == [pages[0][0]]
    check = assess(dump, load(dump_file)[1])
    assert check.lost and check.stretches[0].lost_pages == [pages[0][0]]


def test_reopening_never_cuts_and_appends_after_the_damage(dump_file, pages):
    blob = dump_file.read_bytes()
    dump_file.write_bytes(blob[:-5])
    seq, raw = pages[-1]
    with DumpWriter(dump_file, pb.LOGGER_ID) as w:
        assert w.cut
        w.append(f.page_address(seq), raw, f.RecordStatus.VERIFIED)
    after = dump_file.read_bytes()
    assert after[: len(blob) - 5] == blob[:-5]  # every byte kept as it was
    dump = read_dump(dump_file)
    assert [info.seq for info, _ in dump.best_pages()] == [s for s, _ in pages]
    check = assess(dump, load(dump_file)[1])
    assert check.damaged and not check.lost


def test_most_frames_wins_then_verified(tmp_path):
    path = tmp_path / "d.dump"
    short = pb.build_page(5, 1, samples=pb.ramp(10))
    longer = pb.build_page(5, 1, samples=pb.ramp(30))
    damaged = bytearray(longer)
    damaged[30] ^= 1
    with DumpWriter(path, 1) as w:
        for raw, status in ((longer, 0), (short, 0), (bytes(damaged), 1)):
            w.append(f.page_address(5), raw, status)
    ((info, rec),) = read_dump(path).best_pages()
    assert info.n_frames == 30 and rec.index == 0


def test_not_a_dump(tmp_path):
    bad = tmp_path / "x.dump"
    bad.write_bytes(b"hello world, not a dump at all")  # and no name to recover one
    with pytest.raises(DumpError, match="not a ledl dump"):
        read_dump(bad)
    with pytest.raises(DumpError, match="cannot read"):
        read_dump(tmp_path / "missing.dump")


def test_other_logger_refused(dump_file):
    with pytest.raises(DumpError, match="logger"):
        DumpWriter(dump_file, 99)
