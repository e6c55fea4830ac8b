"""Table 6 across flights: the inverse-variance mean lies within 3 of its bound of the
truth, and the scatter-to-bound ratio is near 1 where the per-flight bounds are honest
and flagged where they are too small (synthetic per-flight estimates, known scatter)."""
import numpy as np
import pytest

from ledl.campaign import rollup

TRUTH = 2.0e-4


def _rows(values, bounds, name="Cn_beta", **kw):
    return [dict(flight=f"7/flight-{i:03d}.h5", parameter=name, estimate=v, bound=b,
                 identified=1, fixed=0, units="per degree", speed=7.8, **kw)
            for i, (v, b) in enumerate(zip(values, bounds), 1)]


@pytest.mark.parametrize("seed", range(5))
def test_honest_bounds_give_ratio_near_one(seed):
    rng = np.random.default_rng(seed)
    bounds = TRUTH * rng.uniform(0.05, 0.3, 60)      # flights of unequal quality
    values = TRUTH + rng.normal(0, bounds)
    d, = rollup.derivatives(_rows(values, bounds))
    assert d.n == 60
    assert abs(d.mean - TRUTH) <= 3 * d.mean_bound
    assert d.mean_bound == pytest.approx(np.sum(bounds ** -2) ** -0.5)
    assert 0.7 <= d.scatter_over_bound <= 1.5 and not d.flagged


def test_bounds_three_times_too_small_are_flagged():
    rng = np.random.default_rng(7)
    true_sigma = np.full(40, 3e-5)
    values = TRUTH + rng.normal(0, true_sigma)
    d, = rollup.derivatives(_rows(values, true_sigma / 3))
    assert d.flagged and 2.4 <= d.scatter_over_bound <= 3.6


def test_the_inverse_variance_mean_by_hand():
    mean, bound, scatter, ratio = rollup.combine([1.0, 2.0], [1.0, 2.0])
    assert mean == pytest.approx((1 + 2 / 4) / (1 + 1 / 4))
    assert bound == pytest.approx((1 + 1 / 4) ** -0.5)
    assert scatter == pytest.approx(np.std([1, 2], ddof=1))
    assert ratio == pytest.approx(scatter / np.sqrt(2.5))
    assert rollup.combine([3.0], [0.5])[2:] == (None, None)


def test_fixed_and_unidentified_parameters_do_not_count():
    rows = _rows([1e-4, 2e-4, 3e-4], [1e-5, 1e-5, 1e-5])
    rows[1]["fixed"] = 1
    rows[2].update(identified=0, estimate=None)
    rows += _rows([-0.79, -0.79], [None, None], name="Cl_p")
    rows += _rows([0.1, 0.2], [0.01, 0.01], name="bias_p")
    ders = rollup.derivatives(rows)
    assert [(d.name, d.n) for d in ders] == [("Cn_beta", 1)]
    assert ders[0].to_dict()["quadpan"] == rollup.QUADPAN["Cn_beta"]
