import gymnasium as gym
import numpy as np
import pytest
from scipy.spatial import procrustes as scipy_procrustes

from smembed import envs  # noqa: F401  (registers GridWorld-v0)
from smembed.embedding import (
    EmbeddingReport,
    RandomPolicy,
    embed_distances,
    evaluate,
    evaluate_ballistic,
    trajectory_distances,
)
from smembed.embedding.rollouts import rollout
from tests.embedding.helpers import BallisticPolicy, ConstantPolicy, GreedyPolicy, PlaneEnv

N, W = 0, 3


@pytest.fixture(scope="module")
def open_env():
    return gym.make("GridWorld-v0", layout="open")


@pytest.fixture(scope="module")
def optimal_report(open_env):
    return evaluate(GreedyPolicy(open_env), open_env, seed=0)


def test_optimal_policy_gives_a_lower_error_than_a_random_walk(open_env, optimal_report):
    rand = evaluate(
        RandomPolicy(open_env.action_space, seed=0), open_env, deterministic=False, seed=0
    )
    opt = optimal_report
    assert opt.success_rate == 1.0 and opt.optimality == 1.0
    assert rand.success_rate < 0.5 and rand.optimality < 0.2
    assert opt.procrustes_error < 0.5 * rand.procrustes_error
    assert rand.procrustes_error > 0.5


def test_dtw_aliases_starts_whose_runs_only_differ_in_length(open_env, optimal_report):
    # Greedy with ties to north: every path is N^r W^c. DTW warps runs of equal actions onto
    # each other, so all starts with r, c > 0 are at distance 0 from one another; the paper
    # notes such aliasing. The pipeline must report it, not hide it.
    starts = optimal_report.poses
    d = optimal_report.distances
    i = int(np.flatnonzero((starts == [3, 2]).all(axis=1))[0])
    j = int(np.flatnonzero((starts == [7, 9]).all(axis=1))[0])
    k = int(np.flatnonzero((starts == [0, 5]).all(axis=1))[0])
    assert d[i, j] == 0.0 and d[i, k] > 0
    assert any("aliased" in w for w in optimal_report.warnings)


def test_report_contents_and_logging_dict(optimal_report):
    r = optimal_report
    assert isinstance(r, EmbeddingReport) and r.method == "sensorimotor:dtw"
    assert r.points.shape == (99, 2) and r.aligned_points.shape == (99, 2)
    assert r.poses.shape == (99, 2) and r.distances.shape == (99, 99)
    assert r.eigenvalues.shape == (10,) and r.weights.sum() == pytest.approx(1.0)
    # The spectrum, the negative share and the error are those of the report's own matrix and
    # points: recomputed here with a full eigh and scipy's Procrustes.
    centring = np.eye(99) - 1 / 99
    spectrum = np.linalg.eigvalsh(-0.5 * centring @ r.distances**2 @ centring)
    np.testing.assert_allclose(r.eigenvalues, spectrum[::-1][:10], atol=1e-8 * spectrum.max())
    ends = np.concatenate([spectrum[-10:], spectrum[:10]])
    assert r.negative_share == pytest.approx(-ends[ends < 0].sum() / np.abs(ends).sum())
    assert r.procrustes_error == pytest.approx(scipy_procrustes(r.poses, r.points)[2])
    assert r.mean_length == pytest.approx(np.mean(r.poses.sum(axis=1)))  # Manhattan to (0, 0)
    assert r.mean_score == pytest.approx(np.mean(0.9 ** (r.poses.sum(axis=1) - 1)))
    assert set(r.timings) == {"rollout", "distances", "mds", "procrustes", "measures", "total"}
    log = r.to_dict()
    for key in (
        "embedding/procrustes_error",
        "embedding/negative_share",
        "embedding/weight_1",
        "embedding/weight_10",
        "policy/success_rate",
        "policy/mean_length",
        "policy/mean_score",
        "policy/optimality",
        "time/total",
    ):
        assert key in log
    assert log["embedding/procrustes_error"] == r.procrustes_error
    assert all(isinstance(v, float) for v in log.values())


def test_sequences_handed_to_the_distance_end_with_the_goal_zero(open_env):
    starts = np.array([[0.0, 0.0], [0.0, 3.0], [2.0, 0.0], [2.0, 3.0]])
    r = evaluate(GreedyPolicy(open_env), open_env, starts)
    # DTW to the goal's own sequence [0] is the path's motor length.
    np.testing.assert_allclose(r.distances[0], [0, 3, 2, 5])


def test_mean_aggregate_averages_the_per_sample_matrices():
    env = gym.make("GridWorld-v0", layout="open")
    starts = env.unwrapped.evaluation_starts()[:20]
    policy = RandomPolicy(env.action_space, seed=3)
    r = evaluate(
        policy,
        env,
        starts,
        n_samples=3,
        aggregate="mean",
        deterministic=False,
        max_steps=12,
        seed=5,
    )
    tr = rollout(
        RandomPolicy(env.action_space, seed=3),
        env,
        starts,
        n_samples=3,
        deterministic=False,
        max_steps=12,
        seed=5,
    )
    expected = np.mean([trajectory_distances(tr.sequences(s)) for s in range(3)], axis=0)
    np.testing.assert_allclose(r.distances, expected)
    assert r.trajectories.n_samples == 3


