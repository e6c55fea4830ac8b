"""`ledl erase`: frees the logger's memory only when every page it would free is verified
in the dump for that logger (else it names them, exit 5); --force overrides; the erase
goes through the firmware's guarded ERASE_TOKEN / ERASE."""
from click.testing import CliRunner

from faulthelpers import SPEED, START, fetch, wait_until
from ledl.cli import cli
from ledl.link.client import Client
from ledl.store.dump import DumpWriter, read_dump
from ledl.formats import page_address
from ledlsim.server import SimLogger


def _ledl(*args):
    return CliRunner().invoke(cli, [str(a) for a in args])


def _pages_used(sim):
    with Client.open(sim.port) as client:
        return client.status().pages_used


def test_erase_refuses_without_a_dump_and_after_more_recording(tmp_path):
    with SimLogger(encoding="plain", flights=[9, 6], speed=SPEED, start_time=START, seed=1) as sim:
        r = _ledl("erase", "--port", sim.port, "--out", tmp_path)
        assert r.exit_code == 5 and "not erased: 7 of 7 pages" in r.output, r.output
        assert "no dump at" in r.output and "seq 0-6" in r.output
        fetch(sim, tmp_path)
        with Client.open(sim.port) as client:  # a third flight after the download
            client.start()
            wait_until(lambda: client.status().frames >= 70, what="70 frames")
            client.stop()
        used = _pages_used(sim)  # 10, or 11 if the machine was slow to stop at 70 frames
        r = _ledl("erase", "--port", sim.port, "--out", tmp_path)
        assert r.exit_code == 5 and f"seq 7-{used - 1}" in r.output, r.output
        assert _pages_used(sim) == used  # nothing erased
        fetch(sim, tmp_path)
        r = _ledl("erase", "--port", sim.port, "--out", tmp_path)
        assert r.exit_code == 0 and f"{used} pages erased" in r.output, r.output
        assert _pages_used(sim) == 0


def test_a_damaged_dump_page_blocks_the_erase_and_force_overrides(tmp_path):
    with SimLogger(encoding="plain", flights=[9], speed=SPEED, seed=2) as sim:
        report = fetch(sim, tmp_path)
        # the PC lost its copy of seq 3 (a dump rebuilt without it)
        dump = read_dump(report.dump_path)
        report.dump_path.unlink()
        with DumpWriter(report.dump_path, dump.logger_id) as w:
            for rec in dump.records:
                if rec.address != page_address(3):
                    w.append(rec.address, rec.data, rec.status)
        r = _ledl("erase", "--port", sim.port, "--out", tmp_path)
        assert r.exit_code == 5 and "seq 3" in r.output, r.output
        r = _ledl("erase", "--port", sim.port, "--out", tmp_path, "--through", 2)
        assert r.exit_code == 0 and "3 pages erased" in r.output, r.output
        r = _ledl("erase", "--port", sim.port, "--out", tmp_path)
        assert r.exit_code == 5
        r = _ledl("erase", "--port", sim.port, "--out", tmp_path, "--force")
        assert r.exit_code == 0 and "1 pages erased (1 not verified, --force)" in r.output
        assert _pages_used(sim) == 0


def test_erase_while_recording_keeps_the_current_flight(tmp_path):
    with SimLogger(encoding="plain", flights=[6], speed=SPEED, seed=3) as sim:
        with Client.open(sim.port) as client:
            client.start()
            wait_until(lambda: client.status().frames >= 10, what="10 frames")
        fetch(sim, tmp_path)
        r = _ledl("erase", "--port", sim.port, "--out", tmp_path)
        assert r.exit_code == 0 and "3 pages erased" in r.output, r.output
        with Client.open(sim.port) as client:
            flights = client.list_flights()
            assert len(flights) == 1 and flights[0].flags.recording
            client.stop()
