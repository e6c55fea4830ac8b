"""Never lose what the PC holds (issue 11), end to end: a host killed mid-stream, then a
resume through the simulator counting the bytes on the line; a damaged dump topped up
from a logger that no longer has the data; ports with no logger behind them (silent,
echoing, sending garbage); two downloads on one port or into one folder."""
import os
import random
import signal
import subprocess
import sys
import threading
import time

import pytest
from click.testing import CliRunner

from faulthelpers import (START, check_against_memory, dump_records, fetch,
                          pages_as_on_logger, ring_pages,
                          wait_until)
from ledl.cli import cli
from ledl.link.client import Client
from ledl.store.dump import read_dump
from ledl.store.lock import FolderLock
from ledl.errors import Exit
from ledlsim.server import SimLogger

LEDL = [sys.executable, "-m", "ledl.cli"]


def _spawn(port, out, *extra):
    return subprocess.Popen(LEDL + ["download", "--no-report", "--port", port, "--out", str(out),
                                    "--no-convert", *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def test_sigkill_mid_stream_then_resume_carries_little_more_than_the_payload(tmp_path):
    # speed 2: each reply would wait behind a 2 KiB stream packet (1 s of real time),
    # longer than the reply timeout, if the new session did not end the old stream
    with SimLogger(encoding="plain", flights=[50], speed=2, start_time=START, seed=31) as sim:
        with Client.open(sim.port) as client:
            lid = client.identify().logger_id
        pages = len(ring_pages(sim.memory_path.read_bytes()))
        payload = 2048 * (pages + 1)  # the ring pages and the configuration area
        before = sim.line.to_host.bytes_out
        proc = _spawn(sim.port, tmp_path)
        try:
            wait_until(lambda: dump_records(tmp_path, lid) >= pages // 2
                       or proc.poll() is not None, timeout=120, what="half the pages")
        finally:
            proc.send_signal(signal.SIGKILL)
            proc.wait(10)
        r = CliRunner().invoke(cli, ["download", "--no-report",
                                     "--port", sim.port, "--out", str(tmp_path),
                                     "--no-convert"])
        assert r.exit_code == 0, r.output
        line = sim.line.to_host.bytes_out - before
        memory = sim.memory_path.read_bytes()
    dump = read_dump(next(tmp_path.glob("*/*.dump")))
    have = pages_as_on_logger(dump, memory)
    assert have == set(ring_pages(memory))
    # a small memory: IDENTIFY, LIST and framing weigh more than on a full one (bench)
    assert line <= 1.10 * payload, (line, payload)


def test_a_restart_behind_a_deep_buffer_waits_for_it_and_keeps_its_pages(tmp_path):
    # A serial server / radio link holding 128 KiB between logger and PC: the logger
    # (unpaced behind it) has filled it with a dead host's READ stream, which drains at
    # the line's speed (6.6 s here) ahead of any answer to the new host, longer than
    # its --patience. Every packet of it is a verified page the new host wants.
    with SimLogger(encoding="plain", flights=[190], speed=20, start_time=START, seed=35,
                   buffer=128 * 1024) as sim:
        pages = len(ring_pages(sim.memory_path.read_bytes()))
        payload = 2048 * (pages + 1)  # the ring pages and the configuration area
        before = sim.line.to_host.bytes_out
        dead = subprocess.Popen([sys.executable, "-c",
                                 "import sys, time; from ledl.link.client import Client;"
                                 f"c = Client.open({sim.port!r});"
                                 f"c.send_read_pages(0, {pages}); print('sent', flush=True);"
                                 "time.sleep(600)"], stdout=subprocess.PIPE, text=True)
        assert dead.stdout.readline().strip() == "sent"
        wait_until(lambda: len(sim.line.to_host.fifo) >= 100 * 1024, what="a full buffer")
        dead.kill()
        dead.wait(10)
        r = CliRunner().invoke(cli, ["download", "--no-report",
                                     "--port", sim.port, "--out", str(tmp_path),
                                     "--no-convert", "--patience", "3"])
        assert r.exit_code == 0, r.output
        line = sim.line.to_host.bytes_out - before
        memory = sim.memory_path.read_bytes()
    dump = read_dump(next(tmp_path.glob("*/*.dump")))
    have = pages_as_on_logger(dump, memory)
    assert have == set(ring_pages(memory))
    kept = int(r.output.split("kept ")[1].split(" B")[0])
    assert kept >= 96 * 1024, r.output  # the buffer's pages, not read again
    assert line <= 1.05 * payload, (line, payload)


def test_damaged_dump_is_topped_up_from_the_logger_and_reports_what_is_gone(tmp_path):
    with SimLogger(encoding="plain", flights=[40, 30], speed=25, start_time=START,
                   seed=32) as sim:
        first = fetch(sim, tmp_path)
        path = first.dump_path
        blob = bytearray(path.read_bytes())
        recs = read_dump(path).records
        hit = recs[3]  # a page of the first flight
        blob[hit.offset + 16 + 40] ^= 0x04
        path.write_bytes(bytes(blob))
        # the logger still has it: the next download fetches just that page again
        again = fetch(sim, tmp_path)
        assert again.fetched == 1 and again.dump_damage, again
        memory = sim.memory_path.read_bytes()
        check_against_memory(again, memory)
        ok = CliRunner().invoke(cli, ["verify", str(path)])
        assert ok.exit_code == 0 and "nothing lost" in ok.output, ok.output
        # now damage another page and erase the logger: that page is gone for good
        blob = bytearray(path.read_bytes())
        victim = read_dump(path).records[6]
        blob[victim.offset + 16 + 40] ^= 0x04
        path.write_bytes(bytes(blob))
        with Client.open(sim.port) as client:
            client.erase()
        r = CliRunner().invoke(cli, ["download", "--no-report",
                                     "--port", sim.port, "--out", str(tmp_path)])
    assert r.exit_code == Exit.DATA_LOST, r.output
    assert "LOST" in r.output and f"bytes {victim.offset}-" in r.output, r.output
    assert path.read_bytes()[:len(blob)] == bytes(blob)  # nothing cut or rewritten
    assert len(list(path.parent.glob("flight-*.h5"))) == 2  # both flights still written


class FakePort(threading.Thread):
    """The far end of a pty that is not a logger: silent, echoing, or sending garbage."""

    def __init__(self, mode):
        super().__init__(daemon=True)
        self.master, slave = os.openpty()
        self.path = os.ttyname(slave)
        os.close(slave)
        self.mode, self.stop = mode, threading.Event()
        os.set_blocking(self.master, False)

    def run(self):
        rng = random.Random(1)
        while not self.stop.is_set():
            try:
                data = os.read(self.master, 4096)
            except BlockingIOError:
                data = b""
            except OSError:
                data = b""  # no slave open at the moment
            try:
                if self.mode == "echo" and data:
                    os.write(self.master, data)
                elif self.mode == "garbage":
                    os.write(self.master, bytes(rng.randrange(256) for _ in range(96)))
            except OSError:
                pass
            self.stop.wait(0.01)  # pacing the fake device, not timing the test

    def __enter__(self):
        self.start()
        return self

    def __exit__(self, *exc):
        self.stop.set()
        self.join(5)
        os.close(self.master)


@pytest.mark.parametrize("mode", ["silent", "echo", "garbage"])
@pytest.mark.parametrize("command", ["download", "info"])
def test_a_port_with_no_logger_fails_fast_naming_it(tmp_path, mode, command):
    with FakePort(mode) as port:
        args = ["download", "--no-report", "--port", port.path, "--out", str(tmp_path)] \
            if command == "download" else ["info", port.path]
        t0 = time.monotonic()
        r = subprocess.run(LEDL + args, capture_output=True, text=True, timeout=60)
        took = time.monotonic() - t0
    assert r.returncode == 3, (r.stdout, r.stderr)
    assert "Traceback" not in r.stderr and port.path in r.stderr, r.stderr
    hint = {"silent": "nothing received", "echo": "echoes",
            "garbage": "none a ledl packet"}[mode]
    assert hint in r.stderr, r.stderr
    assert took < 20, took  # not the 60 s of --patience
    assert not list(tmp_path.glob("*/*.dump"))


def test_a_second_download_on_the_same_port_or_folder_is_refused(tmp_path):
    with SimLogger(encoding="plain", flights=[20], speed=10, start_time=START, seed=33) as sim:
        with Client.open(sim.port) as client:
            lid = client.identify().logger_id
            r = CliRunner().invoke(cli, ["download", "--no-report", "--port", sim.port, "--out",
                                         str(tmp_path)])
            assert r.exit_code == 7 and "in use" in r.output, r.output
        with FolderLock(tmp_path / str(lid)):
            r = CliRunner().invoke(cli, ["download", "--no-report", "--port", sim.port, "--out",
                                         str(tmp_path)])
            assert r.exit_code == 7 and "being written by process" in r.output, r.output
        # a lock left by a killed process does not block the next run
        holder = subprocess.Popen([sys.executable, "-c",
                                   "import sys, time; from ledl.store.lock import FolderLock;"
                                   f"l = FolderLock({str(tmp_path / str(lid))!r}).__enter__();"
                                   "print('locked', flush=True); time.sleep(600)"],
                                  stdout=subprocess.PIPE, text=True)
        assert holder.stdout.readline().strip() == "locked"
        holder.kill()
        holder.wait(10)
        r = CliRunner().invoke(cli, ["download", "--no-report",
                                     "--port", sim.port, "--out", str(tmp_path)])
        assert r.exit_code == 0, r.output


def test_the_configuration_area_is_read_again_only_when_it_changed(tmp_path):
    with SimLogger(encoding="plain", flights=[20], speed=25, start_time=START, seed=34) as sim:
        first = fetch(sim, tmp_path)
        assert first.config_read and not first.config_unchanged
        before = sim.line.to_host.bytes_out
        second = fetch(sim, tmp_path)  # nothing new: the slot headers match
        assert second.config_unchanged and second.complete and second.fetched == 0
        assert sim.line.to_host.bytes_out - before < 400  # not the 2 KiB area
        with Client.open(sim.port) as client:
            client.set_config({"notes": "towed glide, second sortie"})
        third = fetch(sim, tmp_path)  # a new generation: read whole again
        memory = sim.memory_path.read_bytes()
    assert third.config_read and not third.config_unchanged
    config = [r for r in read_dump(third.dump_path).records if r.address == 0][-1]
    assert config.data == memory[:2048]
    assert read_dump(third.dump_path).config()["notes"] == "towed glide, second sortie"
