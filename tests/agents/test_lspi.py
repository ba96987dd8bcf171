import glob
import os

import gymnasium as gym
import numpy as np
import pytest
import scipy.sparse as sp
from gymnasium import spaces
from stable_baselines3.common.callbacks import BaseCallback, CheckpointCallback
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.logger import configure

from smembed import envs  # noqa: F401  (registers GridWorld-v0)
from smembed.agents import LSPI, LinearQPolicy, RBFFeatures, Samples, TabularFeatures
from smembed.agents.lspi import greedy_actions

GAMMA = 0.9
SMALL = (  # 3 x 4 with a wall: 11 states, the goal in a corner
    "G..#",
    "....",
    "#...",
)


def open_layout(n):
    return ["G" + "." * (n - 1)] + ["." * n] * (n - 1)


def make(layout="open", **kw):
    return gym.make("GridWorld-v0", layout=layout, **kw)


def reward_table(u):
    nxt = u.next_state
    return nxt, (nxt == u.goal_state).astype(float)


def exact_q_of_policy(u, pi, gamma=GAMMA):
    """Q^pi of a deterministic policy (array of actions per state), by a dense linear solve."""
    nxt, r = reward_table(u)
    s_count, a_count = nxt.shape
    k = s_count * a_count
    a_mat = np.eye(k)
    for s in range(s_count):
        for a in range(a_count):
            s2 = nxt[s, a]
            if s2 != u.goal_state:
                a_mat[s * a_count + a, s2 * a_count + pi[s2]] -= gamma
    return np.linalg.solve(a_mat, r.reshape(-1)).reshape(s_count, a_count)


def optimal_q(u, gamma=GAMMA):
    nxt, r = reward_table(u)
    q = np.zeros(nxt.shape)
    live = nxt != u.goal_state
    for _ in range(2000):
        q = r + gamma * live * q.max(axis=1)[nxt]
    return q


def path_lengths(model, u, cap=None):
    """Steps to the goal from every evaluation start under the model's greedy policy."""
    s = np.array([u.state_of(p) for p in u.evaluation_starts()])
    steps = np.zeros(len(s), dtype=int)
    done = s == u.goal_state
    for _ in range(cap or 4 * u.n_states):
        if done.all():
            break
        a, _ = model.predict(s[~done], deterministic=True)
        s[~done] = u.next_state[s[~done], a]
        steps[~done] += 1
        done = s == u.goal_state
    steps[~done] = -1
    return steps, u.distance_to_goal[[u.state_of(p) for p in u.evaluation_starts()]]


class Recorder(BaseCallback):
    def __init__(self, stop_after=None):
        super().__init__()
        self.steps, self.iterations, self.stop_after = [], [], stop_after

    def _on_step(self):
        self.steps.append(self.model.num_timesteps)
        self.iterations.append(self.locals["iteration"])
        return self.stop_after is None or len(self.steps) < self.stop_after


# -- LSTDQ correctness -------------------------------------------------------------------------
def test_lstdq_matches_the_dense_formula():
    """One LSTDQ solve equals A^-1 b built sample by sample (ridge I + sum phi (phi - g phi')^T)."""
    model = LSPI("LinearQPolicy", make(SMALL), max_iterations=1, ridge=0.5, seed=3)
    pi0 = model.policy.greedy(np.arange(model.basis.n_states))  # the zero-weight policy
    model.learn(300)
    smp, basis = model.samples, model.basis
    phi = basis.features(smp.observations, smp.actions).toarray()
    phi_next = basis.features(smp.next_observations, pi0[smp.next_observations]).toarray()
    phi_next[smp.terminated] = 0
    a_mat = 0.5 * np.eye(basis.n_features) + phi.T @ (phi - GAMMA * phi_next)
    expected = np.linalg.solve(a_mat, phi.T @ smp.rewards)
    np.testing.assert_allclose(model.policy.w, expected, rtol=1e-10, atol=1e-12)
    assert len(set(smp.observations.tolist())) > 3  # the samples are varied


