"""The roll-up on simulated flights with a known truth: rudder doublets flown at the
three speeds of Table 5's conditions (6.7, 7.8, 8.9 m/s; calm air, stiff boom, as
tests/analysis/test_estimate_truth.py), each estimated with `ledl estimate` (whose hook
updates the catalogue), then `ledl campaign`: every derivative's campaign mean within 3
of its bound of the truth, its scatter over the bounds not far from 1."""
import json

import pytest
from click.testing import CliRunner

import flightgen as fg
from ledl.cli import cli

STIFF = {"atmosphere.sigma_uv": 0, "atmosphere.sigma_w": 0, "control_through_boom": "false"}
SPEEDS = (6.7, 7.8, 8.9)
DERIVATIVES = ("Cy_beta", "Cy_dr", "Cl_beta", "Cl_r", "Cn_beta", "Cn_r", "Cn_dr")


@pytest.fixture(scope="module")
def rolled_up(tmp_path_factory):
    root = tmp_path_factory.mktemp("truth")
    (root / "7").mkdir()
    truth = None
    for k, speed in enumerate(SPEEDS):
        frames, src = fg.simulate(seed=k, overrides={**STIFF, "airframe.speed": speed})
        path = fg.write_flight(root / "7" / f"flight-{k + 1:03d}.h5", frames)
        r = CliRunner().invoke(cli, ["estimate", str(path)])
        assert r.exit_code == 0, r.output
        truth = fg.truth_parameters(src)        # the same derivatives at every speed
    out = root / "campaign.json"
    r = CliRunner().invoke(cli, ["campaign", str(root), "--json", str(out)])
    assert r.exit_code == 0, r.output
    return json.loads(out.read_text()), truth


def test_campaign_mean_within_three_bounds_of_the_truth(rolled_up):
    data, truth = rolled_up
    for name in DERIVATIVES:
        d = data["derivatives"][name]
        assert d["n"] == 3, name
        assert abs(d["mean"] - truth[name]) <= 3 * d["mean_bound"], (name, d, truth[name])
        assert sorted(round(p["speed"], 1) for p in d["per_flight"]) == list(SPEEDS)


def test_scatter_over_bound_near_one_with_honest_bounds(rolled_up):
    data, _ = rolled_up
    ratios = [data["derivatives"][n]["scatter_over_bound"] for n in DERIVATIVES]
    # three flights each: the ratio of one derivative is itself uncertain (a sample
    # standard deviation of 3), so judge them together
    assert all(r < 3.0 for r in ratios), ratios
    assert 0.4 <= sum(ratios) / len(ratios) <= 1.8, ratios
