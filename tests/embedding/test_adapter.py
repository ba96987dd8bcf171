import gymnasium as gym
import numpy as np
import pytest

from smembed.embedding import (
    RandomPolicy,
    SensorimotorAdapter,
    check_sensorimotor_env,
    evaluate,
    rollout,
)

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


def test_bad_callables_raise():
    with pytest.raises(TypeError, match="motor_vectors must be callable; got NoneType"):
        SensorimotorAdapter(
            gym.make("FrozenLake-v1"),
            pose=lambda e: (0, 0),
            set_start=lambda e, p: 0,
            motor_vectors=None,
            evaluation_starts=lambda n, rng: [(0, 0)],
        )
