import gymnasium as gym
import numpy as np
import pytest
from scipy.linalg import orthogonal_procrustes
from scipy.spatial.distance import cdist

from smembed import envs  # noqa: F401  (registers GridWorld-v0)
from smembed.embedding import LandmarkMDS, embed_distances, evaluate, procrustes, rollout
from smembed.embedding import pipeline as pipeline_module
from smembed.embedding.dtw import cdist_dtw, dtw, pairwise_dtw
from smembed.embedding.landmark import select_landmarks
from smembed.embedding.mds import ClassicalMDS
from tests.embedding.helpers import GreedyPolicy


def random_sequences(n, d=2, max_len=12, seed=0):
    rng = np.random.default_rng(seed)
    return [rng.standard_normal((int(rng.integers(1, max_len + 1)), d)) for _ in range(n)]


def euclidean_points(n=200, seed=1):
    rng = np.random.default_rng(seed)
    return rng.standard_normal((n, 3)) * [5.0, 2.0, 0.5]


def residual_after_rigid_motion(truth, points):
    """Largest distance between ``truth`` and ``points`` after the best rotation/reflection."""
    r, _ = orthogonal_procrustes(points, truth)
    return float(np.max(np.linalg.norm(points @ r - truth, axis=1)))


# -- the n x L DTW kernel ----------------------------------------------------------------------


@pytest.mark.parametrize("d", [1, 2, 3])
def test_cdist_dtw_equals_pairwise_columns_bit_for_bit(d):
    seqs = random_sequences(90, d=d, seed=d)
    cross = cdist_dtw(seqs, seqs[10:25])
    assert np.array_equal(cross, pairwise_dtw(seqs)[:, 10:25])
    assert cross[3, 4] == dtw(seqs[3], seqs[14])


def test_cdist_dtw_parallel_and_serial_paths_agree(monkeypatch):
    from smembed.embedding import dtw as dtw_module

    seqs = random_sequences(70, seed=5)
    serial = cdist_dtw(seqs, seqs[:9])
    monkeypatch.setattr(dtw_module, "SERIAL_BELOW", 0)
    assert np.array_equal(cdist_dtw(seqs, seqs[:9]), serial)


def test_cdist_dtw_rejects_a_different_dimension():
    with pytest.raises(ValueError, match="others must have the vector dimension"):
        cdist_dtw(random_sequences(3, d=2), random_sequences(2, d=3))


# -- landmark choice ---------------------------------------------------------------------------


def test_maxmin_takes_the_point_farthest_from_the_landmarks_so_far():
    x = euclidean_points(120)
    d = cdist(x, x)
    idx, cols = select_landmarks(lambda i: d[:, i], 120, 10, "maxmin", np.random.default_rng(3))
    assert len(set(idx.tolist())) == 10
    np.testing.assert_array_equal(cols, d[:, idx])
    for j in range(1, 10):
        nearest = d[:, idx[:j]].min(axis=1)
        assert nearest[idx[j]] == nearest.max()


def test_landmark_choice_repeats_with_the_seed_and_random_is_an_option():
    seqs = random_sequences(80)
    a = LandmarkMDS(n_landmarks=12, seed=4).fit(seqs).landmark_indices_
    b = LandmarkMDS(n_landmarks=12, seed=4).fit(seqs).landmark_indices_
    np.testing.assert_array_equal(a, b)
    r = LandmarkMDS(n_landmarks=12, seed=4, landmark_method="random").fit(seqs)
    assert len(set(r.landmark_indices_.tolist())) == 12
    assert not np.array_equal(np.sort(a), r.landmark_indices_)


def test_aliased_points_do_not_give_duplicate_landmarks():
    seqs = [np.array([[1.0, 0.0]])] * 30 + [np.array([[0.0, 1.0]])] * 30
    lmds = LandmarkMDS(n_landmarks=5, seed=0).fit(seqs)
    assert len(set(lmds.landmark_indices_.tolist())) == 5


# -- the geometry ------------------------------------------------------------------------------


