"""The measures beside the paper's error (embedding.report.MEASURES), on known answers."""

import gymnasium as gym
import numpy as np
import pytest

from smembed import envs  # noqa: F401  (registers GridWorld-v0)
from smembed.embedding import evaluate, evaluate_ballistic
from smembed.embedding.distances import GRADED
from smembed.embedding.pipeline import MEASURES, aliased_share
from tests.embedding.helpers import GreedyPolicy

EAST = 1


@pytest.fixture(scope="module")
def open_env():
    return gym.make("GridWorld-v0", layout="open")


class HalfPolicy:
    """Greedy on the left half of the open grid; on the right half it walks east into the wall."""

    def __init__(self, env):
        self.greedy = GreedyPolicy(env)
        self.col = env.unwrapped.cells[:, 1]

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs = np.asarray(observation).reshape(-1).astype(np.int64)
        actions, _ = self.greedy.predict(obs)
        return np.where(self.col[obs] >= 5, EAST, actions), None


def test_run_length_variants_alias_under_dtw_not_under_the_graded_distance(open_env):
    # Greedy with ties to north: every path is N^r W^c. DTW warps a run onto a longer run of the
    # same action for free, so every pair of starts with r, c >= 1 (81 cells), of starts in row 0
    # (W^c, 9 cells) and of starts in column 0 (N^r, 9 cells) is at distance 0.
    policy = GreedyPolicy(open_env)
    dtw = evaluate(policy, open_env, distance="dtw")
    pairs = 99 * 98 // 2
    aliased = 81 * 80 // 2 + 2 * (9 * 8 // 2)
    assert dtw.aliased_share == pytest.approx(aliased / pairs)
    graded = evaluate(policy, open_env, distance=GRADED)
    assert graded.aliased_share == 0.0
    # The graded column of the DTW report is the graded distance's error on the same rollouts.
    assert dtw.graded_error == pytest.approx(graded.procrustes_error, abs=1e-12)
    assert graded.graded_error == graded.procrustes_error


def test_two_sequences_differing_only_in_run_length():
    from smembed.embedding import trajectory_distances

    e, n, w, z = [0, 1], [-1, 0], [0, -1], [0, 0]
    a = np.array([e, e, n, w, w, w, z], float)
    b = np.array([e, n, n, w, w, w, z], float)
    poses = np.array([[2.0, 0.0], [2.0, 1.0]])
    assert aliased_share(trajectory_distances([a, b], "dtw"), poses) == 1.0
    assert aliased_share(trajectory_distances([a, b], GRADED, reached=[True, True]), poses) == 0.0
    # Starts at the same pose are not "distinct": no pair to alias.
    assert aliased_share(np.zeros((2, 2)), np.zeros((2, 2))) is None


def test_a_policy_that_fails_from_half_the_starts_has_coverage_one_half(open_env):
    starts = np.array([[r, c] for r in (2, 7) for c in (1, 3, 6, 8)] + [[5, 0], [9, 9]], float)
    policy = HalfPolicy(open_env)
    report = evaluate(policy, open_env, starts)
    assert report.coverage == 0.5 and report.success_rate == 0.5
    reached = report.trajectories.reached[:, 0]
    np.testing.assert_array_equal(reached, starts[:, 1] < 5)
    # The error over the reached starts is that of embedding them on their own.
    alone = evaluate(policy, open_env, starts[reached])
    assert report.error_reached == pytest.approx(alone.procrustes_error, abs=1e-9)


def test_every_measure_is_logged_under_its_tag(open_env):
    report = evaluate(HalfPolicy(open_env), open_env, seed=0)
    logged = report.to_dict()
    for m in MEASURES:
        assert m.tag.split("/")[0] in ("embedding", "policy")
        if report.measures[m.name] is None:  # landmark_spread: the full method has none
            assert m.tag not in logged
        else:
            assert logged[m.tag] == report.measures[m.name]
    assert report.landmark_spread is None
    # Every start in the left half (columns 0..4) reaches the goal, none in the right half.
    assert report.coverage == pytest.approx(np.mean(report.poses[:, 1] < 5))
    assert report.coverage == pytest.approx(49 / 99)


def test_graded_none_and_bad_graded_name(open_env):
    report = evaluate(GreedyPolicy(open_env), open_env, graded=None)
    assert report.graded_error is None and "embedding/graded_error" not in report.to_dict()
    with pytest.raises(ValueError, match=r"graded must be one of .*'erp'.*; got 'nope'"):
        evaluate(GreedyPolicy(open_env), open_env, graded="nope")


def test_ballistic_reports_coverage():
    from tests.embedding.helpers import BallisticPolicy, PlaneEnv

    env = PlaneEnv()
    report = evaluate_ballistic(BallisticPolicy(), env)
    assert report.coverage == report.success_rate
    assert report.aliased_share is None and report.graded_error is None
