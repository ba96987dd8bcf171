"""A plug-in algorithm: tabular Q-learning on Stable-Baselines3's ``BaseAlgorithm``.

Anything with SB3's interface can be trained by ``smembed train`` and measured by the
sensorimotor-embedding callback::

    smembed train --algo smembed.examples.tabular_q:TabularQLearning --env GridWorld-v0 -n 20000

What the callback needs from an algorithm is what every SB3 algorithm does: call
``callback.on_step()`` as it learns (here once per environment step), keep ``num_timesteps`` up
to date, and ``predict`` a batch of observations.
"""

from __future__ import annotations

from typing import Any, TypeVar

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.policies import BasePolicy

SelfTabularQ = TypeVar("SelfTabularQ", bound="TabularQLearning")


class QTablePolicy(BasePolicy):
    """Greedy policy of a Q table (a torch buffer, so SB3's ``save``/``load`` keep it)."""

    def __init__(self, observation_space: spaces.Space, action_space: spaces.Space, **kwargs: Any):
        super().__init__(observation_space, action_space, **kwargs)
        assert isinstance(observation_space, spaces.Discrete)
        assert isinstance(action_space, spaces.Discrete)
        self.register_buffer(
            "q", th.zeros(int(observation_space.n), int(action_space.n), dtype=th.float64)
        )

    def _predict(self, observation: th.Tensor, deterministic: bool = True) -> th.Tensor:
        index = observation.reshape(-1).long()  # Discrete observations arrive as state indices
        return self.q[index].argmax(dim=1)

    def forward(self, obs: th.Tensor, deterministic: bool = True) -> th.Tensor:
        """Greedy actions."""
        return self._predict(obs, deterministic)


class TabularQLearning(BaseAlgorithm):
    """Watkins' Q-learning with an epsilon-greedy behaviour policy and a table of values.

    Parameters
    ----------
    policy : str
        ``"QTablePolicy"``; SB3 and rl-baselines3-zoo always pass a policy.
    env : gymnasium.Env or VecEnv
        ``Discrete`` observations and actions.
    learning_rate : float, default=0.5
    gamma : float, default=0.95
    epsilon : float, default=0.2
        Probability of a random action while learning.
    """

    policy_aliases = {"QTablePolicy": QTablePolicy, "MlpPolicy": QTablePolicy}  # noqa: RUF012

    def __init__(
        self,
        policy: str | type[QTablePolicy],
        env: Any,
        learning_rate: float = 0.5,
        gamma: float = 0.95,
        epsilon: float = 0.2,
        tensorboard_log: str | None = None,
        verbose: int = 0,
        seed: int | None = None,
        device: str = "cpu",
        _init_setup_model: bool = True,
    ) -> None:
        super().__init__(
            policy,
            env,
            learning_rate=learning_rate,
            tensorboard_log=tensorboard_log,
            verbose=verbose,
            device=device,
            seed=seed,
            support_multi_env=True,
            supported_action_spaces=(spaces.Discrete,),
        )
        self.gamma, self.epsilon = gamma, epsilon
        self._rng = np.random.default_rng(seed)
        if _init_setup_model:
            self._setup_model()

    def _setup_model(self) -> None:
        self._setup_lr_schedule()
        self.set_random_seed(self.seed)
        self.policy = QTablePolicy(self.observation_space, self.action_space).to(self.device)

    def learn(
        self: SelfTabularQ,
        total_timesteps: int,
        callback: Any = None,
        log_interval: int = 100,
        tb_log_name: str = "TabularQ",
        reset_num_timesteps: bool = True,
        progress_bar: bool = False,
    ) -> SelfTabularQ:
        """Learn for ``total_timesteps`` environment steps, calling ``callback`` at each."""
        total_timesteps, callback = self._setup_learn(
            total_timesteps, callback, reset_num_timesteps, tb_log_name, progress_bar
        )
        callback.on_training_start(locals(), globals())
        assert self.env is not None
        q = self.policy.q.numpy()  # shares memory with the buffer
        obs = self.env.reset()
        n_envs = self.env.num_envs
        alpha = float(self.lr_schedule(1.0))
        while self.num_timesteps < total_timesteps:
            greedy = q[obs].argmax(axis=1)
            explore = self._rng.random(n_envs) < self.epsilon
            actions = np.where(explore, self._rng.integers(q.shape[1], size=n_envs), greedy)
            new_obs, rewards, dones, infos = self.env.step(actions)
            # On episode end, VecEnv returns the next episode's first obs; bootstrap from 0.
            target = rewards + self.gamma * (1.0 - dones) * q[new_obs].max(axis=1)
            truncated = np.array([i.get("TimeLimit.truncated", False) for i in infos])
            if truncated.any():
                final = np.array(
                    [i.get("terminal_observation", o) for i, o in zip(infos, new_obs, strict=True)]
                )
                target = np.where(truncated, rewards + self.gamma * q[final].max(axis=1), target)
            q[obs, actions] += alpha * (target - q[obs, actions])
            obs = new_obs
            self.num_timesteps += n_envs
            self._update_info_buffer(infos, dones)
            if not callback.on_step():
                break
        callback.on_training_end()
        return self
