import gymnasium as gym
import numpy as np
import pytest
from sklearn.exceptions import NotFittedError

from smembed.agents import (
    BallisticPolicy,
    EpsilonGradientPolicy,
    GradientPolicy,
    HandCodedOraclePolicy,
)
from smembed.embedding import RandomPolicy
from smembed.embedding import rollout as embedding_rollout
from smembed.envs import PoseObservation
from smembed.envs.roving_eye import gradient_rollout


def rollout(env, policy, starts, deterministic=False):
    """Score (sum_t score_discount**t r_t), number of steps and success from each start.

    The one rollout loop (``smembed.embedding.rollout``: batched, one predict per time step).
    """
    trajectories = embedding_rollout(policy, env, starts, deterministic=deterministic, seed=0)
    return trajectories.scores[:, 0], trajectories.lengths[:, 0], trajectories.reached[:, 0]


@pytest.fixture(scope="module")
def env():
    # starts the 16-way gradient policy finishes from (the default, uniform over the region,
    # includes some it bounces forever from: docs/roving-eye.md)
    return gym.make("RovingEye-v0", eval_starts="gradient-reachable")


@pytest.fixture(scope="module")
def starts(env):
    return env.unwrapped.evaluation_starts(rng=np.random.default_rng(0))


@pytest.fixture(scope="module")
def gradient_result(env, starts):
    return rollout(env, GradientPolicy(env), starts)


def test_gradient_policy_reaches_the_goal_from_every_gradient_reachable_start(
    env, starts, gradient_result
):
    score, steps, success = gradient_result
    assert success.all()
    # the same number of moves as the vectorised gradient rollout that chose the starts
    base = env.unwrapped
    expected = gradient_rollout(
        base.scene, starts, base.step_size, base.goal, base.goal_radius, base.max_steps
    )
    np.testing.assert_array_equal(steps, expected)
    # score = gamma**(T - 1) * (1 - d_T / D), with d_T <= goal_radius
    top = base.score_discount ** (steps - 1.0)
    assert np.all(score <= top) and np.all(score >= top * (1 - base.goal_radius / base.diagonal))


def test_gradient_policy_is_perceptual(env):
    # the same eye gives the same action wherever it came from; here: a shifted copy of the image
    obs, _ = env.reset(options={"start": (120, 100)})
    policy = GradientPolicy(env)
    a, state = policy.predict(obs)  # a single observation gives a single action
    assert state is None and np.ndim(a) == 0
    assert a == env.unwrapped.gradient_directions(obs[None])[0]
    flipped = obs[:, ::-1]  # mirror the eye left-right: east and west swap
    mirror = {k: (16 - k) % 16 for k in range(16)}
    assert policy.predict(flipped[None])[0][0] == mirror[int(a)]


def test_hand_coded_oracle_scores_higher_than_gradient(env, starts, gradient_result):
    oracle_env = PoseObservation(gym.make("RovingEye-v0"))
    score, steps, success = rollout(oracle_env, HandCodedOraclePolicy(env), starts)
    assert success.all()
    g_score, g_steps, _ = gradient_result
    assert score.mean() > g_score.mean()
    assert np.all(steps <= g_steps)  # greedy straight lines are never longer than the ascent
    # lower bound: no path is shorter than (distance - goal_radius) / step_size moves
    d = env.unwrapped.distances_to_goal(starts)
    assert np.all(steps >= np.ceil((d - env.unwrapped.goal_radius) / env.unwrapped.step_size))


def test_oracle_needs_poses(env):
    obs, _ = env.reset(seed=0)
    with pytest.raises(ValueError, match=r"wrap the env with envs\.PoseObservation"):
        HandCodedOraclePolicy(env).predict(obs[None])
    with pytest.raises(TypeError, match="needs a RovingEye environment"):
        HandCodedOraclePolicy(gym.make("FrozenLake-v1"))


