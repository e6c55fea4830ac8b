"""End to end: the real firmware on the MicroPython unix port behind a paced 9600-baud pty
line (ledlsim), and the `ledl` command as a user runs it.

The line runs in simulated time (SPEED times real time) so that the tests are quick;
every figure the line reports is in simulated time.
"""
import random
import shutil
import signal
import subprocess
import time

import h5py
import numpy as np
import pytest
import xarray as xr
from click.testing import CliRunner

from ledl.cli import cli
from ledl.link.client import Client
from ledl.store.dump import read_dump
from ledl.store.pages import check_page
from ledlsim.server import SimLogger
from faulthelpers import ring_pages

SPEED = 25
START = 1765600000.0


def _ledl(*args):
    result = CliRunner().invoke(cli, [str(a) for a in args])
    return result


def _wait_frames(port, frames, timeout=30.0):
    """Poll STATUS until the current flight has `frames` committed (bounded wait)."""
    with Client.open(port) as client:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            status = client.status()
            if status.recording and status.frames >= frames:
                return status
        raise AssertionError(f"logger did not reach {frames} frames in {timeout} s")


def _memory(sim):
    return sim.memory_path.read_bytes()


def test_download_reproduces_the_logger_memory_bit_for_bit(tmp_path):
    with SimLogger(flights=[40, 12], speed=SPEED, start_time=START, seed=4) as sim:
        r = _ledl("download", "--no-report", "--port", sim.port, "--out", tmp_path)
        assert r.exit_code == 0, r.output
        memory = _memory(sim)
        stats = sim.line.stats()
    out = next(tmp_path.iterdir())
    dump = read_dump(out / f"{out.name}.dump" if (out / f"{out.name}.dump").exists()
                     else next(out.glob("*.dump")))
    pages = dump.best_pages()
    assert len(pages) == len(ring_pages(memory)) >= 4  # every page the logger holds
    assert {info.flight for info, _ in pages} == {1, 2}
    for info, rec in pages:
        assert info.valid
        assert rec.data == memory[rec.address:rec.address + 2048]
    config = [r for r in dump.records if r.address == 0]
    assert config and config[-1].data == memory[:2048]
    # nothing was read twice on a clean line
    assert "0 re-read" in r.output and "0 damaged" in r.output
    assert stats is not None


def test_outputs_open_in_xarray_and_the_hex_reads_back_with_objcopy(tmp_path):
    with SimLogger(flights=[20], speed=SPEED, start_time=START, seed=5) as sim:
        r = _ledl("download", "--no-report", "--port", sim.port, "--out", tmp_path)
        assert r.exit_code == 0, r.output
        memory = _memory(sim)
    out = next(tmp_path.iterdir())
    h5 = out / "flight-001.h5"
    ds = xr.open_dataset(h5, engine="h5netcdf")
    try:
        assert list(ds.coords) == ["time"] or "time" in ds.coords
        names = [v for v in ds.data_vars if ds[v].dims == ("time",)]
        assert names[:4] == ["rwing", "lwing", "tail_up", "tail_side"] and len(names) == 16
        assert ds.sizes["time"] == 400
        t = ds["time"].values
        assert str(t[0]).startswith("2025-12-13T04:26:40")
    finally:
        ds.close()
    with h5py.File(h5) as f:
        assert f["rwing"].attrs["units"] in (b"count", "count")
        assert abs(float(f["rwing"].attrs["filter_delay_s"]) - 0.0296) < 1e-3
        ch0 = f["rwing"][:]
    # the samples are those in the logger's pages (decoded by the host's page checker)
    from ledl.store.decode import decode_pages
    infos = [check_page(raw) for raw in ring_pages(memory).values()]
    (flight,), _damaged = decode_pages(infos)
    assert np.array_equal(ch0, flight.samples[:, 0])
    objcopy = shutil.which("objcopy")
    if objcopy is None:
        pytest.skip("objcopy not installed")
    hexfile = next(out.glob("*.hex"))
    binary = tmp_path / "image.bin"
    subprocess.run([objcopy, "-I", "ihex", "-O", "binary", str(hexfile), str(binary)],
                   check=True)
    image = binary.read_bytes()  # starts at the lowest address, 0: the config area
    assert image == memory[:len(image)]
    assert len(image) == 2048 * (1 + len(ring_pages(memory)))


