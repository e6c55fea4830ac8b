"""`ledl frequency` on simulated sweeps against the flight model's noise-free response
(issue 23), through the command a user runs (JSON and Bode pages).

Two flights of the test card, in calm air (the default "calm dawn" turbulence puts
output noise no 60-s sweep averages away: docs/FREQUENCY.md has the figures with it):
two rudder sweeps in the lateral mount (seed 0) and two elevator sweeps in the
longitudinal mount (seed 1), each 0.1-3 Hz over 60 s, one exponential and one linear.
The truth is the model's H(f) control -> channel (freqtruth.py), in the file's units.
"""
import json

import h5py
import numpy as np
import pytest
from click.testing import CliRunner

import flightgen as fg
import freqtruth
from ledl.analysis.estimate.results import result_key, write_hdf5
from ledl.cli import cli

CALM = {"atmosphere.sigma_uv": 0, "atmosphere.sigma_w": 0}
FLIGHTS = {"rudder": ("rudder-sweeps", 0), "elevator": ("elevator-sweeps", 1)}
# the outputs an input moves strongly: reliable over the whole of 0.2-2 Hz
PRIMARY = {"yaw rate", "tail side bending", "pitch rate", "normal acceleration",
           "angle of attack", "tail-up bending"}
TOLERANCE_DB, TOLERANCE_DEG = 1.5, 10.0


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """control -> (JSON of `ledl frequency`, its text, the source, the flight path)."""
    out = {}
    for control, (scenario, seed) in FLIGHTS.items():
        d = tmp_path_factory.mktemp(control)
        frames, src = fg.simulate(scenario, seed=seed, overrides=CALM)
        path = fg.write_flight(d / "flight-001.h5", frames, axes=src.axes)
        r = CliRunner().invoke(cli, ["frequency", str(path), "--json", str(d / "f.json"),
                                     "--plot", str(d / "bode.png")])
        assert r.exit_code == 0, r.output
        out[control] = (json.loads((d / "f.json").read_text()), r.output, src, path)
    return out


def _errors(resp, src):
    f = np.array(resp["frequency_hz"], float)
    H = 10 ** (np.array(resp["magnitude_db"], float) / 20) * \
        np.exp(1j * np.radians(np.array(resp["phase_deg"], float)))
    truth = freqtruth.response(src, resp["input"], resp["channel"], f)
    db = np.abs(20 * np.log10(np.abs(H / truth)))
    deg = np.abs(np.degrees(np.angle(H / truth)))
    g2 = np.array(resp["coherence"], float)
    return f, db, deg, g2


@pytest.mark.parametrize("control", list(FLIGHTS))
def test_responses_match_the_noise_free_truth_where_coherent(runs, control):
    """Primary outputs: reliable (coherence >= 0.8) over 0.2-2 Hz and within 1.5 dB and
    10 deg of the truth there. The whole band but for isolated grid frequencies (at most
    2 of its 83, still >= 0.7: measured, 1.95 Hz of the yaw rate of the exponential
    sweep, which passes 2 Hz in a few seconds, and 0.31 Hz of one alpha). Every output:
    within them at 90 % of its reliable frequencies in 0.2-2 Hz, none beyond 3 dB or
    20 deg (the weak ones: roll rate fills its -30 dB dip at 0.6 Hz by up to 2.4 dB, the
    windows' resolution; sideslip and lateral acceleration above 1.2 Hz sit near 0.8
    where the random error is ~0.15 and a few points fall just outside)."""
    data, _, src, _ = runs[control]
    sweeps = [s for s in data["sweeps"] if s["input"] == control]
    assert len(sweeps) == 2 and all(s["verdict"] == "estimation" for s in sweeps)
    for resp in data["responses"]:
        f, db, deg, g2 = _errors(resp, src)
        band = (f >= 0.2) & (f <= 2.0)
        good = band & (g2 >= 0.8)
        within = (db <= TOLERANCE_DB) & (deg <= TOLERANCE_DEG)
        label = f"sweep {resp['sweep']} {resp['output']}"
        if resp["output"] in PRIMARY:
            assert band.sum() - good.sum() <= 2, (label, f[band & ~good], g2[band & ~good])
            assert np.all(g2[band] >= 0.7), label
            assert np.all(within[band]), (label, f[band & ~within], db[band & ~within],
                                          deg[band & ~within])
        if good.any():
            assert np.mean(within[good]) >= 0.90, label
            assert np.all(db[good] <= 3.0) and np.all(deg[good] <= 20.0), label


def test_each_sweep_shows_its_outputs_and_the_mount_decides_which(runs):
    rudder = {r["output"] for r in runs["rudder"][0]["responses"]}
    elevator = {r["output"] for r in runs["elevator"][0]["responses"]}
    assert rudder == {"yaw rate", "roll rate", "lateral acceleration", "sideslip",
                      "tail side bending"}
    assert elevator == {"pitch rate", "normal acceleration", "angle of attack",
                        "tail-up bending"}
    channels = {r["output"]: r["channel"] for r in runs["elevator"][0]["responses"]}
    assert channels["pitch rate"] == "gyro1"          # the longitudinal mount: gyro1 on y
    for d, *_ in runs.values():
        for r in d["responses"]:
            assert {"input", "output", "units", "frequency_hz", "magnitude_db", "phase_deg",
                    "coherence", "random_error"} <= set(r)
            assert len(r["frequency_hz"]) == len(r["coherence"]) == len(r["random_error"])