def test_epsilon_gradient(env, starts, gradient_result):
    eye = np.stack([env.reset(options={"start": s})[0] for s in starts])
    greedy = GradientPolicy(env).predict(eye)[0]
    policy = EpsilonGradientPolicy(env, epsilon=0.3, seed=0)
    np.testing.assert_array_equal(policy.predict(eye, deterministic=True)[0], greedy)
    many = np.concatenate([policy.predict(eye)[0] != greedy for _ in range(100)])
    assert many.mean() == pytest.approx(0.3 * 15 / 16, abs=0.02)  # a random action can be greedy
    a1 = EpsilonGradientPolicy(env, seed=5).predict(eye)[0]
    a2 = EpsilonGradientPolicy(env, seed=5).predict(eye)[0]
    np.testing.assert_array_equal(a1, a2)
    # the paper keeps the best of several sampled trajectories: that beats the plain gradient
    eps = EpsilonGradientPolicy(env, seed=1)
    best = np.max([rollout(env, eps, starts[:40])[0] for _ in range(8)], axis=0)
    assert best.mean() > gradient_result[0][:40].mean()
    with pytest.raises(ValueError, match=r"epsilon must be a number in \[0, 1\]"):
        EpsilonGradientPolicy(env, epsilon=1.5)


def test_continuous_gradient_and_oracle():
    cont = gym.make("RovingEye-v0", action_type="continuous")
    starts = cont.unwrapped.evaluation_starts(n=30, rng=np.random.default_rng(3))
    g_score, _, g_ok = rollout(cont, GradientPolicy(cont), starts)
    assert g_ok.mean() > 0.9
    o_score, _, o_ok = rollout(PoseObservation(cont), HandCodedOraclePolicy(cont), starts)
    assert o_ok.all() and o_score.mean() > g_score.mean()


class _NoInfo(gym.Wrapper):
    """Hide every info key: a policy that learns from rewards only does not notice."""

    def reset(self, **kwargs):
        obs, _ = self.env.reset(**kwargs)
        return obs, {}

    def step(self, action):
        obs, r, term, trunc, _ = self.env.step(action)
        return obs, r, term, trunc, {}


@pytest.mark.slow
def test_ballistic_policy_learns_from_rewards_and_beats_random():
    ball = gym.make("RovingEyeBallistic-v0")
    rng = np.random.default_rng(0)
    base = ball.unwrapped
    train = base.evaluation_starts(n=120, rng=rng)
    test = base.evaluation_starts(n=40, rng=np.random.default_rng(1))
    policy = BallisticPolicy(_NoInfo(ball), seed=0).fit(train)
    assert policy.n_episodes_ == 120 * 8 * 64
    assert policy.rewards_.min() > 0.995  # every training start: a jump within ~2 px of the goal
    on_train = rollout(ball, policy, train[:20])[0]
    np.testing.assert_allclose(on_train, policy.rewards_[:20], rtol=1e-6)
    learned = rollout(ball, policy, test)[0]
    random = rollout(ball, RandomPolicy(ball.action_space, seed=0), test)[0]
    assert learned.mean() > random.mean() + 0.1
    oracle = rollout(PoseObservation(ball), HandCodedOraclePolicy(ball), test)[0]
    assert oracle.mean() >= learned.mean()


def test_ballistic_policy_errors(env):
    with pytest.raises(ValueError, match="needs a ballistic environment"):
        BallisticPolicy(env)
    ball = gym.make("RovingEyeBallistic-v0")
    with pytest.raises(NotFittedError, match="call fit"):
        BallisticPolicy(ball).predict(np.zeros((1, 28, 28, 1), np.uint8))
    with pytest.raises(ValueError, match="n_samples must be an int >= 2"):
        BallisticPolicy(ball, n_samples=1)
    with pytest.raises(ValueError, match=r"starts must have shape \(n, 2\)"):
        BallisticPolicy(ball).fit(np.zeros((3, 3)))


