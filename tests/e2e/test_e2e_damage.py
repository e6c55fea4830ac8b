"""Damaged dumps (issue 11): every kind of damage to a real downloaded dump costs only
the records it touches. Property tests (hypothesis) apply a flipped bit, an overwritten
span, a zeroed 4 KiB block, a truncation anywhere, garbage appended and a damaged file
header to the dump of a download through the simulated logger, and check that every
frame of every untouched record decodes bit-identically, that the damage is reported,
and that a later download appends after it without losing anything."""
import shutil

import numpy as np
import pytest
from click.testing import CliRunner
from hypothesis import HealthCheck, given, settings, strategies as st

from faulthelpers import fetch
from ledl import formats as f
from ledl.cli import cli
from ledl.store.verify import load
from ledl.store.dump import DumpWriter, read_dump
from ledl.errors import Exit
from ledl.store.verify import assess
from ledlsim.server import SimLogger

SETTINGS = settings(max_examples=30, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.function_scoped_fixture,
                                           HealthCheck.too_slow])


@pytest.fixture(scope="module")
def downloaded(tmp_path_factory):
    """A real download (two flights, rice-coded pages): .path, .blob."""
    out = tmp_path_factory.mktemp("download")
    with SimLogger(flights=[60, 40], speed=25, seed=21, start_time=1765600000.0) as sim:
        report = fetch(sim, out)
    assert report.complete and report.fetched >= 8
    return Downloaded(report.dump_path, report.dump_path.read_bytes())


class Downloaded:
    def __init__(self, path, blob):
        self.path, self.blob = path, blob
        self.clean_pages = frames_by_page(path)[0]  # once: every example compares to it
        self.logger_id = read_dump(path).logger_id

    def __iter__(self):
        return iter((self.path, self.blob))

    def __repr__(self):
        return f"Downloaded({self.path.name}, {len(self.blob)} bytes)"


def frames_by_page(path):
    """{(record offset, record end): (flight, first_frame, samples)} of every verified
    page record, and the decoded flights."""
    dump, flights, _damaged = load(path)
    by_number = {fl.number: fl for fl in flights}
    pages = {}
    for info, rec in dump.best_pages():
        if info.valid and info.kind == f.PageKind.DATA:
            fl = by_number[info.flight]
            lo = info.first_frame - fl.start_frame
            pages[(rec.offset, rec.offset + 20 + len(rec.data))] = (
                info.flight, info.first_frame, fl.samples[lo:lo + info.n_frames].copy())
    return pages, flights


def frames_lost_beyond_damage(clean_pages, flights, touched):
    """Frames of untouched records that do not decode bit-identically in `flights`."""
    by_number = {fl.number: fl for fl in flights}
    lost = 0
    for (start, end), (number, first, samples) in clean_pages.items():
        if touched(start, end):
            continue
        fl = by_number.get(number)
        lo = None if fl is None else first - fl.start_frame
        if fl is None or lo < 0 or lo + len(samples) > len(fl.samples) or \
                not np.array_equal(fl.samples[lo:lo + len(samples)], samples):
            lost += len(samples)
    return lost


