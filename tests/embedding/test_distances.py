import math
import re

import numpy as np
import pytest

from smembed.embedding.distances import (
    DISTANCES,
    goal_aligned_distances,
    remaining_displacement,
    trajectory_distances,
)
from smembed.embedding.dtw import dtw


@pytest.fixture
def seqs():
    rng = np.random.default_rng(0)
    return [rng.integers(-1, 2, size=(int(rng.integers(1, 12)), 2)).astype(float) for _ in range(9)]


def _textbook_dtw(a, b):
    """The paper's DTW by its recurrence: Euclidean local cost, steps (1,0), (0,1), (1,1)."""
    cost = np.full((len(a) + 1, len(b) + 1), np.inf)
    cost[0, 0] = 0.0
    for i in range(1, len(a) + 1):
        for j in range(1, len(b) + 1):
            local = np.linalg.norm(a[i - 1] - b[j - 1])
            cost[i, j] = local + min(cost[i - 1, j], cost[i, j - 1], cost[i - 1, j - 1])
    return cost[-1, -1]


def test_default_is_the_papers_dtw(seqs):
    expected = np.array([[_textbook_dtw(a, b) for b in seqs] for a in seqs])
    np.testing.assert_allclose(trajectory_distances(seqs), expected, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(trajectory_distances(seqs, "dtw"), expected, rtol=1e-12, atol=1e-12)


def test_remaining_displacement_is_reverse_cumsum():
    s = np.array([[1.0, 0.0], [0.0, 1.0], [0.0, 1.0], [0.0, 0.0]])
    np.testing.assert_array_equal(
        remaining_displacement(s), [[1.0, 2.0], [0.0, 2.0], [0.0, 1.0], [0.0, 0.0]]
    )


def test_dtw_remaining_hand_computed():
    # remaining displacements: a -> [(1,0), (0,0)], b -> [(1,1), (1,0), (0,0)]
    # costs: row a0 = (1, 0, 1), row a1 = (sqrt 2, 1, 0); best path (0,0)(0,1)(1,2) = 1 + 0 + 0.
    a = [[1.0, 0.0], [0.0, 0.0]]
    b = [[0.0, 1.0], [1.0, 0.0], [0.0, 0.0]]
    D = trajectory_distances([a, b], "dtw-remaining")
    assert D[0, 1] == D[1, 0] == pytest.approx(1.0)
    assert trajectory_distances([a, b], "dtw")[0, 1] == pytest.approx(dtw(a, b))
    assert dtw(a, b) != pytest.approx(1.0)  # the variant differs from plain DTW here


def test_goal_aligned_hand_computed():
    # a padded at its start to [(0,0), (1,0)]; against b: ||(0,-1)|| + ||(1,-1)|| = 1 + sqrt 2
    a = [[1.0, 0.0]]
    b = [[0.0, 1.0], [0.0, 1.0]]
    c = [[0.0, 0.0], [1.0, 0.0]]  # a's padding made explicit: distance 0 to a
    D = trajectory_distances([a, b, c], "goal-aligned")
    assert D[0, 1] == pytest.approx(1 + math.sqrt(2))
    assert D[0, 2] == 0.0
    assert D[1, 2] == D[0, 1]
    np.testing.assert_array_equal(D, D.T)


def test_goal_aligned_equals_loop(seqs):
    D = goal_aligned_distances(seqs)
    L = max(len(s) for s in seqs)
    pad = [np.vstack([np.zeros((L - len(s), 2)), s]) for s in seqs]
    for i in range(len(seqs)):
        for j in range(len(seqs)):
            ref = sum(np.linalg.norm(pad[i][t] - pad[j][t]) for t in range(L))
            assert D[i, j] == pytest.approx(ref, abs=1e-12)


@pytest.mark.parametrize("name", sorted(DISTANCES))
def test_every_distance_is_a_symmetric_nonnegative_matrix(seqs, name):
    D = trajectory_distances(seqs, name, reached=np.arange(len(seqs)) % 2 == 0)
    assert D.shape == (len(seqs), len(seqs))
    np.testing.assert_allclose(D, D.T, atol=1e-12)
    np.testing.assert_array_equal(np.diag(D), 0.0)
    assert (D >= 0).all()


def test_callable_distance(seqs):
    def lengths(ss):
        n = np.array([len(s) for s in ss], float)
        return np.abs(n[:, None] - n[None, :])

    D = trajectory_distances(seqs, lengths)
    assert D[0, 1] == abs(len(seqs[0]) - len(seqs[1]))


def test_unknown_name_lists_valid_names(seqs):
    # the measurement's one check (embedding.distances.check_distance): every name, in order
    names = ", ".join(repr(name) for name in DISTANCES)
    with pytest.raises(
        ValueError, match=re.escape(f"distance must be one of {names}; got 'frechet'.")
    ):
        trajectory_distances(seqs, "frechet")


def test_cut_distances_need_reached(seqs):
    with pytest.raises(ValueError, match=r"distance 'erp-cut' .* needs reached"):
        trajectory_distances(seqs, "erp-cut")
    with pytest.raises(ValueError, match=r"reached must hold one bool per sequence \(9\)"):
        trajectory_distances(seqs, "erp-cut", reached=[True])
    # Reached trajectories are never cut: with every one reached, -cut is the base distance.
    np.testing.assert_array_equal(
        trajectory_distances(seqs, "erp-cut", reached=np.ones(9, bool)),
        trajectory_distances(seqs, "erp"),
    )


def test_distance_of_wrong_type(seqs):
    with pytest.raises(
        TypeError, match=r"distance must be a name in .*DISTANCES or a callable; got 3"
    ):
        trajectory_distances(seqs, 3)  # type: ignore[arg-type]


def test_callable_with_wrong_shape(seqs):
    with pytest.raises(ValueError, match=r"shape \(9, 9\) for 9 sequences; got shape \(2,\)"):
        trajectory_distances(seqs, lambda ss: np.zeros(2))


@pytest.mark.parametrize(
    ("sequences", "match"),
    [
        ([], "at least one sequence; got an empty list"),
        ([[[0.0, 1.0]], [[0.0, 1.0, 2.0]]], "same vector dimension d"),
        ([[[0.0, np.nan]]], "finite values"),
        ([[[0.0, np.inf]]], "finite values"),
        ([np.zeros((0, 2))], "at least one step"),
    ],
)
@pytest.mark.parametrize("name", sorted(DISTANCES))
def test_bad_sequences(sequences, match, name):
    with pytest.raises(ValueError, match=match):
        trajectory_distances(sequences, name)
