"""Resume: `ledl download` killed (SIGKILL) or interrupted (Ctrl-C) mid-stream, run
again, continues where it stopped and ends with the logger's bytes; incremental
collection after more recording; --all fetches everything again."""
import signal
import subprocess
import sys

from click.testing import CliRunner

from faulthelpers import (SPEED, START, check_against_memory, dump_records, fetch,
                          pages_as_on_logger,
                          ring_pages, wait_until)
from ledl.cli import cli
from ledl.link.client import Client
from ledl.store.convert import load
from ledl.store.dump import read_dump
from ledl.store.verify import assess
from ledlsim.server import SimLogger

LEDL = [sys.executable, "-m", "ledl.cli"]


def _spawn(port, out):
    return subprocess.Popen(LEDL + ["download", "--no-report", "--port", port, "--out", str(out),
                                    "--no-convert", "--baud-max", "9600"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=_default_sigint)


def _default_sigint():
    # A child that inherits an ignored SIGINT would never see Ctrl-C: reset it.
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _logger_id(sim):
    with Client.open(sim.port) as client:
        return client.identify().logger_id


def test_sigkill_mid_stream_then_run_again(tmp_path):
    # behind a 64 KiB buffer (a serial server, a radio link): the logger sends as fast as
    # the buffer takes, so the killed host's stream is still draining when the next
    # host starts; its pages are kept, not read again
    with SimLogger(encoding="plain", flights=[130], speed=SPEED, start_time=START, seed=8,
                   buffer=64 * 1024) as sim:
        lid = _logger_id(sim)
        pages = len(ring_pages(sim.memory_path.read_bytes()))
        before = sim.line.to_host.bytes_out
        proc = _spawn(sim.port, tmp_path)
        try:
            wait_until(lambda: dump_records(tmp_path, lid) >= 8 or proc.poll() is not None,
                       what="8 records in the dump")
        finally:
            proc.send_signal(signal.SIGKILL)
            proc.wait(10)
        kept = dump_records(tmp_path, lid)
        assert 8 <= kept < pages, kept  # killed mid-stream
        verified_before = sum(rec.status == 0 for rec in
                              read_dump(next(tmp_path.glob("*/*.dump"))).records)
        r = CliRunner().invoke(cli, ["download", "--no-report",
                                     "--port", sim.port, "--out", str(tmp_path)])
        assert r.exit_code == 0, r.output
        line = sim.line.to_host.bytes_out - before
        memory = sim.memory_path.read_bytes()
    dump = read_dump(next(tmp_path.glob("*/*.dump")))
    # a record torn by the kill (rare: one write per record) stays, and costs nothing
    assert not assess(dump, load(dump.path)[1]).lost
    pages = ring_pages(memory)
    have = pages_as_on_logger(dump, memory)
    assert have == set(pages)
    assert f"{verified_before} already in the dump" in r.output, r.output
    payload = 2048 * (len(pages) + 1)  # the ring pages and the configuration area
    # a small memory: the killed run's partial page and what the port drops when it is
    # opened (up to 2 KiB waiting) weigh ~5 % here, 10.1 % once in a loaded suite (the
    # kill landing later in a page); a full memory's figure is the bench's (1.014)
    assert line <= 1.12 * payload, (line, payload, r.output)


def test_ctrl_c_exits_cleanly_and_the_next_run_continues(tmp_path):
    with SimLogger(encoding="plain", flights=[60], speed=SPEED, start_time=START, seed=9) as sim:
        lid = _logger_id(sim)
        proc = _spawn(sim.port, tmp_path)
        try:
            wait_until(lambda: dump_records(tmp_path, lid) >= 5 or proc.poll() is not None,
                       what="5 records in the dump")
            proc.send_signal(signal.SIGINT)
            out, err = proc.communicate(timeout=20)
        finally:
            if proc.poll() is None:
                proc.kill()
        assert proc.returncode == 130, (out, err)
        assert "Traceback" not in err and "Traceback" not in out
        message = [line for line in err.splitlines() if "interrupted" in line]
        assert len(message) == 1 and "run the same command to continue" in message[0], err
        dump = read_dump(next(tmp_path.glob("*/*.dump")))
        assert not dump.torn  # Ctrl-C: the record being written is finished first
        report = fetch(sim, tmp_path)
        memory = sim.memory_path.read_bytes()
    check_against_memory(report, memory)
    assert report.skipped >= 4 and report.fetched + report.skipped == len(ring_pages(memory))


def test_incremental_after_more_recording_refetches_the_grown_page(tmp_path):
    with SimLogger(encoding="plain", flights=[9], speed=SPEED, start_time=START, seed=10) as sim:
        first = fetch(sim, tmp_path)
        assert first.fetched == 4
        with Client.open(sim.port) as client:
            client.start()
            wait_until(lambda: client.status().frames >= 70, what="70 frames")
            flights = client.list_flights()
            assert flights[-1].flags.recording
        during = fetch(sim, tmp_path)  # while recording: the open page is fetched
        assert during.fetched >= 2 and during.skipped == 4
        # pages whose copy is still open (not full, no END): the next download refetches
        open_pages = [info.seq for info, _r in read_dump(during.dump_path).best_pages()
                      if info.kind == 2 and info.n_frames < 60 and not info.events]
        with Client.open(sim.port) as client:
            wait_until(lambda: client.status().frames >= 200, what="200 frames")
            client.stop()
        after = fetch(sim, tmp_path)  # the page that was open grew: fetched again
        memory = sim.memory_path.read_bytes()
        again = fetch(sim, tmp_path / "all", everything=True)
        again_same_dir = fetch(sim, tmp_path, everything=True)
    check_against_memory(after, memory)
    assert after.skipped == 4 + during.fetched - len(open_pages), (after, open_pages)
    assert after.fetched == len(ring_pages(memory)) - after.skipped
    assert again.fetched == again_same_dir.fetched == len(ring_pages(memory))
    check_against_memory(again_same_dir, memory)