def test_every_point_a_landmark_equals_classical_mds():
    seqs = random_sequences(150, seed=2)  # DTW: a non-Euclidean matrix
    full = ClassicalMDS(2).fit(pairwise_dtw(seqs))
    assert full.n_clipped_ == 0
    lmds = LandmarkMDS(2, n_landmarks=150, seed=0).fit(seqs)
    scale = np.abs(full.embedding_).max()
    np.testing.assert_allclose(lmds.embedding_, full.embedding_, rtol=0, atol=1e-9 * scale)
    np.testing.assert_allclose(lmds.spectrum_, full.spectrum_, rtol=1e-9)


def test_triangulation_recovers_a_euclidean_geometry():
    x = euclidean_points(200)
    seqs = [p[None] for p in x]  # one-step sequences: DTW is the Euclidean distance
    lmds = LandmarkMDS(3, n_landmarks=8, seed=0).fit(seqs)
    # the map is centred on the landmarks' mean weighted by their cells
    centred = x - lmds.landmark_weights_ @ x[lmds.landmark_indices_] / len(x)
    assert residual_after_rigid_motion(centred, lmds.embedding_) < 1e-9 * np.abs(x).max()


def test_fit_distances_equals_fit_on_sequences():
    seqs = random_sequences(60, seed=7)
    a = LandmarkMDS(n_landmarks=15, seed=1).fit(seqs)
    b = LandmarkMDS(n_landmarks=15, seed=1).fit_distances(pairwise_dtw(seqs))
    np.testing.assert_array_equal(a.landmark_indices_, b.landmark_indices_)
    np.testing.assert_allclose(a.embedding_, b.embedding_, rtol=0, atol=1e-10)


# -- out of sample -----------------------------------------------------------------------------


def test_transform_of_the_fitted_sequences_gives_their_embedding():
    seqs = random_sequences(80, seed=8)
    lmds = LandmarkMDS(n_landmarks=20, seed=0).fit(seqs)
    np.testing.assert_allclose(lmds.transform(seqs), lmds.embedding_, rtol=0, atol=1e-12)


def test_held_out_euclidean_points_land_at_their_true_place():
    x = euclidean_points(200, seed=9)
    seqs = [p[None] for p in x]
    lmds = LandmarkMDS(3, n_landmarks=10, seed=0).fit(seqs[:150])
    both = np.vstack([lmds.embedding_, lmds.transform(seqs[150:])])
    centred = x - lmds.landmark_weights_ @ x[lmds.landmark_indices_] / 150
    assert residual_after_rigid_motion(centred, both) < 1e-9 * np.abs(x).max()


def test_held_out_starts_land_where_their_in_sample_embedding_puts_them():
    # GridWorld four-rooms, greedy 8-way policy: fit one map on all starts (in sample) and one on
    # a random 70 % (its own landmarks); the held-out 30 % are embedded into the second map out
    # of sample. After one similarity transform fitted on the shared starts only, the held-out
    # points lie no farther (RMS) from their in-sample places than the shared starts do: the
    # out-of-sample step adds no error beyond the two maps' own difference. (An absolute bound,
    # 10 % of the map's RMS radius, held for unweighted landmarks; with cell weights at n = 103,
    # L = 40 (2.6 starts per cell) the two maps themselves differ by 19 % at these seeds and the
    # held-out points by 15 %: two maps with different landmarks on a non-Euclidean DTW matrix
    # differ by more than a similarity transform.)
    env = gym.make("GridWorld-v0", layout="four-rooms", n_actions=8)
    seqs = rollout(GreedyPolicy(env), env, seed=0).sequences()
    n = len(seqs)
    rng = np.random.default_rng(0)
    train = np.sort(rng.choice(n, size=int(0.7 * n), replace=False))
    held = np.setdiff1d(np.arange(n), train)
    whole = LandmarkMDS(n_landmarks=40, seed=0).fit(seqs).embedding_
    part = LandmarkMDS(n_landmarks=40, seed=1).fit([seqs[i] for i in train])
    out = part.transform([seqs[i] for i in held])
    centre_a, centre_b = part.embedding_.mean(axis=0), whole[train].mean(axis=0)
    a, b = part.embedding_ - centre_a, whole[train] - centre_b
    r, s = orthogonal_procrustes(a, b)
    scale = s / np.sum(a * a)
    moved = (out - centre_a) @ r * scale + centre_b
    radius = np.sqrt(np.mean(np.sum((whole - whole.mean(axis=0)) ** 2, axis=1)))
    err = np.sqrt(np.mean(np.sum((moved - whole[held]) ** 2, axis=1)))
    shared = np.sqrt(np.mean(np.sum((a @ r * scale + centre_b - whole[train]) ** 2, axis=1)))
    assert err <= shared and err < 0.25 * radius


