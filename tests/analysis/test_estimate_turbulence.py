"""`ledl estimate` in the flight model's default air (calm dawn: Dryden turbulence,
sigma_w 0.1 m/s), on every manoeuvre of the card: rudder, elevator and aileron doublets,
stiff tail boom, calibrated with the simulated sensors' calibration (flightgen.py).

The method is chosen from the residuals: filter error here, output error in still air
(test_estimate_truth.py). Truth comes from the flight model's Params, mapped to the
estimator's names here (flightgen.truth_parameters, longitudinal_truth); the estimator
never sees it. The many-seed statistics (10 seeds, 3x turbulence) are in
bench/bench_estimate.py; these are the cheap versions.
"""
import numpy as np
import pytest

import flightgen as fg
from ledl.analysis.estimate import run

STIFF = {"control_through_boom": "false"}
RUDDER = ("Cy_beta", "Cy_dr", "Cl_beta", "Cl_r", "Cn_beta", "Cn_r", "Cn_dr", "Cn0")
SHORT_PERIOD = ("CL_alpha", "Cm_alpha", "Cm_q", "Cm_de")
AILERON = ("Cl_da", "Cn_da")


def _fly(tmp_path, scenario, seed, overrides):
    frames, src = fg.simulate(scenario, seed=seed, overrides={**STIFF, **overrides})
    return fg.write_flight(tmp_path / f"flight-{seed:03d}.h5", frames, axes=src.axes), src


def _fit(tmp_path, scenario, seed, overrides, name, **kw):
    path, src = _fly(tmp_path, scenario, seed, overrides)
    return run.run([path], run.Request(kind="lag", **kw)).data[name], src


def _z(p, truth, names):
    return {n: (p[n]["estimate"] - truth[n]) / p[n]["cr_bound"] for n in names}


@pytest.fixture(scope="module")
def calm_rudder(tmp_path_factory):
    """Three seeds of a single rudder doublet in the default air; seed 2 flies another
    aircraft (Cn_beta doubled, Cl_beta -0.0025, tau 0.2 s) to show nothing is tuned to
    the defaults."""
    out = []
    for seed, params in ((0, {}), (1, {}), (2, {"lateral.Cnbeta": 0.0004,
                                                 "lateral.Clbeta": -0.0025,
                                                 "lateral.tau_rudder": 0.2})):
        path, src = _fly(tmp_path_factory.mktemp(f"calm{seed}"), "rudder-doublet", seed,
                         params)
        data = run.run([path], run.Request(kind="lag")).data["lag"]
        out.append((data, fg.truth_parameters(src), path))
    return out


def test_turbulence_is_seen_and_filter_error_used(calm_rudder):
    for data, _, _ in calm_rudder:
        assert data["method"] == "filter-error", data["method_why"]
        assert "turbulence" in data["method_why"]
        assert data["converged"]
        # the side gust's intensity, within a factor 3 of 3 sigma_v^2 / (L_v V)
        q = data["process_noise"]["beta"]
        assert 2e-4 < q < 2e-3, q


def test_single_doublets_in_calm_dawn_air_are_within_their_bounds(calm_rudder):
    good = 0
    for data, truth, _ in calm_rudder:
        p = data["parameters"]
        z = _z(p, truth, [n for n in RUDDER if p[n]["cr_bound"]])
        assert "Cl_beta" in z and "Cn_dr" in z            # estimated, not held
        good += all(abs(v) <= 3 for v in z.values())
        assert abs(p["tau"]["estimate"] - truth["tau"]) <= 0.03, p["tau"]
    assert good >= 2, [_z(d["parameters"], t, RUDDER) for d, t, _ in calm_rudder]


def test_three_times_the_turbulence_gives_wider_bounds_that_cover_the_truth(tmp_path):
    """One seed of the bench's five (bench/bench_estimate.py: every derivative covered on
    3 of 5 seeds, each derivative on at least 4 of 5)."""
    data, src = _fit(tmp_path, "rudder-doublet", 0, {"atmosphere.sigma_uv": 0.6,
                                                     "atmosphere.sigma_w": 0.3}, "lag")
    p = data["parameters"]
    truth = fg.truth_parameters(src)
    z = _z(p, truth, [n for n in RUDDER if p[n]["cr_bound"]])
    assert len(z) >= 6 and all(abs(v) <= 3 for v in z.values()), z
    assert data["method"] == "filter-error"
    assert p["Cn_beta"]["cr_bound"] > 1.2 * 1.67e-05      # calm air's mean bound


def test_elevator_doublets_give_the_short_period(tmp_path):
    """Three elevator doublets (0.83 Hz, +-6 deg) in the longitudinal mount; the axis is
    chosen from the manoeuvres."""
    data, src = _fit(tmp_path, "elevator-doublets", 0, {"longitudinal.Cmalpha": -1.0},
                     "longitudinal-lag")
    assert data["axis"] == "longitudinal"
    p = data["parameters"]
    truth = fg.longitudinal_truth(src)
    z = _z(p, truth, SHORT_PERIOD)
    assert all(abs(v) <= 3 for v in z.values()), z
    assert abs(p["tau_e"]["estimate"] - truth["tau_e"]) <= 0.03, p["tau_e"]
    assert "Cm_alphadot" in p["Cm_q"]["units"]
    assert set(data["outputs"]) == {"alpha", "q", "nz", "airspeed"}


def test_aileron_doublets_give_adverse_yaw(tmp_path):
    data, src = _fit(tmp_path, "aileron-doublets", 1, {}, "lag")
    p = data["parameters"]
    truth = fg.truth_parameters(src)
    z = _z(p, truth, AILERON)
    assert all(abs(v) <= 3 for v in z.values()), z
    assert p["Cn_da"]["estimate"] < 0 < p["Cl_da"]["estimate"]      # adverse yaw
    assert abs(p["tau_a"]["estimate"] - truth["tau_a"]) <= 0.03
    assert "aileron" in data["inputs"] and "p" not in data["outputs"]


def test_output_error_can_be_asked_for_and_is_said(calm_rudder):
    fem, _, path = calm_rudder[0]
    data = run.run([path], run.Request(kind="lag", method="output-error")).data["lag"]
    assert (data["method"], data["method_why"]) == ("output-error", "asked for")
    assert "process_noise" not in data and "tail_side" in data["outputs"]
    assert "tail_side" not in fem["outputs"]          # filter error leaves it out
    # the filter-error bound on Cl_beta is wider: the roll gust hides it
    p = fem["parameters"]
    assert p["Cl_beta"]["cr_bound"] > data["parameters"]["Cl_beta"]["cr_bound"]
    assert np.isfinite(p["Cl_beta"]["estimate"])
