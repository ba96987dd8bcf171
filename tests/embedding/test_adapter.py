import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gymnasium_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

from smembed.embedding import (
    RandomPolicy,
    SensorimotorAdapter,
    check_sensorimotor_env,
    evaluate,
    rollout,
)
from smembed.embedding.adapter import pose_change

MOVES = np.array([(0, -1), (1, 0), (0, 1), (-1, 0)], dtype=float)  # FrozenLake: L, D, R, U


def _lake(**kwargs):
    lake = gym.make("FrozenLake-v1", is_slippery=False)
    ncol = lake.unwrapped.ncol

    def set_start(e, pose):
        e.unwrapped.s = int(pose[0]) * ncol + int(pose[1])
        return int(e.unwrapped.s)

    desc = lake.unwrapped.desc
    frozen = np.argwhere((desc == b"F") | (desc == b"S")).astype(float)
    return SensorimotorAdapter(
        lake,
        pose=lambda e: divmod(int(e.unwrapped.s), ncol),
        set_start=set_start,
        motor_vectors=lambda a: MOVES[a],
        evaluation_starts=lambda n, rng: frozen,
        **kwargs,
    )


class _Oracle:
    """Shortest paths on the default 4x4 FrozenLake map (holes avoided), by BFS."""

    def __init__(self, env):
        desc = env.unwrapped.env.unwrapped.desc
        self.desc = desc
        n = desc.shape[0]
        goal = tuple(np.argwhere(desc == b"G")[0])
        self.dist = {goal: 0}
        frontier = [goal]
        while frontier:
            nxt = []
            for r, c in frontier:
                for dr, dc in MOVES.astype(int):
                    q = (r - dr, c - dc)
                    if 0 <= q[0] < n and 0 <= q[1] < n and desc[q] != b"H" and q not in self.dist:
                        self.dist[q] = self.dist[(r, c)] + 1
                        nxt.append(q)
            frontier = nxt
        self.n = n

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        out = []
        for s in np.asarray(observation).reshape(-1):
            r, c = divmod(int(s), self.n)
            best, choice = np.inf, 0
            for a, (dr, dc) in enumerate(MOVES.astype(int)):
                q = (min(max(r + dr, 0), self.n - 1), min(max(c + dc, 0), self.n - 1))
                if self.dist.get(q, np.inf) < best:
                    best, choice = self.dist[q], a
            out.append(choice)
        return np.array(out), None


def test_the_adapter_offers_the_protocol_on_unwrapped():
    env = _lake()
    assert check_sensorimotor_env(env) is env
    assert check_sensorimotor_env(gym.wrappers.RecordEpisodeStatistics(env)) is env
    with pytest.raises(ValueError, match="FrozenLakeEnv lacks motor_vectors"):
        check_sensorimotor_env(env.env)
    obs, info = env.reset(options={"start": (1, 2)})
    assert obs == 6 and tuple(info["pose"]) == (1.0, 2.0) and info["is_success"] is False
    assert not hasattr(env, "shortest_path_lengths")


def test_a_foreign_env_is_measured_through_the_adapter():
    env = _lake(score_discount=0.9)
    oracle = _Oracle(env)
    r = evaluate(oracle, env)
    assert r.success_rate == 1.0 and r.optimality is None
    np.testing.assert_allclose(
        r.trajectories.lengths[:, 0], [oracle.dist[tuple(p)] for p in r.poses.astype(int)]
    )
    tr = rollout(RandomPolicy(env.action_space, seed=0), env, max_steps=5, seed=0)
    assert tr.n_starts == 11 and not tr.reached.all()