# -- the pipeline ------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def grid():
    return gym.make("GridWorld-v0", layout="four-rooms", n_actions=8)


def test_evaluate_with_landmarks_reports_how_it_embedded(grid):
    report = evaluate(GreedyPolicy(grid), grid, seed=0, method="landmark", n_landmarks=30)
    assert report.mds == "landmark" and report.distances is None
    draws = report.landmark_mds.draw_landmarks_
    assert [len(d) for d in draws] == [30, 30, 30]  # three draws by default
    pooled = report.landmark_mds.landmark_indices_
    assert set(pooled) == set(np.concatenate(draws)) and len(pooled) == len(set(pooled))
    assert report.to_dict()["embedding/n_landmarks"] == len(pooled)
    assert any("(3 draws of 30)" in w for w in report.warnings)
    assert any("landmark MDS (method='landmark')" in w for w in report.warnings)
    assert report.points.shape == (report.n_points, 2)
    new = report.landmark_mds.transform(report.trajectories.sequences())
    np.testing.assert_allclose(new, report.points, rtol=0, atol=1e-12)
    full = evaluate(GreedyPolicy(grid), grid, seed=0, method="full")
    assert full.mds == "classical" and full.landmark_mds is None


def test_auto_method_switches_to_landmarks_above_the_threshold(grid, monkeypatch):
    policy = GreedyPolicy(grid)
    assert evaluate(policy, grid, seed=0).mds == "classical"
    monkeypatch.setattr(pipeline_module, "LANDMARK_ABOVE", 50)
    report = evaluate(policy, grid, seed=0, n_landmarks=20)
    assert report.mds == "landmark"
    assert any("method='auto' above 50 starts" in w for w in report.warnings)
    # a distance landmark MDS cannot compute stays on the full method
    assert evaluate(policy, grid, seed=0, distance="goal-aligned").mds == "classical"


def test_embed_distances_with_landmarks():
    x = euclidean_points(100)
    report = embed_distances(
        cdist(x, x), x, method="points", n_components=3, mds="landmark", n_landmarks=10
    )
    assert report.mds == "landmark"
    assert report.procrustes_error < 1e-12


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"n_landmarks": 500}, r"n_landmarks \(for 103 points, n_components=2\) must be an int"),
        ({"n_landmarks": 2}, r"n_landmarks .* must be an int \[3, 103\]; got 2"),
        ({"n_landmarks": 2.5}, "n_landmarks"),
        ({"landmark_method": "kmeans"}, "landmark_method must be 'maxmin' or 'random'; got 'km"),
    ],
)
def test_bad_landmark_parameters_are_named(grid, kwargs, match):
    with pytest.raises(ValueError, match=match):
        evaluate(GreedyPolicy(grid), grid, seed=0, method="landmark", **kwargs)


def test_bad_method_and_unsupported_combinations(grid):
    policy = GreedyPolicy(grid)
    with pytest.raises(ValueError, match="method must be one of 'auto', 'full', 'landmark'; got"):
        evaluate(policy, grid, method="lmds")
    with pytest.raises(ValueError, match="method='landmark' needs distance"):
        evaluate(policy, grid, method="landmark", distance="goal-aligned")
    with pytest.raises(ValueError, match="mds must be one of"):
        embed_distances(np.zeros((3, 3)), np.zeros((3, 2)), method="x", mds="sparse")
    with pytest.raises(ValueError, match="not fitted"):
        LandmarkMDS().transform(random_sequences(3))
    lmds = LandmarkMDS(n_landmarks=5).fit(random_sequences(10))
    with pytest.raises(ValueError, match="fitted vector dimension d = 2"):
        lmds.transform(random_sequences(2, d=3))
    with pytest.raises(ValueError, match=r"to_landmarks must be .* shape \(m, 5\)"):
        lmds.transform_distances(np.zeros((2, 4)))


