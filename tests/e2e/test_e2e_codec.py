"""The compressed encodings end to end: the real firmware on the MicroPython unix port
records in encoding 3 (the default) or 2 (set with SET_CONFIG at boot between two runs
of the simulator),
`ledl download` fetches and converts, and every sample comes out as the flight model's
truth filtered per docs/FORMAT.md, bit for bit, from a memory holding a plain flight and
a compressed one. (Plain and compressed pages inside one flight, which only 16-bit
data beyond the ADC's 12 bits cause, are in tests/host/test_host_codec.py and the golden
vectors.)
"""
import json

import h5py
import numpy as np
import pytest
from click.testing import CliRunner

from ledl.cli import cli
from ledl.link.client import Client
from ledl.store.dump import read_dump
from ledlsim.server import SimLogger
from reference import reference_samples

SPEED = 25
START = 1765600000


@pytest.mark.parametrize("encoding, number, max_pages", [("arice", 3, 7), ("rice", 2, 8)])
def test_plain_and_compressed_flights_download_bit_for_bit(tmp_path, encoding, number,
                                                           max_pages):
    """Flight 1 plain, flight 2 compressed (configured in between), one download."""
    memory = tmp_path / "memory.bin"
    with SimLogger(flights=[12], speed=SPEED, seed=1, start_time=START, memory=memory,
                   logger_id=0x4C450006, encoding="plain"):
        pass
    truth = tmp_path / "truth.h5"
    seconds = 60
    with SimLogger(flights=[seconds], speed=SPEED, scenario="rudder-doublet", seed=3,
                   start_time=START, memory=memory, truth=truth, encoding=encoding) as sim:
        with Client.open(sim.port) as client:
            assert client.get_config()["encoding"] == encoding
        r = CliRunner().invoke(cli, ["download", "--no-report", "--port", sim.port, "--out",
                                     str(tmp_path / "out")])
        assert r.exit_code == 0, r.output
        image = sim.memory_path.read_bytes()
    out = next((tmp_path / "out").iterdir())
    dump = read_dump(next(out.glob("*.dump")))
    pages = [info for info, _rec in dump.best_pages()]
    for info, rec in dump.best_pages():
        assert info.valid and rec.data == image[rec.address:rec.address + 2048]
    encodings = {(p.flight, p.encoding) for p in pages if p.kind == 2}
    assert encodings == {(1, 1), (2, number)}, encodings
    # 60 s of flight 2 in at most max_pages data pages, where plain pages need 20
    assert sum(1 for p in pages if p.flight == 2 and p.kind == 2) <= max_pages
    with h5py.File(truth) as t:
        counts = t["counts"][: seconds * 200]
        order = json.loads(t.attrs["channel_order"])
    want = reference_samples(counts)
    with h5py.File(out / "flight-002.h5") as f:
        got = np.stack([f[name][:] for name in order], axis=1)
    assert got.shape == (seconds * 20, 16)
    assert np.array_equal(got, want[: seconds * 20])
    with h5py.File(out / "flight-001.h5") as f:
        assert len(f["rwing"][:]) == 12 * 20