@pytest.mark.slow
def test_better_scripted_policies_embed_with_lower_error(env, starts):
    # the paper's RovingEye claim (Table I): as the score rises, the Procrustes error falls
    from smembed.embedding import evaluate, evaluate_ballistic

    few = starts[::2]
    gradient = evaluate(GradientPolicy(env), env, few)
    oracle = evaluate(HandCodedOraclePolicy(env), PoseObservation(env), few)
    ball = gym.make("RovingEyeBallistic-v0")
    ballistic = evaluate_ballistic(BallisticPolicy(ball, seed=0).fit(few), ball, few)
    reports = [gradient, oracle, ballistic]
    assert [r.success_rate for r in reports] == [1.0, 1.0, 1.0]
    scores = [r.mean_score for r in reports]
    errors = [r.procrustes_error for r in reports]
    assert scores == sorted(scores) and errors == sorted(errors, reverse=True)
    assert ballistic.procrustes_error < 1e-3  # jumps fit on these starts are their coordinates


def test_shortest_path_oracle_reaches_every_start_on_a_shortest_path():
    from smembed.agents import ShortestPathOraclePolicy
    from smembed.embedding import evaluate

    layout = ["..#...", "..#.#.", "....#G", "###...", "......"]  # a made-up maze
    for n_actions in (4, 8):
        env = gym.make("GridWorld-v0", layout=layout, n_actions=n_actions)
        report = evaluate(ShortestPathOraclePolicy(env), PoseObservation(env))
        assert report.success_rate == 1.0 and report.optimality == 1.0
    with pytest.raises(TypeError, match="needs a GridWorld"):
        ShortestPathOraclePolicy(gym.make("CartPole-v1"))
    with pytest.raises(ValueError, match="wrap the env with"):
        ShortestPathOraclePolicy(env).predict(np.zeros((3, 5)))


def test_shortest_path_oracle_with_random_tie_breaks_stays_optimal_and_differs_by_seed():
    from smembed.agents import ShortestPathOraclePolicy
    from smembed.embedding import evaluate

    env = gym.make("GridWorld-v0", layout=["......", "..##..", "......", ".....G"])
    base = env.unwrapped
    first = ShortestPathOraclePolicy(env)
    tables = [ShortestPathOraclePolicy(env, seed=k).actions for k in range(6)]
    # every chosen move is one step closer (optimal), whatever the seed
    d = base.distance_to_goal
    cells = np.flatnonzero(np.isfinite(d) & (d > 0))
    for t in tables:
        np.testing.assert_array_equal(d[base.next_state[cells, t[cells]]], d[cells] - 1)
    # cells with a tie get different moves under different seeds; the same seed repeats
    ties = (d[base.next_state[cells]] == d[cells, None] - 1).sum(axis=1) > 1
    assert ties.any()
    assert len({tuple(t[cells[ties]]) for t in tables}) > 1
    np.testing.assert_array_equal(ShortestPathOraclePolicy(env, seed=3).actions, tables[3])
    np.testing.assert_array_equal(first.actions[cells[~ties]], tables[0][cells[~ties]])
    report = evaluate(ShortestPathOraclePolicy(env, seed=1), PoseObservation(env))
    assert report.success_rate == 1.0 and report.optimality == 1.0


def test_hand_coded_oracle_with_jitter_still_reaches_the_goal_and_differs_by_seed(env, starts):
    oracle_env = PoseObservation(gym.make("RovingEye-v0"))
    few = starts[::3]
    plain = rollout(oracle_env, HandCodedOraclePolicy(env), few)
    assert plain[2].all()
    actions = []
    for seed in range(4):
        policy = HandCodedOraclePolicy(env, jitter=0.5, seed=seed)
        assert np.hypot(*(policy.goal - env.unwrapped.goal)) <= 0.5 * env.unwrapped.goal_radius
        _, steps, success = rollout(oracle_env, policy, few)
        assert success.all()
        assert np.abs(steps - plain[1]).max() <= 1  # near-optimal: at most one move more or less
        actions.append(policy.predict(few)[0])
    assert len({tuple(a) for a in actions}) > 1  # the draws break near-ties differently
    np.testing.assert_array_equal(
        HandCodedOraclePolicy(env, jitter=0.5, seed=2).predict(few)[0], actions[2]
    )
    with pytest.raises(ValueError, match=r"jitter must be a number in \[0, 1\)"):
        HandCodedOraclePolicy(env, jitter=1.0)