def test_first_iteration_is_exact_policy_evaluation():
    model = LSPI("LinearQPolicy", make(SMALL), max_iterations=1, ridge=1e-10, seed=0)
    u = model.env.envs[0].unwrapped
    pi0 = model.policy.greedy(np.arange(u.n_states))
    model.learn(4000)
    smp = model.samples
    pairs = set(zip(smp.observations.tolist(), smp.actions.tolist(), strict=True))
    assert len(pairs) == (u.n_states - 1) * 4  # every non-goal pair was sampled
    q = model.policy.q_values(np.arange(u.n_states))
    live = np.arange(u.n_states) != u.goal_state
    np.testing.assert_allclose(q[live], exact_q_of_policy(u, pi0)[live], rtol=1e-8, atol=1e-10)


@pytest.mark.parametrize("ridge,rtol", [(1e-10, 1e-8), (1e-3, 1e-3)])
def test_converged_q_equals_value_iteration(ridge, rtol):
    model = LSPI("LinearQPolicy", make(SMALL), ridge=ridge, seed=1).learn(4000)
    u = model.env.envs[0].unwrapped
    assert model.converged
    q = model.policy.q_values(np.arange(u.n_states))
    live = np.arange(u.n_states) != u.goal_state
    np.testing.assert_allclose(q[live], optimal_q(u)[live], rtol=rtol)


# -- optimal policies on the layouts -----------------------------------------------------------
#: layout -> (samples, most iterations LSPI may take); the README quotes these numbers.
LAYOUT_CASES = {
    "open": (20_000, 12),
    "barrier": (20_000, 16),
    "four-rooms": (20_000, 18),
    "u-maze": (20_000, 15),
}


@pytest.mark.parametrize("layout", sorted(LAYOUT_CASES))
def test_optimal_policy_on_layouts(layout):
    n, bound = LAYOUT_CASES[layout]
    rec = Recorder()
    model = LSPI("LinearQPolicy", make(layout), seed=0).learn(n, callback=rec)
    steps, shortest = path_lengths(model, model.env.envs[0].unwrapped)
    np.testing.assert_array_equal(steps, shortest)
    assert model.converged and len(rec.steps) <= bound


def test_optimal_policy_with_eight_actions():
    model = LSPI("LinearQPolicy", make("four-rooms", n_actions=8), seed=0).learn(40_000)
    steps, shortest = path_lengths(model, model.env.envs[0].unwrapped)
    np.testing.assert_array_equal(steps, shortest)


@pytest.mark.slow
def test_optimal_policy_on_a_large_open_grid():
    """40 x 40 (1600 states): gamma 0.9 puts far values near 0.9 ** 77; the stopping rule copes."""
    rec = Recorder()
    model = LSPI("LinearQPolicy", make(open_layout(40)), seed=0).learn(60_000, callback=rec)
    steps, shortest = path_lengths(model, model.env.envs[0].unwrapped)
    np.testing.assert_array_equal(steps, shortest)
    assert model.converged and len(rec.steps) <= 35


def test_onehot_observations_match_index_observations():
    a = LSPI("LinearQPolicy", make("barrier"), seed=5).learn(5000)
    b = LSPI("LinearQPolicy", make("barrier", obs_type="onehot"), seed=5).learn(5000)
    np.testing.assert_array_equal(a.policy.w, b.policy.w)
    onehot = np.eye(a.basis.n_states, dtype=np.float32)
    np.testing.assert_array_equal(a.predict(np.arange(a.basis.n_states))[0], b.predict(onehot)[0])


def test_random_walk_sampling_reaches_the_optimum():
    model = LSPI("LinearQPolicy", make("open"), sampling="random-walk", seed=0).learn(30_000)
    assert not model.samples.terminated.all() and model.samples.terminated.any()
    steps, shortest = path_lengths(model, model.env.envs[0].unwrapped)
    np.testing.assert_array_equal(steps, shortest)


def test_resampling_each_iteration():
    rec = Recorder()
    model = LSPI("LinearQPolicy", make("open"), resample_each_iteration=True, epsilon=0.5, seed=0)
    model.learn(5000, callback=rec)
    first = model.samples
    assert len(rec.steps) >= 2
    steps, shortest = path_lengths(model, model.env.envs[0].unwrapped)
    np.testing.assert_array_equal(steps, shortest)
    model.learn(5000, callback=Recorder(stop_after=2))
    assert model.samples is not first


