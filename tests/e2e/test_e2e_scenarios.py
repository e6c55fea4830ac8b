"""Flight-model scenarios through the whole chain: the truth the flight model gave the
simulated ADC, filtered as docs/FORMAT.md ("Sampling") says, must come out of `ledl
download` bit for bit; the pilot's event marks land at the manoeuvre starts."""
import json

import h5py
import numpy as np
from click.testing import CliRunner

from ledl.cli import cli
from ledlsim.server import SimLogger
from reference import reference_samples


def _download(tmp_path, scenario, seconds, seed=2):
    truth = tmp_path / "truth.h5"
    with SimLogger(flights=[seconds], speed=40, scenario=scenario, seed=seed,
                   start_time=1765600000, truth=truth) as sim:
        r = CliRunner().invoke(cli, ["download", "--no-report",
                                     "--port", sim.port, "--out", str(tmp_path)])
        assert r.exit_code == 0, r.output
    h5 = next(tmp_path.glob("*/flight-001.h5"))
    return h5, truth


def test_rudder_doublet_arrives_bit_for_bit(tmp_path):
    h5, truth = _download(tmp_path, "rudder-doublet", 30)
    with h5py.File(truth) as t:
        counts = t["counts"][: 30 * 200]
        order = json.loads(t.attrs["channel_order"])
    want = reference_samples(counts)
    with h5py.File(h5) as f:
        got = np.stack([f[name][:] for name in order], axis=1)
    assert got.shape == (600, 16)
    assert np.array_equal(got, want[:600])
    rudder = got[:, order.index("rudder")]
    assert rudder.max() - rudder.min() > 50  # the doublet is there, in counts


def test_day_scenario_marks_each_manoeuvre(tmp_path):
    h5, truth = _download(tmp_path, "day", 240)
    with h5py.File(truth) as t:
        starts = t["events/tick"][:]
    starts = [int(s) for s in starts if s < 240 * 200]
    with h5py.File(h5) as f:
        frames = list(f["mark_frame"][:])
        sources = set(f["mark_source"][:])
    assert len(frames) == len(starts) >= 3
    # each mark is stamped on the frame being sampled when the pilot pressed the button
    assert all(abs(fr - s / 10) <= 1 for fr, s in zip(frames, starts)), (frames, starts)
    assert sources == {1}  # the board's button
