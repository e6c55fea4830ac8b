"""End to end on a faulty line: the real firmware behind the simulator's line with bit
errors, bursts, lost and spurious bytes, silences, a pulled cable, an unplugged USB
adapter and a power cycle. Every download ends with exactly the logger's bytes, or says
precisely which pages it does not have."""
import random

import pytest
from click.testing import CliRunner

from ledl.link import adapt
from faulthelpers import (SPEED, START, When, bytes_to_host, check_against_memory, fetch,
                          pages_as_on_logger,
                          ring_pages, sim_time)
from ledl.cli import cli
from ledlsim.line import BitErrors, Bursts, DropBytes, InsertBytes, Silence
from ledlsim.server import SimLogger

FLIGHTS = [36, 9]  # 13 + 4 pages, ~37 s of line at 9600 baud


def _faults(kind, seed):
    return {
        "ber": lambda: ([BitErrors(2e-4, seed)], [BitErrors(2e-4, seed + 1)]),
        "burst": lambda: ([Bursts(3e-5, 16, seed)], [Bursts(3e-5, 16, seed + 1)]),
        "drop": lambda: ([DropBytes(1e-4, seed)], [DropBytes(1e-4, seed + 1)]),
        "insert": lambda: ([InsertBytes(1e-4, seed)], [InsertBytes(1e-4, seed + 1)]),
        "silence": lambda: ([Silence([(3.0, 1.5), (11.0, 0.4), (20.0, 4.0)])], []),
        "mixed": lambda: ([BitErrors(1e-4, seed), Bursts(1e-5, 12, seed + 2),
                           DropBytes(3e-5, seed + 3), InsertBytes(3e-5, seed + 4),
                           Silence([(8.0, 2.0)])],
                          [BitErrors(1e-4, seed + 1), DropBytes(3e-5, seed + 5)]),
    }[kind]()


@pytest.mark.parametrize("kind", ["ber", "burst", "drop", "insert", "silence", "mixed"])
def test_each_fault_ends_in_a_bit_exact_dump(tmp_path, kind):
    to_host, to_logger = _faults(kind, seed=7)
    with SimLogger(encoding="plain", flights=FLIGHTS, speed=SPEED, start_time=START, seed=2,
                   faults_to_host=to_host, faults_to_logger=to_logger) as sim:
        report = fetch(sim, tmp_path)
        memory = sim.memory_path.read_bytes()
    have = check_against_memory(report, memory)
    assert report.complete and not report.unread and not report.bad, report
    assert len(have) == len(ring_pages(memory)) == 17
    assert report.fetched == 17 and report.config_read


def test_a_high_error_rate_makes_the_packets_smaller_a_clean_line_keeps_pages(tmp_path):
    with SimLogger(encoding="plain", flights=[36], speed=SPEED, seed=3,
                   faults_to_host=[BitErrors(5e-4, 11)]) as sim:
        noisy = fetch(sim, tmp_path / "noisy")
        memory = sim.memory_path.read_bytes()
        sim.line.to_host.faults[:] = [sim.line.to_host.silence]  # the line gets clean
        clean = fetch(sim, tmp_path / "clean")
    check_against_memory(noisy, memory)
    check_against_memory(clean, memory)
    # both start small (the first packets measure the line); the noisy one goes down,
    # the clean one climbs to whole pages
    assert noisy.chunks[0] == adapt.START and min(noisy.chunks) <= 128, noisy.chunks
    assert noisy.repaired_packets > 0 and noisy.lost_packets > 0
    assert clean.chunks[0] == adapt.START and clean.chunks[-1] == 2048, clean.chunks
    assert clean.lost_packets == 0 and clean.reread == 0


@pytest.mark.parametrize("trial", range(3))
def test_a_cable_pulled_at_a_random_point_costs_at_most_one_page(tmp_path, trial):
    rng = random.Random(100 + trial)
    at = rng.randrange(2000, 30000)  # bytes into the download
    out_s = rng.uniform(0.5, 6.0)  # simulated seconds out
    with SimLogger(encoding="plain", flights=FLIGHTS, speed=SPEED, seed=trial) as sim:
        t = {}
        pull = When(lambda: bytes_to_host(sim) >= at,
                    lambda: (sim.disconnect(), t.setdefault("out", sim_time(sim))),
                    then=sim.reconnect,
                    condition_after=lambda: sim_time(sim) >= t["out"] + out_s)
        pull.start()
        report = fetch(sim, tmp_path)
        pull.join_checked()
        memory = sim.memory_path.read_bytes()
    check_against_memory(report, memory)
    assert report.complete and report.fetched == 17
    assert report.duplicate_bytes <= 2048, report.duplicate_bytes