def test_do_one_update_is_one_policy_iteration():
    model = LSPI("LinearQPolicy", make("four-rooms"), seed=0, max_iterations=2).learn(3000)
    design, w = model._design, model.policy.w.copy()
    actions = model._next_actions(design, w)
    steps, updates = model.num_timesteps, model._n_updates
    new_actions, seconds = model._do_one_update(actions, 0.0, 0.0)
    assert (model.num_timesteps, model._n_updates) == (steps + 1, updates + 1)
    assert model.logger.name_to_value["time/lstdq_s"] == seconds > 0  # the time it recorded
    np.testing.assert_allclose(model.policy.w, model._lstdq(design, actions), rtol=1e-12)
    np.testing.assert_array_equal(new_actions, model._next_actions(design, model.policy.w))
    assert model.converged == bool(np.all(new_actions == actions))  # tol=0: only a fixed point


def test_each_sampling_mode_collects_its_own_kind_of_transition():
    uniform = LSPI("LinearQPolicy", make("open"), sampling="uniform", seed=0)
    samples = uniform.collect_samples(2000)
    base = uniform.env.envs[0].unwrapped
    starts = {base.state_of(p) for p in base.evaluation_starts()}
    assert set(samples.observations.reshape(-1).tolist()) <= starts  # each from a start pose
    walk = LSPI("LinearQPolicy", make("open"), sampling="random-walk", seed=0)
    samples = walk.collect_samples(2000)
    chained = samples.next_observations[:-1] == samples.observations[1:]
    breaks = np.flatnonzero(~chained.reshape(len(chained), -1).all(axis=1))
    lengths = np.diff(np.concatenate([[-1], breaks]))
    # the walk restarts only where an episode ended: at the goal, or after the 100-step limit
    assert np.all(samples.terminated[breaks] | (lengths == 100)) and samples.terminated.any()
    assert set(np.flatnonzero(samples.terminated[:-1])) <= set(breaks)


class Corridor(gym.Env):
    """x in [0, 1]; action 1 moves +0.1, action 0 moves -0.1; x >= 1 is the goal (reward 1)."""

    observation_space = spaces.Box(0.0, 1.0, (1,), np.float32)
    action_space = spaces.Discrete(2)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.x = float(self.np_random.uniform(0.0, 0.95))
        return np.array([self.x], np.float32), {}

    def step(self, action):
        self.x = min(1.0, max(0.0, self.x + (0.1 if action == 1 else -0.1)))
        done = self.x >= 1.0
        return np.array([self.x], np.float32), float(done), done, False, {}


def test_rbf_features_on_a_continuous_observation():
    env = gym.wrappers.TimeLimit(Corridor(), 50)
    rbf = RBFFeatures(env.observation_space, env.action_space, n_centers=11)
    model = LSPI("LinearQPolicy", env, features=rbf, seed=0).learn(5000)
    assert model.converged
    x = np.linspace(0, 0.95, 40, dtype=np.float32)[:, None]
    np.testing.assert_array_equal(model.predict(x)[0], 1)
    mean, _ = evaluate_policy(model, gym.wrappers.TimeLimit(Corridor(), 50), n_eval_episodes=5)
    assert mean == 1.0


def test_features_by_name_with_kwargs():
    env = gym.wrappers.TimeLimit(Corridor(), 50)
    model = LSPI("LinearQPolicy", env, features="rbf", features_kwargs={"n_centers": 4})
    assert isinstance(model.basis, RBFFeatures) and model.basis.n_features == 2 * 5


# -- SB3 integration ---------------------------------------------------------------------------
def test_callback_is_called_once_per_iteration_and_steps_are_monotone():
    rec = Recorder()
    model = LSPI("LinearQPolicy", make("open"), seed=0).learn(5000, callback=rec)
    k = len(rec.steps)
    assert k > 2
    assert rec.steps == list(range(1, k + 1)) and rec.iterations == rec.steps
    assert model.num_timesteps == k
    rec2 = Recorder()
    model.learn(5000, callback=rec2, reset_num_timesteps=False)
    assert rec2.steps[0] == k + 1