def test_best_aggregate_embeds_the_best_sample():
    env = gym.make("GridWorld-v0", layout="open")
    starts = env.unwrapped.evaluation_starts()[:20]
    r = evaluate(
        RandomPolicy(env.action_space, seed=3),
        env,
        starts,
        n_samples=4,
        deterministic=False,
        max_steps=30,
        seed=5,
    )
    best = r.trajectories.best()
    np.testing.assert_allclose(r.distances, trajectory_distances(best.sequences()))
    assert r.mean_score == pytest.approx(best.scores.mean())
    assert r.mean_score >= r.trajectories.scores.mean()


def test_a_poor_policy_never_crashes_and_is_flagged(open_env):
    starts = np.array([[5.0, c] for c in range(6)])
    r = evaluate(ConstantPolicy(N), open_env, starts, max_steps=3)  # N N N from row 5: no goal
    assert r.procrustes_error == 1.0 and r.success_rate == 0.0 and r.optimality == 0.0
    assert any("no start reached the goal" in w for w in r.warnings)
    assert any("all trajectories identical" in w for w in r.warnings)
    np.testing.assert_array_equal(r.points, 0.0)


def test_callable_distance(open_env):
    def total_length(sequences):
        s = np.array([np.linalg.norm(q, axis=1).sum() for q in sequences])
        return np.abs(s[:, None] - s[None])

    starts = open_env.unwrapped.evaluation_starts()[:10]
    r = evaluate(GreedyPolicy(open_env), open_env, starts, distance=total_length)
    assert r.method == "sensorimotor:total_length"
    s = starts.sum(axis=1)
    np.testing.assert_allclose(r.distances, np.abs(s[:, None] - s[None]))


@pytest.mark.parametrize("distance", ["dtw-remaining", "goal-aligned"])
def test_the_other_distances_run_through_the_same_pipeline(open_env, distance):
    r = evaluate(GreedyPolicy(open_env), open_env, distance=distance)
    assert r.method == f"sensorimotor:{distance}"
    tr = r.trajectories
    np.testing.assert_allclose(r.distances, trajectory_distances(tr.sequences(), distance))


def test_ballistic_special_case_needs_no_mds():
    env = PlaneEnv()
    starts = np.random.default_rng(0).uniform(-5, 5, (30, 2))
    r = evaluate_ballistic(BallisticPolicy(), env, starts)
    assert r.method == "ballistic" and r.success_rate == 1.0
    np.testing.assert_allclose(r.points, -starts)
    assert r.procrustes_error < 1e-12 and r.distances is None
    assert r.weights.shape == (10,) and r.weights[2:].max() == 0.0
    assert r.weights.sum() == pytest.approx(1.0)


def test_multi_step_policy_on_a_foreign_env():
    env = PlaneEnv()
    starts = np.random.default_rng(1).uniform(-5, 5, (30, 2))

    class Halfway:
        def predict(self, observation, state=None, episode_start=None, deterministic=True):
            o = np.asarray(observation)
            step = -o / 2
            near = np.linalg.norm(o, axis=1) < 1
            step[near] = -o[near]
            return step, None

    r = evaluate(Halfway(), env, starts)
    assert r.success_rate == 1.0 and r.optimality is None and "policy/optimality" not in r.to_dict()
    assert r.mean_score == pytest.approx(np.mean(0.5 ** (r.trajectories.lengths - 1)))
    assert r.procrustes_error < 0.2


def test_embed_distances_checks_poses():
    d = np.array([[0, 1, 2], [1, 0, 1], [2, 1, 0]], dtype=float)
    with pytest.raises(ValueError, match=r"poses must have shape \(n, d_pose\) with n = 3"):
        embed_distances(d, np.zeros((4, 2)), method="x", n_components=1)


def test_bad_input_raises(open_env):
    greedy = GreedyPolicy(open_env)
    with pytest.raises(ValueError, match="one trajectory only"):
        evaluate(greedy, open_env, [[3.0, 3.0]])
    with pytest.raises(ValueError, match="starts is empty"):
        evaluate(greedy, open_env, np.zeros((0, 2)))
    with pytest.raises(ValueError, match=r"n_components must be an int in \[1, n - 1\] = \[1, 2\]"):
        evaluate(greedy, open_env, [[3.0, 3.0], [1.0, 1.0], [2.0, 5.0]], n_components=3)
    with pytest.raises(ValueError, match=r"distance must be one of 'dtw', .*; got 'euclid'"):
        evaluate(greedy, open_env, distance="euclid")
    with pytest.raises(ValueError, match="aggregate must be 'best' or 'mean'; got 'median'"):
        evaluate(greedy, open_env, aggregate="median")
    with pytest.raises(ValueError, match="CartPoleEnv lacks motor_vectors"):
        evaluate(greedy, gym.make("CartPole-v1"))
    with pytest.raises(ValueError, match="aggregate must be 'best' or 'mean'; got 'max'"):
        evaluate_ballistic(greedy, open_env, aggregate="max")


def test_roving_eye_gradient_policy_beats_a_random_walk():
    from smembed.agents.scripted import GradientPolicy

    env = gym.make("smembed.envs:RovingEye-v0", eval_starts="gradient-reachable")
    starts = env.unwrapped.evaluation_starts(n=40, rng=np.random.default_rng(0))
    grad = evaluate(GradientPolicy(env), env, starts, seed=0)
    rand = evaluate(RandomPolicy(env.action_space, seed=0), env, starts, seed=0, max_steps=30)
    assert grad.success_rate == 1.0 and rand.success_rate < 0.5
    assert grad.mean_score > rand.mean_score
    assert grad.procrustes_error < 0.5 * rand.procrustes_error
    assert grad.points.shape == (40, 2) and grad.poses.shape == (40, 2)
