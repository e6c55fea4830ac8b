"""A full disk (issue 25): one line naming the file, exit 10 (DISK_FULL), and no partial
output: the old file kept whole, no temporary file left, a dump exactly as it was.

The disk is "full" by RLIMIT_FSIZE in a subprocess (SIGXFSZ ignored, so a write past
the limit fails with EFBIG, as it would with ENOSPC; no root needed). Before, the same
limit gave `ledl convert` dozens of HDF5 tracebacks and a segmentation fault, and left
truncated outputs."""
import errno
import subprocess
import sys

import pytest

from safetyfiles import LOGGER_ID, converted, digest, write_dump
from ledl.errors import DiskFullError, Exit
from ledl.store import atomic
from ledl.store.dump import read_dump

LIMITED = """import resource, signal, sys
signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
limit = int(sys.argv[1])
resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
"""
LEDL = LIMITED + """sys.argv = ["ledl"] + sys.argv[2:]
from ledl.cli import cli
cli()
"""


def limited(limit, *args):
    return subprocess.run([sys.executable, "-c", LEDL, str(limit), *map(str, args)],
                          capture_output=True, text=True, timeout=120)


def _error_line(r):
    lines = [ln for ln in (r.stdout + r.stderr).splitlines() if ln.strip()]
    assert r.returncode == Exit.DISK_FULL, r.stdout + r.stderr
    assert "Traceback" not in r.stderr and "Exception ignored" not in r.stderr, r.stderr
    return lines[-1]


def _leftovers(folder):
    return [p.name for p in folder.rglob("*") if p.name.endswith(".tmp")]


def test_convert_on_a_full_disk_keeps_the_old_flight_and_says_which_file(tmp_path):
    dump, flights = converted(tmp_path / "day")
    before = {p.name: digest(p) for p in dump.parent.iterdir() if p.suffix != ".lock"}
    r = limited(20000, "convert", dump, "--force")
    line = _error_line(r)
    assert "flight-001.h5: no space left" in line and "the old file is kept" in line
    assert {p.name: digest(p) for p in dump.parent.iterdir() if p.suffix != ".lock"} == before
    assert not _leftovers(dump.parent)


def test_export_and_report_leave_no_partial_file(tmp_path):
    dump, flights = converted(tmp_path / "day")
    r = limited(3000, "export", flights[0], "--csv")
    assert "flight-001.csv: no space left" in _error_line(r)
    assert not flights[0].with_suffix(".csv").exists()
    out = tmp_path / "report"
    r = limited(6000, "report", flights[0], "--out", out)
    assert ".png: no space left" in _error_line(r)
    assert not _leftovers(out)
    assert all(p.read_bytes().endswith(b"IEND\xaeB`\x82") for p in out.rglob("*.png"))


DUMP_WRITER = LIMITED + """import sys
sys.path.insert(0, sys.argv[3])
import pagebuilder as pb
from ledl import formats as f
from ledl.errors import DiskFullError
from ledl.store.dump import DumpWriter
try:
    with DumpWriter(sys.argv[2], pb.LOGGER_ID) as w:
        for seq, raw in pb.flight_pages(1, 10, 2000):
            w.append(f.page_address(seq), raw, f.RecordStatus.VERIFIED)
except DiskFullError as exc:
    print(exc)
"""


@pytest.mark.parametrize("limit", [8, 30000])
def test_a_full_disk_never_leaves_a_torn_record_or_an_empty_dump(tmp_path, limit):
    from pathlib import Path

    path = tmp_path / f"logger-{LOGGER_ID}.dump"
    host_tests = Path(__file__).parents[1] / "host"
    r = subprocess.run([sys.executable, "-c", DUMP_WRITER, str(limit), str(path),
                        str(host_tests)], capture_output=True, text=True, timeout=60)
    assert "no space left" in r.stdout and str(path) in r.stdout, r.stdout + r.stderr
    if limit < 16:  # not even the header fitted: no dump left behind (it was ours)
        assert not path.exists()
        return
    dump = read_dump(path)
    assert dump.size <= limit and not dump.damage and not dump.header_problem
    assert dump.records and dump.size == dump.good_size  # ends on a whole record


def test_atomic_outputs_on_enospc_keep_the_old_file(tmp_path, monkeypatch):
    target = tmp_path / "notes.csv"
    target.write_text("old\n")

    def full(*_):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(atomic.os, "fsync", full)
    with pytest.raises(DiskFullError, match="notes.csv: no space left.*old file is kept"):
        atomic.write_text(target, "new\n", force=True)
    assert target.read_text() == "old\n" and list(tmp_path.iterdir()) == [target]


def test_the_free_space_is_asked_before_a_flight_is_written(tmp_path, monkeypatch):
    import shutil

    dump = write_dump(tmp_path / f"logger-{LOGGER_ID}.dump")
    usage = shutil.disk_usage(tmp_path)
    monkeypatch.setattr(shutil, "disk_usage", lambda p: usage._replace(free=4096))
    from safetyfiles import one_line, run

    line = one_line(run("convert", dump), {Exit.DISK_FULL})
    assert "flight-001.h5: 4096 bytes free" in line
    assert not list(tmp_path.glob("flight-*")) and not _leftovers(tmp_path)