def test_callback_returning_false_stops_learning():
    rec = Recorder(stop_after=2)
    model = LSPI("LinearQPolicy", make("four-rooms"), seed=0).learn(5000, callback=rec)
    assert len(rec.steps) == 2 and model.num_timesteps == 2 and not model.converged


def test_checkpoint_callback_writes_one_file_per_iteration(tmp_path):
    rec = Recorder()
    cb = [CheckpointCallback(save_freq=1, save_path=str(tmp_path), name_prefix="lspi"), rec]
    model = LSPI("LinearQPolicy", make("open"), seed=0).learn(5000, callback=cb)
    files = sorted(glob.glob(str(tmp_path / "lspi_*_steps.zip")))
    assert len(files) == len(rec.steps) > 2
    expected = {str(tmp_path / f"lspi_{i}_steps.zip") for i in rec.steps}
    assert set(files) == expected
    last = LSPI.load(str(tmp_path / f"lspi_{rec.steps[-1]}_steps.zip"))
    np.testing.assert_array_equal(last.policy.w, model.policy.w)
    first = LSPI.load(str(tmp_path / "lspi_1_steps.zip"))
    assert not np.array_equal(first.policy.w, model.policy.w)


def test_logger_records_each_iteration(tmp_path):
    model = LSPI("LinearQPolicy", make("open"), seed=0)
    model.set_logger(configure(str(tmp_path), ["csv"]))
    rec = Recorder()
    model.learn(5000, callback=rec)
    import csv

    with open(tmp_path / "progress.csv") as f:
        rows = list(csv.DictReader(f))
    assert [int(r["train/iteration"]) for r in rows] == rec.iterations
    assert int(rows[-1]["train/policy_changes"]) == 0
    assert int(rows[0]["train/policy_changes"]) > 0
    assert float(rows[0]["train/weight_change"]) > float(rows[-1]["train/weight_change"])
    assert {"time/collect_s", "time/lstdq_s", "train/n_samples"} <= set(rows[0])


def test_tensorboard_log_and_progress_bar(tmp_path, monkeypatch):
    from stable_baselines3.common import callbacks

    bars = []

    class Bar:  # records what SB3's ProgressBarCallback tells its tqdm bar
        def __init__(self, total):
            self.total, self.n, self.closed = total, 0, False
            bars.append(self)

        def update(self, k):
            self.n += k

        def refresh(self):
            pass

        def close(self):
            self.closed = True

    monkeypatch.setattr(callbacks, "tqdm", Bar)
    model = LSPI("LinearQPolicy", make("open"), tensorboard_log=str(tmp_path), seed=0)
    rec = Recorder()
    model.learn(3000, callback=rec, progress_bar=True, tb_log_name="run")
    assert glob.glob(str(tmp_path / "run_1" / "events.out.tfevents.*"))
    # one bar over the policy iterations, advanced once per iteration, then closed
    (bar,) = bars
    assert bar.total == model.max_iterations and bar.n == len(rec.steps) >= 2 and bar.closed


def test_save_load_round_trip(tmp_path):
    model = LSPI("LinearQPolicy", make("barrier"), seed=0).learn(5000)
    path = tmp_path / "lspi.zip"
    model.save(path)
    assert os.path.getsize(path) < 200_000  # the samples are not saved
    loaded = LSPI.load(path)
    obs = np.arange(model.basis.n_states)
    np.testing.assert_array_equal(loaded.predict(obs)[0], model.predict(obs)[0])
    np.testing.assert_array_equal(loaded.policy.w, model.policy.w)
    assert loaded.gamma == model.gamma and loaded.tie_tol == model.tie_tol
    # with an env, learning continues from the loaded weights
    again = LSPI.load(path, env=make("barrier"))
    rec = Recorder()
    again.learn(5000, callback=rec)
    assert again.converged and len(rec.steps) < 5