def test_fits_reach_the_cifer_cost_with_bounds(runs):
    for control, (data, text, _, _) in runs.items():
        fits = {(f["sweep"], f["output"]): f for f in data["fits"]}
        for resp in data["responses"]:
            if resp["output"] not in PRIMARY:
                continue
            fit = fits[(resp["sweep"], resp["output"])]
            assert fit["cost_J"] <= 100.0, (control, resp["output"], fit["cost_J"])
            assert 0.0 <= fit["delay_s"] <= 0.5
            assert all(p[0] < 0 for p in fit["poles"])
            assert len(fit["denominator"]) == fit["order"][0] + 1
            for name, p in fit["parameters"].items():
                assert p["cr_bound"] is None or p["cr_bound"] >= 0, name
        assert "fit J" in text


def test_rudder_authority_bandwidth_is_where_the_truth_falls_3_db(runs):
    data, text, src, _ = runs["rudder"]
    f = np.geomspace(0.2, 3.0, 400)
    mag = 20 * np.log10(np.abs(freqtruth.response(src, "rudder", "tail_side", f)))
    ref = np.median(mag[(f >= 0.2) & (f <= 0.4)])
    above = (f > 0.4) & (mag <= ref - 3.0)
    truth = f[np.argmax(above)]
    assert len(data["bandwidth"]) == 2
    for bw in data["bandwidth"]:
        assert bw["output"] == "tail side bending" and not bw["limited_by_data"]
        assert bw["frequency_hz"] == pytest.approx(truth, rel=0.08)
    assert "authority bandwidth" in text
    assert runs["elevator"][0]["bandwidth"] == []


# per control: the rigid-body mode its sweep shows, the estimator's axis, the flight
# model's truth in the estimator's names, and a derivative that, doubled, moves the mode
# where the sweep's fit sees it (the overdamped short period's fit has one pole, the
# slower root, which Cm_q hardly moves; Cm_alpha does)
MODE_CHECKS = {
    "rudder": ("dutch_roll", "lateral", fg.truth_parameters, "Cn_r"),
    "elevator": ("short_period", "longitudinal", fg.longitudinal_truth, "Cm_alpha"),
}


@pytest.mark.parametrize("control", sorted(MODE_CHECKS))
def test_rigid_mode_from_the_sweeps_against_a_saved_estimate(runs, tmp_path, control):
    """A flight file with `ledl estimate`'s group holding the simulator's own parameters
    (bounds 10 % of their typical size): the sweep's Dutch roll (rudder) or short period
    (elevator) agrees with it; with a derivative doubled it does not, and the command
    says so."""
    from ledl.analysis.estimate import AXES

    mode, axis_name, truth_of, spoil = MODE_CHECKS[control]
    axis = AXES[axis_name]
    _, _, src, path = runs[control]
    truth = truth_of(src)

    def group(scale):
        params = {n: {"estimate": truth.get(n, axis.AERO[n][0] or 0.0), "fixed": False,
                      "cr_bound": 0.1 * axis.AERO[n][1], "identified": True}
                  for n in axis.AERO if not n.endswith("vane_x")}
        params[spoil]["estimate"] *= scale
        return {"axis": axis_name, "model": "lag", "parameters": params,
                "converged": True,
                "manoeuvres": [{"speed": src.P.airframe.speed, "alpha0_deg": 2.0}]}

    for scale, agree in ((1.0, True), (2.0, False)):
        copy = tmp_path / f"flight-{scale}.h5"
        copy.write_bytes(path.read_bytes())
        write_hdf5(copy, {result_key(axis_name, "lag"): group(scale)})
        out = tmp_path / f"f-{scale}.json"
        r = CliRunner().invoke(cli, ["frequency", str(copy), "--manoeuvre", "1",
                                     "--json", str(out)])
        assert r.exit_code == 0, r.output
        rows = json.loads(out.read_text())["rigid_modes"]
        mine = [row for row in rows if row["mode"] == mode]
        assert len(mine) == 1 and mine[0]["comparisons"], rows
        assert mine[0]["comparisons"][0]["agree"] is agree, mine
        assert ("agree within bounds" if agree else "DO NOT agree") in r.output


def test_bad_requests_are_one_line_and_a_status(runs, tmp_path):
    _, _, _, path = runs["rudder"]
    r = CliRunner().invoke(cli, ["frequency", str(path), "--manoeuvre", "9"])
    assert r.exit_code == 1 and "no manoeuvre 9" in r.output
    r = CliRunner().invoke(cli, ["frequency", str(path), "--json", str(path)])
    assert r.exit_code == 2 and "never replace inputs" in r.output
    bad = tmp_path / "not.h5"
    bad.write_text("hello")
    r = CliRunner().invoke(cli, ["frequency", str(bad)])
    assert r.exit_code == 1 and "not an HDF5 file" in r.output
    assert "Traceback" not in r.output
    with h5py.File(path, "r") as h5:
        assert "estimate" not in h5                  # the command wrote nothing into it