def test_missing_pieces_are_one_error_naming_each():
    with pytest.raises(TypeError, match=r"pose \(got NoneType\); set_start \(got NoneType\)"):
        SensorimotorAdapter(
            gym.make("FrozenLake-v1"),
            motor_vectors=lambda a: MOVES[a],
            evaluation_starts=lambda n, rng: [(0, 0)],
        )
    with pytest.raises(TypeError, match=r"exactly one of motor_vectors and pose_motor \(got both"):
        SensorimotorAdapter(
            gym.make("FrozenLake-v1"),
            pose=lambda e: (0, 0),
            set_start=lambda e, p: 0,
            motor_vectors=lambda a: MOVES[a],
            pose_motor=pose_change(),
            evaluation_starts=lambda n, rng: [(0, 0)],
        )
    with pytest.raises(TypeError, match=r"motor_vectors \(got int\)"):
        SensorimotorAdapter(
            gym.make("FrozenLake-v1"),
            pose=lambda e: (0, 0),
            set_start=lambda e, p: 0,
            motor_vectors=3,
            evaluation_starts=lambda n, rng: [(0, 0)],
        )


def test_an_adapted_toy_text_env_is_made_by_id_checked_and_measured():
    gym.register("TestAdaptedLake-v0", entry_point=_lake, kwargs={"score_discount": 0.9})
    try:
        env = gym.make("TestAdaptedLake-v0")  # gym.make sets the adapter's spec
        assert env.spec.id == "TestAdaptedLake-v0" and env.unwrapped.spec.id == env.spec.id
        assert env.unwrapped.max_steps == 100  # FrozenLake's own TimeLimit, kept
        gymnasium_check_env(env, skip_render_check=True)
        sb3_check_env(gym.make("TestAdaptedLake-v0"))
        a, _ = env.reset(seed=3)
        b, _ = gym.make("TestAdaptedLake-v0").reset(seed=3)
        assert a == b
        oracle = _Oracle(env.unwrapped)
        r = evaluate(oracle, env)
        assert r.success_rate == 1.0 and r.procrustes_error < 0.5
        np.testing.assert_allclose(
            r.trajectories.lengths[:, 0], [oracle.dist[tuple(p)] for p in r.poses.astype(int)]
        )
    finally:
        del gym.registry["TestAdaptedLake-v0"]


def test_pose_change_motor_vectors_wrap_the_heading():
    motor = pose_change({2: 4})
    before = np.array([(1, 1, 0), (1, 1, 3), (1, 1, 0), (2, 5, 1)], dtype=float)
    after = np.array([(2, 1, 0), (1, 1, 0), (1, 1, 3), (2, 6, 1)], dtype=float)
    np.testing.assert_array_equal(
        motor(before, after), [(1, 0, 0), (0, 0, 1), (0, 0, -1), (0, 1, 0)]
    )
    with pytest.raises(ValueError, match="periods must map pose components"):
        pose_change({2: 0})


class _Straight:
    """CliffWalking: down to row 2, right to the last column, then down onto the goal."""

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        out = []
        for s in np.asarray(observation).reshape(-1):
            r, c = divmod(int(s), 12)
            out.append(2 if r < 2 or c == 11 else 1)
        return np.array(out), None


def _cliff(**kwargs):
    moves = np.array([(-1, 0), (0, 1), (1, 0), (0, -1)])

    def set_start(e, pose):
        e.unwrapped.s = int(pose[0]) * 12 + int(pose[1])
        return int(e.unwrapped.s)

    return SensorimotorAdapter(
        gym.make("CliffWalking-v1"),
        pose=lambda e: divmod(int(e.unwrapped.s), 12),
        set_start=set_start,
        motor_vectors=lambda a: moves[a],
        evaluation_starts=lambda n, rng: [(r, c) for r in range(3) for c in range(0, 12, 3)],
        **kwargs,
    )


def test_a_guessed_success_rule_is_flagged_not_silent():
    # CliffWalking's goal pays -1: the default rule counts no success although every start ends
    # on the goal. The report must say the rate is a guess.
    guessed = evaluate(_Straight(), _cliff())
    assert _cliff().guesses_success and guessed.success_rate == 0.0
    assert any("success is guessed" in w for w in guessed.warnings)
    told = evaluate(_Straight(), _cliff(is_success=lambda e, o, r, term, info: term))
    assert told.success_rate == 1.0 and not _cliff(is_success=lambda *a: True).guesses_success
    assert not any("guessed" in w for w in told.warnings)