def test_evaluate_policy_reaches_the_goal_every_time():
    model = LSPI("LinearQPolicy", make("four-rooms"), seed=0).learn(10_000)
    mean, std = evaluate_policy(model, make("four-rooms"), n_eval_episodes=20)
    assert mean == 1.0 and std == 0.0


def test_predict_shapes():
    model = LSPI("LinearQPolicy", make("open"), seed=0)
    a, state = model.predict(3)
    assert a.shape == () and state is None
    assert model.predict(np.array([3, 4, 5]))[0].shape == (3,)
    onehot = LSPI("LinearQPolicy", make("open", obs_type="onehot"), seed=0)
    obs = np.eye(100, dtype=np.float32)
    assert onehot.predict(obs[0])[0].shape == () and onehot.predict(obs[:7])[0].shape == (7,)


def test_same_seed_same_weights_and_other_seed_other_samples():
    a = LSPI("LinearQPolicy", make("four-rooms"), seed=7).learn(5000)
    b = LSPI("LinearQPolicy", make("four-rooms"), seed=7).learn(5000)
    c = LSPI("LinearQPolicy", make("four-rooms"), seed=8).learn(5000)
    np.testing.assert_array_equal(a.policy.w, b.policy.w)
    np.testing.assert_array_equal(a.policy.tie_scores.numpy(), b.policy.tie_scores.numpy())
    assert not np.array_equal(a.samples.actions, c.samples.actions)


# -- tie-breaking ------------------------------------------------------------------------------
def test_ties_follow_the_priority_and_tolerance():
    q = np.array([[1.0, 1.0, 0.5], [1.0, 1.0 - 1e-6, 0.0], [1.0, 0.9, 0.95]])
    prio = np.array([[0.0, 1.0, 5.0], [0.0, 1.0, 0.0], [0.0, 2.0, 1.0]])
    np.testing.assert_array_equal(greedy_actions(q, prio, tie_tol=0.0), [1, 0, 0])
    np.testing.assert_array_equal(greedy_actions(q, prio, tie_tol=1e-3), [1, 1, 0])
    np.testing.assert_array_equal(greedy_actions(q, prio, tie_tol=0.6), [2, 1, 1])


def test_untrained_policy_breaks_ties_by_seeded_scores():
    """All values are 0 before learning: every action is tied, the seeded scores decide."""
    a = LSPI("LinearQPolicy", make(open_layout(20)), seed=0)
    b = LSPI("LinearQPolicy", make(open_layout(20)), seed=0)
    obs = np.arange(400)
    acts = a.predict(obs)[0]
    np.testing.assert_array_equal(acts, b.predict(obs)[0])
    counts = np.bincount(acts, minlength=4)
    assert counts.min() > 60  # no action is preferred (a lowest-index rule gives 400, 0, 0, 0)


# -- errors ------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "kwargs,match",
    [
        ({"gamma": 1.5}, r"gamma must be a number in \[0, 1\]; got 1.5"),
        ({"max_iterations": 0}, "max_iterations must be an int >= 1; got 0"),
        ({"tol": -1.0}, "tol must be a number >= 0; got -1.0"),
        ({"ridge": float("nan")}, "ridge must be a number >= 0; got nan"),
        ({"epsilon": 2}, r"epsilon must be a number in \[0, 1\]; got 2"),
        ({"tie_tol": 3.0}, r"tie_tol must be a number in \[0, 1\] or None; got 3.0"),
        ({"sampling": "grid"}, "sampling must be one of 'auto', 'uniform', 'random-walk'; got"),
        ({"features": "fourier"}, r"features must be one of \['rbf', 'tabular'\]"),
    ],
)
def test_bad_hyperparameters(kwargs, match):
    with pytest.raises(ValueError, match=match):
        LSPI("LinearQPolicy", make("open"), **kwargs)


def test_bad_features_type_and_policy_name():
    with pytest.raises(TypeError, match=r"gamma must be a number in \[0, 1\]; got '0\.9'"):
        LSPI("LinearQPolicy", make("open"), gamma="0.9")
    with pytest.raises(TypeError, match="features must be a name or a BasisFunction"):
        LSPI("LinearQPolicy", make("open"), features=3)
    with pytest.raises(ValueError, match=r"policy must be one of \['LinearQPolicy'\]"):
        LSPI("MlpPolicy", make("open"))