def test_the_out_of_sample_example_of_docs_scale_runs():
    import re
    from pathlib import Path

    text = (Path(__file__).parents[2] / "docs" / "scale.md").read_text()
    code = re.search(r"```python\n(.*?)```", text, re.S).group(1)
    namespace: dict = {}
    exec(compile(code, "docs/scale.md", "exec"), namespace)
    report, points, outside = namespace["report"], namespace["points"], namespace["outside"]
    assert report.mds == "landmark" and points.shape == outside.shape == (100, 2)
    # Two fits (the report's three draws, the estimator's one) place the 100 new starts where
    # the other does (measured: 0.0003) and embed the map's 500 starts alike (0.0007). A
    # transform that lost the rows' order (disparity ~1), embedded the wrong sequences or
    # returned the fitted points would fail; shapes alone would not.
    assert procrustes(points, outside).error < 0.01
    assert procrustes(report.points, namespace["inside"]).error < 0.01
    assert procrustes(points, outside[::-1]).error > 0.5  # the check tells rows apart


# -- accuracy against the full method, and the spread over draws --------------------------------


def small_rooms(side=14):
    """A made-up four-room grid (no test or experiment names it): walls through the middle."""
    g = [["."] * side for _ in range(side)]
    m = side // 2
    for i in range(side):
        g[i][m] = g[m][i] = "#"
    for r, c in [(m // 2, m), (m + m // 2, m), (m, m // 3), (m, m + m // 2 + 1)]:
        g[r][c] = "."
    g[side - 2][side - 2] = "G"
    return ["".join(row) for row in g]


def test_weighted_landmarks_agree_with_the_full_method_where_unweighted_ones_did_not():
    # 172 starts, the fixed-order shortest-path policy, L = 30. Declared before the run: the
    # default (cell-weighted, three draws pooled) is within 0.02 of the full method's error at
    # every seed; de Silva & Tenenbaum's unweighted landmark MDS, one draw, is not (on this
    # world it was off by 0.055-0.11 when the test was written, so the world tells them apart).
    env = gym.make("GridWorld-v0", layout=small_rooms(), max_episode_steps=400)
    policy = GreedyPolicy(env)
    full = evaluate(policy, env, seed=0, method="full")
    seqs = full.trajectories.sequences()
    for seed in range(3):
        new = evaluate(policy, env, seed=seed, method="landmark", n_landmarks=30)
        assert abs(new.procrustes_error - full.procrustes_error) <= 0.02
        old = LandmarkMDS(n_landmarks=30, seed=seed, weighting="uniform").fit(seqs)
        old_error = procrustes(full.poses, old.embedding_).error
        assert abs(old_error - full.procrustes_error) > 0.04


def test_the_report_carries_the_spread_of_the_error_over_landmark_draws(grid):
    policy = GreedyPolicy(grid)
    report = evaluate(policy, grid, seed=3, method="landmark", n_landmarks=20, landmark_draws=4)
    errors = report.landmark_errors
    assert len(errors) == 4 and len(set(errors)) > 1  # the draws differ on this world
    assert report.landmark_spread == pytest.approx(np.std(errors, ddof=1), rel=1e-12)
    assert report.to_dict()["embedding/landmark_spread"] == report.landmark_spread
    # each error is that draw alone: the first draw is the one-draw fit with the same seed
    one = evaluate(policy, grid, seed=3, method="landmark", n_landmarks=20, landmark_draws=1)
    assert errors[0] == pytest.approx(one.procrustes_error, abs=1e-12)
    assert one.landmark_errors == [] and one.landmark_spread is None
    assert evaluate(policy, grid, seed=3, method="full").landmark_spread is None
    with pytest.raises(ValueError, match="landmark_draws must be an int >= 1; got 0"):
        evaluate(policy, grid, method="landmark", landmark_draws=0)