def test_second_download_fetches_only_what_is_new(tmp_path):
    with SimLogger(flights=[9], speed=SPEED, start_time=START) as sim:
        r1 = _ledl("download", "--no-report", "--port", sim.port, "--out", tmp_path)
        assert r1.exit_code == 0, r1.output
        assert _ledl("start", "--port", sim.port).exit_code == 0
        _wait_frames(sim.port, 160)  # 8 s of flight 2 committed
        assert _ledl("mark", "--port", sim.port).exit_code == 0
        assert _ledl("stop", "--port", sim.port).exit_code == 0
        r2 = _ledl("download", "--no-report", "--port", sim.port, "--out", tmp_path)
        assert r2.exit_code == 0, r2.output
        memory = _memory(sim)
    assert "already in the dump" in r2.output
    # derived outputs follow the dump: flight 1 is unchanged, the image has grown
    assert "flight-001.h5 up to date" in r2.output, r2.output
    assert "flight-002.h5 written" in r2.output and ".hex updated" in r2.output, r2.output
    out = next(tmp_path.iterdir())
    dump = read_dump(next(out.glob("*.dump")))
    flights = {info.flight for info, _ in dump.best_pages()}
    assert flights == {1, 2}
    for info, rec in dump.best_pages():
        assert rec.data == memory[rec.address:rec.address + 2048]
    with h5py.File(out / "flight-002.h5") as f:
        assert len(f["mark_frame"][:] if "mark_frame" in f else f["marks"][:]) >= 1


def test_info_on_a_dump_and_on_the_port(tmp_path):
    with SimLogger(flights=[6, 3], speed=SPEED, start_time=START) as sim:
        live = _ledl("info", sim.port)
        assert live.exit_code == 0, live.output
        r = _ledl("download", "--no-report", "--port", sim.port, "--out", tmp_path)
        assert r.exit_code == 0
    offline = _ledl("info", str(next(next(tmp_path.iterdir()).glob("*.dump"))))
    assert offline.exit_code == 0, offline.output
    for text in (live.output, offline.output):
        assert "120" in text and "60" in text  # frames of the two flights


def test_a_firmware_killed_mid_flight_keeps_what_it_committed(tmp_path):
    """SIGKILL at random instants while a long flight is being recorded: after the
    restart every committed frame reads back and the flight is a clean prefix."""
    rng = random.Random(11)
    memory = tmp_path / "memory.bin"
    for trial in range(3):
        if memory.exists():
            memory.unlink()
        sim = SimLogger(flights=[], speed=5.0, memory=memory, seed=trial).start()
        try:
            assert _ledl("start", "--port", sim.port).exit_code == 0
            # let it record a random while, then pull the power (commits every 10 frames:
            # the kill lands at a random point of the commit cycle)
            _wait_frames(sim.port, rng.randint(20, 120))
            sim.logger.proc.send_signal(signal.SIGKILL)
            sim.logger.proc.wait(timeout=10)
        finally:
            try:
                sim.stop()
            except Exception:
                pass
        with SimLogger(flights=[], speed=SPEED, memory=memory) as sim2:
            r = _ledl("download", "--no-report",
                      "--port", sim2.port, "--out", tmp_path / f"t{trial}")
            assert r.exit_code == 0, r.output
            assert "0 damaged" in r.output, r.output
        out = next((tmp_path / f"t{trial}").iterdir())
        dump = read_dump(next(out.glob("*.dump")))
        data = [info for info, _ in dump.best_pages() if info.kind == 2]
        frames = sorted((i.first_frame, i.n_frames) for i in data)
        assert frames and frames[0][0] == 0
        for (a, n), (b, _m) in zip(frames, frames[1:]):
            assert a + n == b  # consecutive: nothing missing before the cut