def test_bad_total_timesteps():
    model = LSPI("LinearQPolicy", make("open"))
    with pytest.raises(ValueError, match="total_timesteps must be an int >= 1; got 0"):
        model.learn(0)
    with pytest.raises(TypeError, match="total_timesteps must be an int >= 1; got"):
        model.learn(10.5)


def test_unsupported_spaces_raise_at_construction():
    with pytest.raises(TypeError, match=r"LSPI needs a Discrete action space; got Box"):
        LSPI("LinearQPolicy", gym.make("Pendulum-v1"))
    with pytest.raises(TypeError, match=r"TabularFeatures needs a Discrete .*; got Box\("):
        LSPI("LinearQPolicy", gym.make("CartPole-v1"))
    with pytest.raises(TypeError, match=r"RBFFeatures needs a 1-D Box .*; got Discrete\(100\)"):
        LSPI("LinearQPolicy", make("open"), features="rbf")


def test_features_for_other_spaces_are_rejected():
    phi = TabularFeatures(spaces.Discrete(5), spaces.Discrete(4))
    with pytest.raises(ValueError, match="features were built for other spaces"):
        LSPI("LinearQPolicy", make("open"), features=phi)
    with pytest.raises(ValueError, match="features_kwargs applies to a named basis"):
        LSPI("LinearQPolicy", make("open"), features=phi, features_kwargs={"bias": True})


def test_uniform_sampling_needs_evaluation_starts():
    model = LSPI(
        "LinearQPolicy", gym.wrappers.TimeLimit(Corridor(), 50), features="rbf", sampling="uniform"
    )
    with pytest.raises(
        ValueError, match=r"sampling='uniform' needs env\.unwrapped\.evaluation_starts"
    ):
        model.learn(100)


def test_policy_is_a_sb3_policy():
    from stable_baselines3.common.policies import BasePolicy

    model = LSPI(LinearQPolicy, make("open"), seed=0).learn(3000)
    assert isinstance(model.policy, LinearQPolicy) and isinstance(model.policy, BasePolicy)
    # SB3's predict through the policy is the greedy action of the linear Q function
    obs = np.arange(model.basis.n_states)
    q = np.column_stack(
        [model.basis.features(obs, np.full(len(obs), a)) @ model.policy.w for a in range(4)]
    )
    actions, _ = model.predict(obs)
    np.testing.assert_array_equal(actions, model.policy.predict(obs)[0])
    best = q.max(axis=1)
    assert np.all(q[obs, actions] >= best - model.tie_tol * np.abs(best) - 1e-12)
    assert len(np.unique(actions)) > 1  # not a constant policy
    assert set(model.policy.state_dict()) == {"weights", "tie_scores"}
    with pytest.raises(ValueError, match="weights must have shape"):
        model.policy.set_weights(np.zeros(3))
    assert sp.issparse(model.basis.features(np.array([0]), [0]))


def test_the_names_of_the_single_module_still_import():
    """``agents/lspi.py`` became a package (issue 24); its former names and paths still resolve."""
    import smembed.agents.lspi as package
    from smembed.agents.lspi import buffers, lspi, lstdq, policies
    from smembed.agents.registry import algorithm_name, resolve_algorithm

    assert package.LSPI is lspi.LSPI is LSPI and package.LinearQPolicy is policies.LinearQPolicy
    assert package.Samples is buffers.Samples and package.DENSE_FRACTION is lstdq.DENSE_FRACTION
    assert {"greedy_actions", "tie_atol", "ENCODE_CHUNK", "SAMPLING_MODES"} <= set(package.__all__)
    assert resolve_algorithm("smembed.agents.lspi:LSPI") is LSPI and algorithm_name(LSPI) == "lspi"
    # A model saved before the split pickles its classes under the module's old path.
    import pickle

    for name, cls in (("LSPI", LSPI), ("LinearQPolicy", LinearQPolicy), ("Samples", Samples)):
        assert pickle.loads(f"csmembed.agents.lspi\n{name}\n.".encode()) is cls
