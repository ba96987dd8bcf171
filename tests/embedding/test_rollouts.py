import gymnasium as gym
import numpy as np
import pytest

from smembed import envs  # noqa: F401  (registers GridWorld-v0)
from smembed.embedding.rollouts import RandomPolicy, Trajectories, rollout
from smembed.envs import GridWorldEnv
from tests.embedding.helpers import (
    ConstantPolicy,
    CountingPolicy,
    GreedyPolicy,
    ImageObservation,
    PlaneEnv,
    SlipperyActions,
)


@pytest.fixture
def open_env():
    return gym.make("GridWorld-v0", layout="open")


def test_one_predict_call_per_time_step_for_the_unfinished_starts(open_env):
    policy = CountingPolicy(GreedyPolicy(open_env))
    tr = rollout(policy, open_env)
    lengths = tr.lengths[:, 0]
    assert tr.reached.all()
    assert len(policy.batch_sizes) == lengths.max()
    # Step t asks exactly the copies still running at t (the first call asks every copy).
    expected = [int(np.sum(lengths > t)) for t in range(lengths.max())]
    expected[0] = len(lengths)
    assert policy.batch_sizes == expected


def test_greedy_trajectories_on_the_open_grid(open_env):
    base = open_env.unwrapped
    starts = np.array([[3.0, 2.0], [0.0, 4.0], [0.0, 0.0]])  # the last is the goal
    tr = rollout(GreedyPolicy(open_env), open_env, starts)
    np.testing.assert_array_equal(tr.starts, starts)
    np.testing.assert_array_equal(tr.lengths[:, 0], [5, 4, 0])
    assert tr.reached.all()
    # Ties go north first: N N N W W, then the terminal zero.
    seqs = tr.sequences()
    n, w, z = [-1.0, 0.0], [0.0, -1.0], [0.0, 0.0]
    np.testing.assert_array_equal(seqs[0], [n, n, n, w, w, z])
    np.testing.assert_array_equal(seqs[1], [w, w, w, w, z])
    np.testing.assert_array_equal(seqs[2], [z])  # the goal's own trajectory
    np.testing.assert_array_equal(tr.poses[0][0][[0, -1]], [[3, 2], [0, 0]])
    assert tr.poses[0][0].shape == (6, 2)
    np.testing.assert_allclose(tr.returns[:, 0], [1, 1, 0])
    np.testing.assert_allclose(tr.scores[:, 0], [0.9**4, 0.9**3, 0.0])
    assert tr.score_discount == base.score_discount == 0.9
    assert tr.actions[0][0].tolist() == [0, 0, 0, 3, 3]


def test_a_policy_that_never_arrives_is_kept_and_flagged(open_env):
    starts = np.array([[5.0, 5.0], [9.0, 9.0]])
    tr = rollout(ConstantPolicy(2), open_env, starts, max_steps=7)  # always south
    assert not tr.reached.any()
    np.testing.assert_array_equal(tr.lengths[:, 0], [7, 7])
    np.testing.assert_array_equal(tr.poses[1][0][-1], [9, 9])  # blocked by the border
    np.testing.assert_array_equal(tr.scores, 0.0)


def test_step_cap_comes_from_the_spec_or_defaults_to_100():
    start = np.array([[5.0, 5.0]])
    short = gym.make("GridWorld-v0", layout="open", max_episode_steps=6)
    assert rollout(ConstantPolicy(2), short, start).lengths[0, 0] == 6
    assert rollout(ConstantPolicy(2), GridWorldEnv(), start).lengths[0, 0] == 100
    # The env's own time limit also ends a trajectory before a larger max_steps.
    assert rollout(ConstantPolicy(2), short, start, max_steps=50).lengths[0, 0] == 6


def test_step_cap_defaults_to_the_limit_of_an_env_that_counts_its_own_steps():
    # RovingEye is registered without max_episode_steps and truncates at its own max_steps; a
    # cap of 100 used to cut a max_steps=150 episode short, before the env paid its reward.
    env = gym.make("smembed.envs:RovingEye-v0", max_steps=150)
    assert env.spec.max_episode_steps is None
    policy = RandomPolicy(env.action_space, seed=0)
    tr = rollout(policy, env, n_starts=3, seed=0, deterministic=False)
    assert tr.lengths.max() > 100
    long = tr.lengths[:, 0] == 150
    assert np.all(tr.lengths[:, 0][~tr.reached[:, 0]] == 150)
    assert long.any() and np.all(tr.scores[long] > 0)  # the truncating step paid 1 - d / D
    # An explicit max_steps still wins.
    assert rollout(policy, env, n_starts=3, seed=0, max_steps=20).lengths.max() <= 20


