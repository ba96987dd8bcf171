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
