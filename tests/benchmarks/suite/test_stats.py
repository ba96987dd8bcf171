"""rliable's estimators on synthetic data whose truth is known (issue 19, item 6).

Each check could fail: an interval method that is too narrow (a plain percentile interval over
too few runs, or one that ignores the strata) covers the truth less often than 90 %, one that is
too wide more often than 99 %; a probability of improvement that counts ties wrongly or mixes
the two sides is off 0.5 for identical distributions.
"""

import numpy as np
import pytest
from scipy import stats as sps

from smembed.benchmarks.suite import stats

#: A suite-like layout: 4 experiments (strata) with their own level, 10 seeds each.
MEANS, SD, RUNS = np.array([0.2, 0.4, 0.6, 0.8]), 0.15, 10


def true_iqm() -> float:
    """IQM of the equal-weight mixture of the tasks' normals: 2 * integral of its quantile
    function over the middle half (the population value the pooled IQM estimates)."""
    u = (np.arange(200_000) + 0.5) / 200_000
    # quantiles of the mixture by inverting its cdf on a fine grid
    x = np.linspace(MEANS.min() - 6 * SD, MEANS.max() + 6 * SD, 400_001)
    cdf = sps.norm.cdf((x[:, None] - MEANS[None]) / SD).mean(axis=1)
    q = np.interp(u, cdf, x)
    return float(q[(u > 0.25) & (u < 0.75)].mean())


def test_stratified_bootstrap_iqm_interval_covers_the_truth_about_95_percent():
    truth = true_iqm()
    rng = np.random.default_rng(0)
    covered = []
    for k in range(200):
        tasks = [rng.normal(m, SD, RUNS) for m in MEANS]
        p, lo, hi = stats.iqm_interval(tasks, reps=1000, seed=k)
        assert lo <= p <= hi
        covered.append(lo <= truth <= hi)
    rate = float(np.mean(covered))
    assert 0.90 <= rate <= 0.99, rate


def test_probability_of_improvement_is_one_half_for_identical_distributions():
    rng = np.random.default_rng(1)
    points, covered = [], []
    for k in range(100):
        x = [rng.normal(m, SD, 5) for m in MEANS]
        y = [rng.normal(m, SD, 5) for m in MEANS]
        p, lo, hi = stats.probability_of_improvement(x, y, reps=300, seed=k)
        points.append(p)
        covered.append(lo <= 0.5 <= hi)
    assert np.mean(points) == pytest.approx(0.5, abs=0.03)
    assert np.mean(covered) >= 0.9
    # swapping the sides gives 1 - P (ties count half on both sides)
    x = [np.array([0.1, 0.2, 0.2]), np.array([0.5])]
    y = [np.array([0.2, 0.3]), np.array([0.5, 0.4])]
    a = stats.probability_of_improvement(x, y, reps=0)[0]
    b = stats.probability_of_improvement(y, x, reps=0)[0]
    assert a + b == pytest.approx(1.0) and a != pytest.approx(0.5)


def test_probability_of_improvement_is_near_one_for_clearly_separated_distributions():
    rng = np.random.default_rng(2)
    for k in range(20):
        x = [rng.normal(m + 5 * SD, SD, 5) for m in MEANS]
        y = [rng.normal(m, SD, 5) for m in MEANS]
        p, lo, _ = stats.probability_of_improvement(x, y, reps=300, seed=k)
        assert p >= 0.95 and lo >= 0.9
    # the true value for a shift of d standard deviations is Phi(d / sqrt 2)
    d = 1.0
    x = [rng.normal(m + d * SD, SD, 400) for m in MEANS]
    y = [rng.normal(m, SD, 400) for m in MEANS]
    p = stats.probability_of_improvement(x, y, reps=0)[0]
    assert p == pytest.approx(sps.norm.cdf(d / np.sqrt(2)), abs=0.02)


def test_band_spread_is_the_draws_percentiles_for_one_stratum_and_narrows_with_more():
    rng = np.random.default_rng(3)
    draws = rng.uniform(0, 1, 400)
    med, lo, hi = stats.band_spread([draws], reps=20_000)
    assert lo == pytest.approx(0.05, abs=0.03) and hi == pytest.approx(0.95, abs=0.03)
    assert med == pytest.approx(0.5, abs=0.03)
    # an IQM over 20 strata of such draws varies much less than one draw
    med20, lo20, hi20 = stats.band_spread([rng.uniform(0, 1, 20) for _ in range(20)], reps=4000)
    assert 0.1 < hi20 - lo20 < 0.5 * (hi - lo) and med20 == pytest.approx(0.5, abs=0.06)
    # identical draws: no spread
    assert stats.band_spread([np.full(5, 0.3), np.full(3, 0.7)], reps=100) == (0.5, 0.5, 0.5)


def test_the_iqm_difference_interval_covers_zero_for_one_distribution_and_not_for_two():
    from smembed.benchmarks.suite.stats import iqm_difference_interval

    rng = np.random.default_rng(0)
    same = iqm_difference_interval([rng.normal(0, 1, 30)], [rng.normal(0, 1, 30)], reps=500)
    assert same[1] < 0 < same[2]
    apart = iqm_difference_interval([rng.normal(2, 1, 30)], [rng.normal(0, 1, 30)], reps=500)
    assert 1 < apart[1] < apart[0] < apart[2]
    assert all(np.isnan(iqm_difference_interval([[np.nan]], [[1.0]])))