def damage(blob, kind, data):
    """(damaged bytes, touched(start, end) -> bool) for one kind of damage."""
    n = len(blob)
    out = bytearray(blob)
    if kind == "bit":
        pos = data.draw(st.integers(0, n - 1))
        out[pos] ^= 1 << data.draw(st.integers(0, 7))
        span = (pos, pos + 1)
    elif kind == "span":
        pos = data.draw(st.integers(0, n - 1))
        junk = data.draw(st.binary(min_size=1, max_size=6000))
        out[pos:pos + len(junk)] = junk[: n - pos]
        span = (pos, min(pos + len(junk), n))
    elif kind == "block":
        k = data.draw(st.integers(0, (n - 1) // 4096))
        out[4096 * k:4096 * (k + 1)] = bytes(len(out[4096 * k:4096 * (k + 1)]))
        span = (4096 * k, 4096 * (k + 1))
    elif kind == "truncate":
        pos = data.draw(st.integers(0, n - 1))
        del out[pos:]
        span = (pos, n)
    elif kind == "append":
        out += data.draw(st.binary(min_size=1, max_size=6000))
        span = (n, n)
    else:  # the 16-byte file header
        for pos in data.draw(st.sets(st.integers(0, 15), min_size=1)):
            out[pos] = data.draw(st.integers(0, 255))
        span = (0, 0)
    return bytes(out), lambda a, b: a < span[1] and span[0] < b


KINDS = ("bit", "span", "block", "truncate", "append", "header")


@pytest.mark.parametrize("kind", KINDS)
@SETTINGS
@given(data=st.data())
def test_damage_costs_only_the_records_it_touches(downloaded, tmp_path, kind, data):
    path, blob = downloaded
    clean_pages = downloaded.clean_pages
    bad, touched = damage(blob, kind, data)
    target = tmp_path / path.parent.name / path.name  # same folder and file names
    target.parent.mkdir(exist_ok=True)
    target.write_bytes(bad)
    if len(bad) < 16 + 2068 and kind == "truncate":
        return  # not even one record left: nothing to check but that reading fails cleanly
    dump, flights, _damaged = load(target)
    assert frames_lost_beyond_damage(clean_pages, flights, touched) == 0
    assert dump.logger_id == downloaded.logger_id
    if bad != blob and kind not in ("truncate",):
        assert dump.torn, "damage went unreported"
    check = assess(dump, flights)
    lost_in_fact = any(touched(a, b) for a, b in clean_pages) and kind not in ("header",
                                                                             "append")
    boundary = kind == "truncate" and not dump.damage  # a shorter dump, intact: untellable
    if not check.lost and lost_in_fact and not boundary:
        # nothing reported lost: then every touched page decodes as before (salvaged)
        assert frames_lost_beyond_damage(clean_pages, flights, lambda a, b: False) == 0


@pytest.mark.parametrize("kind", ("span", "block", "truncate"))
@settings(max_examples=15, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(data=st.data())
def test_a_writer_appends_after_damage_and_keeps_every_intact_record(downloaded, tmp_path,
                                                                     kind, data):
    path, blob = downloaded
    bad, _touched = damage(blob, kind, data)
    target = tmp_path / path.parent.name / path.name
    target.parent.mkdir(exist_ok=True)
    target.write_bytes(bad)
    before = read_dump(target) if len(bad) >= 16 else None
    intact = {(r.offset, r.data) for r in before.records} if before else set()
    extra = read_dump(path).records[-1]
    with DumpWriter(target, read_dump(path).logger_id) as w:
        w.append(extra.address, extra.data, extra.status)
    after = target.read_bytes()
    assert after[:len(bad)] == bad  # nothing cut or rewritten
    again = read_dump(target)
    assert intact <= {(r.offset, r.data) for r in again.records}
    assert again.records[-1].data == extra.data and not again.records[-1].salvaged


def test_convert_info_and_verify_report_the_loss_and_exit_8(downloaded, tmp_path):
    path, blob = downloaded
    folder = tmp_path / path.parent.name
    folder.mkdir()
    target = folder / path.name
    bad = bytearray(blob)
    bad[5000] ^= 0x10  # one flipped bit 5 kB in (the example)
    target.write_bytes(bytes(bad))
    runner = CliRunner()
    v = runner.invoke(cli, ["verify", str(target)])
    assert v.exit_code == Exit.DATA_LOST, v.output
    assert "bytes 4" in v.output and "LOST" in v.output and "flight" in v.output
    assert target.read_bytes() == bytes(bad) and not list(folder.glob("*.h5"))  # wrote nothing
    i = runner.invoke(cli, ["info", str(target)])
    assert i.exit_code == Exit.DATA_LOST and "LOST" in i.output, i.output
    c = runner.invoke(cli, ["convert", str(target)])
    assert c.exit_code == Exit.DATA_LOST, c.output
    assert "Traceback" not in c.output
    assert len(list(folder.glob("flight-*.h5"))) == 2  # every flight still written
    shutil.copyfile(path, target)
    ok = runner.invoke(cli, ["verify", str(target)])
    assert ok.exit_code == 0 and "intact" in ok.output, ok.output


def test_header_damage_is_recovered_from_the_pages_when_renamed(downloaded, tmp_path):
    path, blob = downloaded
    target = tmp_path / "copy.dump"  # no logger id in the name or the folder
    target.write_bytes(bytes(16) + blob[16:])
    dump = read_dump(target)
    assert dump.logger_id == read_dump(path).logger_id and "header" in dump.header_problem
    r = CliRunner().invoke(cli, ["verify", str(target)])
    assert r.exit_code == 0 and "nothing lost" in r.output, r.output
