"""The output-error engine on problems with known answers, and `ledl estimate`'s edges:
unidentifiable requests, manoeuvre tables, bad input."""
import json

import h5py
import numpy as np
import pytest
from click.testing import CliRunner

import flightgen as fg
from ledl.analysis.estimate import flight as fl
from ledl.analysis.estimate import lateral, model as m
from ledl.analysis.estimate import oe, problem as pb
from ledl.cli import cli

STIFF = {"atmosphere.sigma_uv": 0, "atmosphere.sigma_w": 0, "control_through_boom": "false"}


def _line_problem(y, t):
    """Fit y = a + b t: the engine knows nothing about aircraft."""
    def res(th):
        return [(y - (th[0] + th[1] * t))[:, None]]

    def sens(th):
        return [np.stack([-np.ones_like(t), -t], axis=-1)[:, None, :]]

    return oe.Problem(["a", "b"], np.array([0.0, 0.0]), np.array([1.0, 1.0]), res, sens,
                      ["y"])


def test_white_residuals_bounds_are_the_textbook_ones():
    rng = np.random.default_rng(1)
    t = np.linspace(0, 10, 400)
    y = 2.0 + 0.5 * t + rng.normal(0, 0.1, t.size)
    f = oe.fit(_line_problem(y, t), max_lag=20)
    X = np.column_stack([np.ones_like(t), t])
    expect = np.sqrt(np.diag(np.linalg.inv(X.T @ X)) * np.mean(f.residuals[0] ** 2))
    assert np.allclose(f.theta, np.linalg.lstsq(X, y, rcond=None)[0], atol=1e-8)
    assert np.allclose(f.cr, expect, rtol=1e-6)
    assert f.converged and f.unidentified == []
    ratios = []
    for _ in range(60):       # white residuals: the correction changes nothing on average
        f = oe.fit(_line_problem(2.0 + 0.5 * t + rng.normal(0, 0.1, t.size), t), max_lag=20)
        ratios.append(f.cr_corrected / f.cr)
    assert np.allclose(np.mean(ratios, axis=0), 1.0, atol=0.15)


def test_coloured_residuals_corrected_bounds_match_the_scatter():
    rng = np.random.default_rng(2)
    t = np.linspace(0, 10, 400)
    est, plain, corrected = [], [], []
    for _ in range(150):
        e = np.zeros(t.size)
        w = rng.normal(0, 0.1, t.size)
        for i in range(1, t.size):
            e[i] = 0.8 * e[i - 1] + w[i]                 # AR(1): coloured
        f = oe.fit(_line_problem(2.0 + 0.5 * t + e, t), max_lag=20)
        est.append(f.theta[1])
        plain.append(f.cr[1])
        corrected.append(f.cr_corrected[1])
    scatter = np.std(est)
    assert np.mean(plain) < 0.5 * scatter                # plain bounds: optimistic
    assert 0.7 < np.mean(corrected) / scatter < 1.3


def test_a_parameter_the_data_cannot_see_is_reported_not_identified():
    t = np.linspace(0, 1, 50)
    y = np.sin(t) + np.random.default_rng(3).normal(0, 0.01, t.size)

    def res(th):
        return [(y - th[0] * np.sin(t))[:, None]]

    def sens(th):
        return [np.stack([-np.sin(t), np.zeros_like(t)], axis=-1)[:, None, :]]

    f = oe.fit(oe.Problem(["k", "ghost"], np.zeros(2), np.ones(2), res, sens, ["y"]))
    assert f.unidentified == ["ghost"]
    assert abs(f.theta[0] - 1.0) < 3 * f.cr_corrected[0]
    assert not np.isfinite(f.cr[1])


def test_output_filter_applied_only_where_the_input_lacks_it():
    F = fl.Flight("x", np.arange(10) / 20, 20.0, {}, {},
                  {"rudder": 0.0296, "beta": 0.0296, "p": 0.05})
    assert pb._lag(F, "beta", "auto") == 0.0
    assert pb._lag(F, "p", "auto") == pytest.approx(0.0204)
    assert pb._lag(F, "beta", "on") == 0.0296 and pb._lag(F, "beta", "off") == 0.0
    # the appended lag is a first-order filter of the output
    ss = lateral.matrices("rigid", {n: v[0] for n, v in lateral.AERO.items()},
                          m.Aircraft(), m.condition(m.Aircraft()), ("r",))
    ev = np.sort(np.linalg.eigvals(m.with_output_filter(ss, [0.1]).A).real)
    assert np.any(np.isclose(ev, -10.0))