# Bytes received twice after an unplug: the page the cut fell in, and the page the
# logger's old stream had reached when the host's new request replaced it. The stream
# runs on in simulated time while the host, in real time, polls for the port (0.2 s) and
# reopens it, so whether that second page is partial depends on the machine's load
# (seen under a CPU hog: 4096). Typically one page: bench_faults.py measures that
# figure; the test holds the bound that load cannot break.
TWICE_AT_MOST = 2 * 2048


@pytest.mark.parametrize("trial", range(2))
def test_an_unplugged_usb_adapter_is_found_again_by_its_name(tmp_path, trial):
    rng = random.Random(200 + trial)
    at = rng.randrange(3000, 25000)
    link = tmp_path / "ttyLEDL"
    with SimLogger(encoding="plain", flights=FLIGHTS, speed=SPEED, seed=trial, link=link) as sim:
        t = {}
        unplug = When(lambda: bytes_to_host(sim) >= at,
                      lambda: (sim.unplug(), t.setdefault("out", sim_time(sim))),
                      then=sim.replug,
                      condition_after=lambda: sim_time(sim) >= t["out"] + 3.0)
        unplug.start()
        report = fetch(sim, tmp_path, port=str(link))
        unplug.join_checked()
        memory = sim.memory_path.read_bytes()
    check_against_memory(report, memory)
    assert report.complete and report.reconnects >= 1
    assert report.duplicate_bytes <= TWICE_AT_MOST, report.duplicate_bytes


def test_a_power_cycle_mid_download(tmp_path):
    with SimLogger(encoding="plain", flights=FLIGHTS, speed=SPEED, seed=5) as sim:
        cycle = When(lambda: bytes_to_host(sim) >= 12000, sim.power_cycle)
        cycle.start()
        report = fetch(sim, tmp_path)
        cycle.join_checked()
        assert sim.logger.boots == 2
        memory = sim.memory_path.read_bytes()
    check_against_memory(report, memory)
    assert report.complete and report.fetched == 17


def test_a_line_that_stays_dead_names_exactly_what_is_missing(tmp_path):
    with SimLogger(encoding="plain", flights=FLIGHTS, speed=SPEED, seed=6) as sim:
        cut = When(lambda: bytes_to_host(sim) >= 15000, sim.disconnect)
        cut.start()
        r = CliRunner().invoke(cli, ["download", "--no-report",
                                     "--port", sim.port, "--out", str(tmp_path),
                                     "--patience", "1", "--no-convert"])
        cut.join_checked()
        memory = sim.memory_path.read_bytes()
    assert r.exit_code == 3, r.output
    assert "not read: seq" in r.output and "run download again" in r.output
    from ledl.store.dump import read_dump

    dump = read_dump(next(tmp_path.glob("*/*.dump")))
    have = pages_as_on_logger(dump, memory)
    missing = sorted(set(ring_pages(memory)) - have)
    assert 0 < len(have) < 17 and missing
    from ledl.transfer.download import seq_ranges

    assert f"not read: seq {seq_ranges(missing)} " in r.output, r.output


def test_sim_command_line_faults_reach_the_line():
    from ledlsim.server import build_parser, faults_from_args

    args = build_parser().parse_args(["--ber-to-host", "1e-5", "--drop", "1e-6", "--burst",
                                      "1e-6", "--burst-length", "4", "--silence", "2:300",
                                      "--unplug", "5:1500", "--power-cycle", "9",
                                      "--usr2", "usb"])
    kinds = [type(f).__name__ for f in faults_from_args(args, "to_host")]
    assert kinds == ["BitErrors", "DropBytes", "Bursts", "Silence"]
    kinds = [type(f).__name__ for f in faults_from_args(args, "to_logger")]
    assert kinds == ["DropBytes", "Bursts", "Silence"]
    from ledlsim.server import _schedule

    assert _schedule(args) == [(5.0, "unplug"), (6.5, "replug"), (9.0, "power_cycle")]
