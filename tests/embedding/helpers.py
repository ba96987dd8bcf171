"""Policies and small environments shared by the embedding tests (tests may import envs)."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces


class GreedyPolicy:
    """BFS-greedy on a GridWorld: the action whose next state is closest to the goal.

    Ties go to the lowest action index (N, E, S, W order), so on the open layout with the goal
    in the top-left corner every path is N...N W...W.
    """

    def __init__(self, env: Any) -> None:
        base = env.unwrapped
        self.cost = base.distance_to_goal[base.next_state]  # (n_states, n_actions)

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs = np.asarray(observation).reshape(-1).astype(np.int64)
        return np.argmin(self.cost[obs], axis=1), None


class ConstantPolicy:
    """Always the same action."""

    def __init__(self, action: Any) -> None:
        self.action = np.asarray(action)

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        n = len(observation)
        return np.repeat(self.action[None], n, axis=0), None


class CountingPolicy:
    """Wraps a policy and records the batch size of every predict call."""

    def __init__(self, policy: Any) -> None:
        self.policy = policy
        self.batch_sizes: list[int] = []
        self.shapes: list[tuple[int, ...]] = []

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs = np.asarray(observation)
        self.batch_sizes.append(len(obs))
        self.shapes.append(obs.shape)
        return self.policy.predict(
            observation, state=state, episode_start=episode_start, deterministic=deterministic
        )


class PlaneEnv(gym.Env):
    """A foreign continuous env offering the protocol: jump by the action; goal at the origin.

    Observation is the position (fine for a test); motor vector = the action itself.
    """

    score_discount = 0.5

    def __init__(self, noise: float = 0.0) -> None:
        self.observation_space = spaces.Box(-20.0, 20.0, (2,), np.float64)
        self.action_space = spaces.Box(-20.0, 20.0, (2,), np.float64)
        self.noise = noise
        self.pos = np.zeros(2)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        start = None if options is None else options.get("start")
        self.pos = (
            self.np_random.uniform(-5, 5, 2) if start is None else np.asarray(start, float).copy()
        )
        return self.pos.copy(), {"pose": self.pos.copy(), "is_success": self._at_goal()}

    def _at_goal(self) -> bool:
        return bool(np.linalg.norm(self.pos) < 0.5)

    def step(self, action):
        self.pos = self.pos + np.asarray(action, float) + self.noise * self.np_random.normal(size=2)
        done = self._at_goal()
        return (
            self.pos.copy(),
            float(done),
            done,
            False,
            {"pose": self.pos.copy(), "is_success": done},
        )

    def motor_vectors(self, actions):
        return np.asarray(actions, dtype=np.float64).reshape(-1, 2)

    def evaluation_starts(self, n=None, rng=None):
        rng = self.np_random if rng is None else rng
        return rng.uniform(-5, 5, (10 if n is None else n, 2))


class BallisticPolicy:
    """On PlaneEnv: one jump straight to the origin (the observation is the position)."""

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        return -np.asarray(observation, dtype=np.float64), None


class SlipperyActions(gym.ActionWrapper):
    """With probability ``p`` the action is replaced by a random one, drawn from the base env's
    ``np_random`` (so ``reset(seed=...)`` seeds it)."""

    def __init__(self, env: gym.Env, p: float = 0.5) -> None:
        super().__init__(env)
        self.p = p

    def action(self, action):
        rng = self.env.unwrapped.np_random
        if rng.random() < self.p:
            return int(rng.integers(self.action_space.n))
        return action


class ImageObservation(gym.ObservationWrapper):
    """GridWorld observation as a uint8 image of shape (rows, cols, 1): the agent's pixel is 255."""

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        self.shape = env.unwrapped.free.shape
        self.observation_space = spaces.Box(0, 255, (*self.shape, 1), np.uint8)

    def observation(self, observation):
        img = np.zeros((*self.shape, 1), dtype=np.uint8)
        r, c = self.env.unwrapped.cells[int(observation)]
        img[r, c, 0] = 255
        return img