def test_the_env_itself_is_not_stepped(open_env):
    open_env.reset(options={"start": (7, 7)})
    rollout(GreedyPolicy(open_env), open_env)
    assert tuple(open_env.unwrapped.cells[open_env.unwrapped.state]) == (7, 7)


@pytest.mark.parametrize(
    ("wrap", "obs_shape"),
    [
        (lambda e: e, ()),
        (lambda e: gym.make("GridWorld-v0", layout="open", obs_type="onehot"), (100,)),
        (ImageObservation, (10, 10, 1)),
    ],
    ids=["discrete", "onehot-box", "uint8-image"],
)
def test_observations_are_stacked_into_one_batch(open_env, wrap, obs_shape):
    env = wrap(open_env)
    policy = CountingPolicy(RandomPolicy(env.action_space, seed=0))
    tr = rollout(policy, env, max_steps=5, seed=0)
    assert tr.n_starts == 99
    assert policy.shapes[0] == (99, *obs_shape)
    assert len(policy.batch_sizes) == tr.lengths.max()


@pytest.mark.slow
@pytest.mark.parametrize("obs", ["discrete", "image"])
def test_sb3_model_rolls_out_batched(obs):
    from stable_baselines3 import PPO

    env = gym.make("GridWorld-v0", layout="open")
    if obs == "image":
        env = ImageObservation(env)
    model = PPO("MlpPolicy", env, n_steps=16, batch_size=16, seed=0, device="cpu")
    policy = CountingPolicy(model)
    tr = rollout(policy, env, max_steps=8, seed=0)
    assert tr.lengths.max() <= 8 and len(policy.batch_sizes) == tr.lengths.max()
    # Same answers as asking the model one observation at a time.
    first = np.array([tr.actions[i][0][0] for i in range(tr.n_starts) if tr.lengths[i, 0]])
    obs0, _ = env.reset(options={"start": tr.starts[0]})
    assert model.predict(obs0, deterministic=True)[0] == first[0]


@pytest.mark.slow
def test_recurrent_policy_is_asked_about_every_copy():
    sb3_contrib = pytest.importorskip("sb3_contrib")
    env = gym.make("GridWorld-v0", layout="open", obs_type="onehot")
    model = sb3_contrib.RecurrentPPO("MlpLstmPolicy", env, n_steps=16, batch_size=16, seed=0)
    policy = CountingPolicy(model)
    starts = env.unwrapped.evaluation_starts()[:12]
    tr = rollout(policy, env, starts, max_steps=6)
    assert len(policy.batch_sizes) == tr.lengths.max()
    assert set(policy.batch_sizes) == {12}


def test_samples_use_the_rollout_generator_for_reset_seeds():
    env = SlipperyActions(gym.make("GridWorld-v0", layout="open"), p=0.5)
    greedy = GreedyPolicy(env)
    starts = env.unwrapped.evaluation_starts()[40:70]
    a = rollout(greedy, env, starts, n_samples=3, seed=1)
    b = rollout(greedy, env, starts, n_samples=3, seed=1)
    c = rollout(greedy, env, starts, n_samples=3, seed=2)
    assert a.lengths.shape == (30, 3)
    np.testing.assert_array_equal(a.lengths, b.lengths)
    assert all(np.array_equal(x, y) for x, y in zip(a.actions[5], b.actions[5], strict=True))
    assert not np.array_equal(a.lengths, c.lengths)
    # The copies of one start were seeded differently: the slips differ between samples.
    assert np.any(a.lengths.min(axis=1) != a.lengths.max(axis=1))


def test_best_keeps_the_highest_scoring_sample():
    env = SlipperyActions(gym.make("GridWorld-v0", layout="open"), p=0.5)
    tr = rollout(
        GreedyPolicy(env), env, env.unwrapped.evaluation_starts()[40:70], n_samples=4, seed=0
    )
    best = tr.best()
    assert best.n_samples == 1
    np.testing.assert_array_equal(best.scores[:, 0], tr.scores.max(axis=1))
    i = int(np.argmax(tr.scores.max(axis=1) - tr.scores.min(axis=1)))
    j = int(np.argmax(tr.scores[i]))
    np.testing.assert_array_equal(best.sequences()[i][:-1], tr.motor[i][j])