def test_the_boom_bending_reads_only_while_the_fin_force_changes():
    """The yaw gyro and side accelerometer ride the boom's side bending: at rest (the
    bending at its quasi-static value, settle_modes) they read the rigid body alone;
    the bending's rate reaches the gyro by boom_r_gain. The mode comes with the ailerons,
    not with the rudder alone (free_set)."""
    ac, th = m.Aircraft(), {n: v[0] for n, v in lateral.AERO.items()}
    th.update(vane_x=1.5, boom_r_gain=0.03, boom_ay_gain=0.13)
    cond, outs = m.condition(ac), ("beta", "r", "ay")
    flex = lateral.matrices("lag", th, ac, cond, outs)
    rigid = lateral.matrices("lag", {**th, "boom_r_gain": 0.0, "boom_ay_gain": 0.0}, ac,
                             cond, outs)
    n = rigid.A.shape[0]
    assert flex.A.shape[0] == n + 2
    x = np.random.default_rng(1).normal(size=n) * 0.02
    u = np.array([0.01, -0.05])
    xs = np.concatenate([x, [0.0, 0.0]])
    lateral.settle_modes("lag", th, False, flex.A, flex.B, xs, u)
    assert abs(flex.A[n + 1] @ xs + flex.B[n + 1] @ u) < 1e-12      # eta'' = 0
    assert np.allclose(flex.C @ xs + flex.D @ u, rigid.C @ x + rigid.D @ u)
    xs[n + 1] = 0.5                                                  # eta' (per s)
    gyro = (flex.C @ xs)[1] - (rigid.C @ x)[1]
    assert gyro == pytest.approx(m.R * 0.03 * 0.5)
    assert "boom_r_gain" in lateral.free_set("lag", ["aileron"])
    assert "boom_r_gain" in lateral.free_set("lag", ["aileron", "rudder"])
    assert "boom_r_gain" not in lateral.free_set("lag", ["rudder"])


@pytest.fixture(scope="module")
def stiff_flight(tmp_path_factory):
    frames, _ = fg.simulate(seed=0, overrides=STIFF)
    d = tmp_path_factory.mktemp("engine")
    return frames, d


def _invoke(*args):
    return CliRunner().invoke(cli, ["estimate", *map(str, args)])


def test_cy_p_from_a_rudder_doublet_is_reported_as_not_identified(stiff_flight, tmp_path):
    frames, _ = stiff_flight
    path = fg.write_flight(tmp_path / "flight-001.h5", frames)
    out = tmp_path / "e.json"
    r = _invoke(path, "--also", "Cy_p", "--json", out, "--no-save")
    assert r.exit_code == 0, r.output
    p = json.loads(out.read_text())["parameters"]
    assert p["Cy_p"]["identified"] is False and p["Cy_p"]["estimate"] is None
    assert p["Cy_p"]["cr_bound"] is None
    assert "Cy_p" in json.loads(out.read_text())["unidentified"]
    assert "not identified" in r.output
    assert not (tmp_path / "flight-001-estimate-lag.png").exists()     # --no-save


def test_manoeuvre_table_picks_the_rudder_doublet(stiff_flight, tmp_path):
    frames, _ = stiff_flight
    rows = [(0.5, 2.5, "elevator_doublet", "estimation"),     # input spans, as issue 13
            (5.0, 10.2, "rudder_doublet", "estimation"),
            (16.0, 24.0, "rudder_doublet", "refly")]
    path = fg.write_flight(tmp_path / "flight-001.h5", frames, manoeuvres=rows)
    out = tmp_path / "e.json"
    r = _invoke(path, "--json", out, "--no-save", "--model", "rigid")
    assert r.exit_code == 0, r.output
    data = json.loads(out.read_text())
    assert [mm["label"] for mm in data["manoeuvres"]] == ["M2 rudder doublet"]
    # 2 s of lead-in and 8 s of response, but not into the neighbours
    assert data["manoeuvres"][0]["start"] == pytest.approx(3.0)
    assert data["manoeuvres"][0]["end"] == pytest.approx(16.0)
    assert data["parameters"]["tau"]["estimate"] == 0.0
    r = _invoke(path, "--manoeuvre", "7", "--no-save")
    assert r.exit_code == 1 and "no manoeuvre 7" in r.output
    assert "Traceback" not in r.output


def test_bad_input_is_one_line_and_a_nonzero_exit(stiff_flight, tmp_path):
    frames, _ = stiff_flight
    junk = tmp_path / "junk.h5"
    junk.write_bytes(b"not hdf5")
    r = _invoke(junk)
    assert r.exit_code == 1 and "not an HDF5 file" in r.output
    # uncalibrated rudder
    path = fg.write_flight(tmp_path / "flight-002.h5", frames)
    with h5py.File(path, "a") as h5:
        del h5["rudder"]
        h5["rudder"] = frames[:, 9]
        h5["rudder"].attrs["units"] = "count"
    r = _invoke(path, "--no-save")
    assert r.exit_code == 1 and "calibrate first" in r.output
    # no rudder activity at all
    quiet = frames.copy()
    quiet[:, 9] = quiet[0, 9]
    path = fg.write_flight(tmp_path / "flight-003.h5", quiet)
    r = _invoke(path, "--no-save")
    assert r.exit_code == 1 and "no manoeuvre to fit" in r.output
    # a gap inside the window
    path = fg.write_flight(tmp_path / "flight-004.h5", frames)
    with h5py.File(path, "a") as h5:
        h5["gyro1"][100:110] = np.nan
    r = _invoke(path, "--window", "3:18", "--no-save")
    assert r.exit_code == 1 and "missing samples" in r.output
    r = _invoke(path, "--window", "18:3")
    assert r.exit_code == 2
    r = _invoke(path, "--prior", "Cn_zzz=1", "--no-save")
    assert r.exit_code == 1 and "unknown parameter" in r.output
    assert len([ln for ln in r.output.splitlines() if ln.strip()]) == 1
