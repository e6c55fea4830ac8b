"""Helpers of the fault, resume, erase and baud end-to-end tests: download through the
simulator, compare the dump with the logger's memory file, trigger faults on conditions
(bytes delivered, simulated time), never on sleeps."""
import threading
import time

from ledl.link.client import Client
from ledl.transfer.download import download
from ledl.errors import DumpError
from ledl.store.dump import dump_path, read_dump
from ledl.store.pages import check_page

SPEED = 25
START = 1765600000.0


def fetch(sim, out, port=None, **kw):
    kw.setdefault("patience", 20.0)
    with Client.open(port or sim.port) as client:
        return download(client, out, **kw)


def ring_pages(memory):
    """{seq: raw} of every page with the magic in a memory image."""
    out = {}
    for index in range(1, 256):
        raw = memory[2048 * index:2048 * (index + 1)]
        info = check_page(raw)
        if info.status.value != "empty":
            out[info.seq] = raw
    return out


def pages_as_on_logger(dump, memory):
    """The seqs of the dump's verified pages that are the logger's byte for byte."""
    return {info.seq for info, rec in dump.best_pages()
            if info.valid and rec.data == memory[rec.address:rec.address + 2048]}


def check_against_memory(report, memory):
    """Every verified page in the dump is the logger's page byte for byte, and every
    page of the logger is either verified in the dump or named by the report."""
    dump = read_dump(report.dump_path)
    have = {}
    for info, rec in dump.best_pages():
        if info.valid:
            assert rec.data == memory[rec.address:rec.address + 2048], f"seq {info.seq} differs"
            have[info.seq] = rec
    on_logger = ring_pages(memory)
    named = set(report.unread) | set(report.bad)
    missing = set(on_logger) - set(have)
    assert missing <= named, f"pages neither in the dump nor reported: {missing - named}"
    if report.config_read:
        config = [r for r in dump.records if r.address == 0][-1]
        assert config.data == memory[:2048]
    return have


def wait_until(condition, timeout=60.0, what="condition", every=0.002):
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out waiting for {what}")
        time.sleep(every)  # polling a condition, not timing the test


class When(threading.Thread):
    """Runs `action()` once `condition()` holds (polled), in the background; `then`
    runs after `condition_after()` holds. Exceptions are kept for `join_checked`."""

    def __init__(self, condition, action, then=None, condition_after=None, timeout=120):
        super().__init__(daemon=True)
        self.condition, self.action = condition, action
        self.then, self.condition_after = then, condition_after
        self.timeout, self.error, self.done = timeout, None, False

    def run(self):
        try:
            wait_until(self.condition, self.timeout, "the fault's trigger")
            self.action()
            if self.then is not None:
                wait_until(self.condition_after, self.timeout, "the fault's end")
                self.then()
            self.done = True
        except Exception as exc:  # reported by join_checked
            self.error = exc

    def join_checked(self):
        self.join(self.timeout)
        if self.error is not None:
            raise self.error
        assert self.done, "the fault never happened"


def bytes_to_host(sim):
    return sim.line.to_host.bytes_out


def sim_time(sim):
    return sim.line.sim_elapsed()


def dump_records(out, logger_id):
    """Records in the dump so far; 0 while the downloader is still creating it (a
    reader polling it can find the file before its header is written)."""
    path = dump_path(out, logger_id)
    try:
        return len(read_dump(path).records) if path.exists() else 0
    except DumpError:
        return 0