def test_best_breaks_ties_by_reached_then_length_then_first_sample():
    # Per start: 0 ties on score, one unreached; 1 none reached, two shortest; 2 all reached,
    # two shortest; 3 two highest scores, equal otherwise. Sample 1 wins each time.
    scores = np.array([[0.5, 0.5, 0.4], [0.0, 0.0, 0.0], [0.3, 0.3, 0.3], [0.1, 0.2, 0.2]])
    reached = np.array([[0, 1, 1], [0, 0, 0], [1, 1, 1], [1, 1, 1]], dtype=bool)
    lengths = np.array([[3, 3, 1], [9, 7, 7], [4, 2, 2], [5, 5, 5]])
    runs = [[np.zeros((int(n), 2)) for n in row] for row in lengths]
    tr = Trajectories(
        starts=np.zeros((4, 2)),
        actions=runs,
        motor=runs,
        poses=runs,
        returns=scores,
        scores=scores,
        lengths=lengths,
        reached=reached,
        d_motor=2,
    )
    best = tr.best()
    assert all(best.motor[i][0] is runs[i][1] for i in range(4))
    np.testing.assert_array_equal(best.lengths[:, 0], [3, 7, 2, 5])


def test_a_foreign_continuous_env():
    env = PlaneEnv()
    starts = np.array([[3.0, 4.0], [-1.0, 2.0], [0.0, 0.0]])
    tr = rollout(ConstantPolicy([0.0, 0.0]), env, starts, max_steps=3)
    assert tr.d_motor == 2 and not tr.reached[:2].any() and tr.reached[2, 0]
    np.testing.assert_array_equal(tr.lengths[:, 0], [3, 3, 0])


def test_all_starts_on_the_goal():
    env = PlaneEnv()
    tr = rollout(ConstantPolicy([1.0, 0.0]), env, np.zeros((3, 2)))
    assert tr.reached.all() and tr.lengths.sum() == 0
    assert [s.shape for s in tr.sequences()] == [(1, 2)] * 3


def test_bad_input_raises(open_env):
    greedy = GreedyPolicy(open_env)
    with pytest.raises(ValueError, match="CartPoleEnv lacks motor_vectors, evaluation_starts"):
        rollout(greedy, gym.make("CartPole-v1"))
    with pytest.raises(ValueError, match="starts is empty"):
        rollout(greedy, open_env, np.zeros((0, 2)))
    with pytest.raises(ValueError, match="n_samples must be an int >= 1; got 0"):
        rollout(greedy, open_env, n_samples=0)
    with pytest.raises(ValueError, match="max_steps must be an int >= 1 or None; got 0"):
        rollout(greedy, open_env, max_steps=0)
    with pytest.raises(TypeError, match="policy must have a predict"):
        rollout(object(), open_env)
    with pytest.raises(ValueError, match="start must be a free cell"):
        rollout(greedy, gym.make("GridWorld-v0", layout="barrier"), [[4.0, 0.0]])


class _NoPose(PlaneEnv):
    def reset(self, *, seed=None, options=None):
        obs, _ = super().reset(seed=seed, options=options)
        return obs, {}


def test_missing_pose_in_info_says_so():
    with pytest.raises(ValueError, match=r"info\['pose'\] after reset"):
        rollout(ConstantPolicy([0.0, 0.0]), _NoPose(), [[1.0, 1.0], [2.0, 2.0]])


def test_random_policy():
    space = gym.spaces.Box(-1, 1, (2,), np.float32)
    p = RandomPolicy(space, seed=0)
    a, state = p.predict(np.zeros((5, 28, 28, 1)))
    assert a.shape == (5, 2) and a.dtype == np.float32 and state is None
    assert all(space.contains(x) for x in a)
    np.testing.assert_array_equal(a, RandomPolicy(space, seed=0).predict(np.zeros((5, 3)))[0])
    d = RandomPolicy(gym.spaces.Discrete(16), seed=1, observation_space=gym.spaces.Discrete(4))
    assert np.ndim(d.predict(3)[0]) == 0
    draws = d.sample(16_000)
    assert set(np.unique(draws)) == set(range(16))
    other = RandomPolicy(gym.spaces.MultiBinary(3), seed=0).predict(np.zeros((4, 1)))[0]
    assert other.shape == (4, 3) and set(np.unique(other)) <= {0, 1}
    with pytest.raises(TypeError, match="must be a gymnasium space"):
        RandomPolicy("Discrete(3)")
    with pytest.raises(ValueError, match="bounded"):
        RandomPolicy(gym.spaces.Box(-np.inf, np.inf, (2,)))


def test_policy_runs_on_one_torch_thread_and_the_setting_is_restored():
    import gymnasium as gym
    import torch

    seen = []

    class Recorder:
        def predict(self, obs, state=None, episode_start=None, deterministic=True):
            seen.append(torch.get_num_threads())
            return np.zeros(len(obs), dtype=np.int64), None

    before = torch.get_num_threads()
    torch.set_num_threads(2)
    try:
        rollout(Recorder(), gym.make("GridWorld-v0"), [[0, 0], [1, 1]], max_steps=3)
        assert seen and set(seen) == {1}
        assert torch.get_num_threads() == 2
    finally:
        torch.set_num_threads(before)
