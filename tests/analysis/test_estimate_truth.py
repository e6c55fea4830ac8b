"""`ledl estimate` against the flight model's truth (issue 14).

Unpowered rudder-doublet glides in calm air (the flight model's turbulence set to zero:
its default "calm dawn" puts ~1.5 deg rms of slow sideslip gusts on a +-5 deg doublet,
see docs/ESTIMATION.md for what that does), calibrated with the simulated sensors' own
calibration (flightgen.py), fitted through the same path `ledl estimate` takes.

The estimator's default aircraft is used, except in the CLI test, which gives the
installation as one would for a real aircraft, in an --aircraft file measured from the
simulator (flightgen.installation_toml). The sideslip vane's effective position is
estimated (vane_x): the simulator's vane, 1.5 m ahead of the CG, reads beta + x r / V;
the fit must find it there.
"""
import json

import h5py
import numpy as np
import pytest
from click.testing import CliRunner

import flightgen as fg
from ledl.analysis.estimate import run
from ledl.cli import cli

CALM = {"atmosphere.sigma_uv": 0, "atmosphere.sigma_w": 0}
STIFF = {**CALM, "control_through_boom": "false"}
SEEDS = range(10)
DERIVATIVES = ("Cy_beta", "Cy_dr", "Cl_beta", "Cl_r", "Cn_beta", "Cn_r", "Cn_dr", "Cl0",
               "Cn0")


@pytest.fixture(scope="module")
def sim_aircraft(tmp_path_factory):
    _, src = fg.simulate(seed=0, overrides=STIFF)
    path = tmp_path_factory.mktemp("aircraft") / "sim_aircraft.toml"
    return fg.installation_toml(src, path)[0]


@pytest.fixture(scope="module")
def stiff_fits(tmp_path_factory):
    """Ten seeds, stiff tail boom: (json dict, truth) per seed."""
    out = []
    d = tmp_path_factory.mktemp("stiff")
    for seed in SEEDS:
        frames, src = fg.simulate(seed=seed, overrides=STIFF)
        path = fg.write_flight(d / f"flight-{seed:03d}.h5", frames)
        done = run.run([path], run.Request(kind="lag"))
        out.append((done.data["lag"], fg.truth_parameters(src)))
    return out


def test_lag_model_recovers_the_stiff_boom_truth(stiff_fits):
    good = 0
    for data, truth in stiff_fits[:5]:
        p = data["parameters"]
        assert data["converged"]
        z = {n: (p[n]["estimate"] - truth[n]) / p[n]["cr_bound"] for n in DERIVATIVES}
        assert all(not p[n]["fixed"] for n in DERIVATIVES)
        good += all(abs(v) <= 3.0 for v in z.values())
        assert abs(p["tau"]["estimate"] - 0.14) <= 0.03, p["tau"]
        assert 0 < p["tau"]["cr_bound"] < 0.03
        # where the simulator's vane effectively reads (see the module docstring)
        assert abs(p["vane_x"]["estimate"] - 1.5) < 4 * p["vane_x"]["cr_bound"]
    assert good >= 4


def test_scatter_over_repeated_manoeuvres_matches_corrected_bounds(stiff_fits):
    for n in DERIVATIVES + ("tau",):
        est = np.array([d["parameters"][n]["estimate"] for d, _ in stiff_fits])
        bound = np.array([d["parameters"][n]["cr_bound"] for d, _ in stiff_fits])
        ratio = np.std(est, ddof=1) / np.sqrt(np.mean(bound ** 2))
        assert 0.5 <= ratio <= 2.0, (n, ratio)


def test_flexible_boom_rigid_model_misses_the_tail_side_force(tmp_path, sim_aircraft):
    frames, _ = fg.simulate(seed=3, overrides=CALM)
    path = fg.write_flight(tmp_path / "flight-001.h5", frames)
    out = tmp_path / "lag.json"
    result = CliRunner().invoke(cli, ["estimate", str(path), "--model", "lag", "--compare",
                                      "--aircraft", sim_aircraft, "--json", str(out)])
    assert result.exit_code == 0, result.output
    assert "rigid" in result.output and "tail_side" in result.output
    lag = json.loads(out.read_text())
    assert lag["model"] == "lag"
    # the HDF5 group next to the flight's data holds both models
    with h5py.File(path) as h5:
        rigid = json.loads(h5["estimate/rigid"].attrs["json"])
        stored_lag = json.loads(h5["estimate/lag"].attrs["json"])
        assert "rudder" in h5 and h5["rudder"].shape == (len(frames),)   # data kept
    assert stored_lag["parameters"]["tau"] == lag["parameters"]["tau"]
    assert rigid["cost"]["tail_side"] > 2.0 * lag["cost"]["tail_side"]
    assert rigid["residuals"]["tail_side"]["rms"] > 1.5 * lag["residuals"]["tail_side"]["rms"]
    tau = lag["parameters"]["tau"]
    assert tau["estimate"] > 0.14 and tau["cr_bound"] > 0       # the boom adds its lag
    assert (tmp_path / "flight-001-estimate-lag.png").stat().st_size > 10_000


def test_json_interface(stiff_fits):
    data, _ = stiff_fits[0]
    p = data["parameters"]
    for n in ("Cy0", "Cy_beta", "Cy_dr", "Cl0", "Cl_beta", "Cl_p", "Cl_r", "Cn0", "Cn_beta",
              "Cn_r", "Cn_dr", "tau", "bias_ay", "bias_tail_side"):
        assert {"estimate", "cr_bound", "fixed"} <= set(p[n]), n
    assert p["Cl_p"]["fixed"] and p["Cl_p"]["estimate"] == -0.79 and p["Cl_p"]["cr_bound"] is None
    assert not p["Cn_beta"]["fixed"]
    assert set(data["cost"]) == {"beta", "p", "r", "ay", "tail_side"}
    # the seed's units: a_y bias in g, near the simulator's -0.003343 g
    assert abs(p["bias_ay"]["estimate"] + 0.003343) < 5 * p["bias_ay"]["cr_bound"]


def test_aileron_doublets_in_still_air_with_the_boom_in_the_yaw_gyro(tmp_path):
    """Another aircraft's ailerons (Cl_da 0.0025, Cn_da -0.0018 per degree) in still air:
    output error; the yaw gyro and side accelerometer ride the boom's side bending,
    which the model carries (without it Cn_da came out 5 bounds off; the bench: Cl_da
    4/5, Cn_da 5/5 seeds within 3 bounds)."""
    frames, src = fg.simulate("aileron-doublets", seed=1, overrides={
        **STIFF, "lateral.Clda": 0.0025, "lateral.Cnda": -0.0018})
    path = fg.write_flight(tmp_path / "flight-001.h5", frames, axes=src.axes)
    data = run.run([path], run.Request(kind="lag")).data["lag"]
    assert data["method"] == "output-error"
    p, truth = data["parameters"], fg.truth_parameters(src)
    for name in ("Cl_da", "Cn_da"):
        assert abs(p[name]["estimate"] - truth[name]) <= 3 * p[name]["cr_bound"], p[name]
    assert p["boom_ay_gain"]["identified"] and p["boom_ay_gain"]["estimate"] > 0
