"""The callback's evaluation env: the policy that was trained, seen as it was trained.

Stable-Baselines3 trains on a ``VecEnv`` of gymnasium envs, often inside ``VecEnv`` wrappers
(rl-baselines3-zoo's ``normalize: true`` is ``VecNormalize``, ``frame_stack`` is
``VecFrameStack``, and SB3 itself adds ``VecTransposeImage`` for channel-last images). The
embedding rolls the policy out on copies of one gymnasium env, so it needs

- :func:`env_from_training`: one more copy of the training env, rebuilt from its spec (id,
  keyword arguments, the wrappers gymnasium recorded; SB3's ``Monitor`` is left out, it only
  logs), so that a layout given as ``env_kwargs`` is the one measured;
- :func:`mirror_vec_wrappers`: the training env's ``VecEnv`` wrappers repeated on that gymnasium
  env, with SB3's own code (``VecNormalize.normalize_obs``, ``StackedObservations``,
  ``VecTransposeImage.transpose_image``), so that observations reach the policy exactly as in
  training;
- :func:`sync_normalization`: the ``VecNormalize`` statistics copied from the training env
  before each measurement, as ``sync_envs_normalization`` does for SB3's ``EvalCallback``;
- :func:`check_spaces`: the evaluation env's spaces against the model's, before training.
"""

from __future__ import annotations

import copy
import dataclasses
import pickle
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium import spaces

__all__ = ["check_spaces", "env_from_training", "mirror_vec_wrappers", "sync_normalization"]

#: Wrappers that only record (episode statistics) and are left out of the evaluation env.
_RECORDERS = ("stable_baselines3.common.monitor:Monitor",)


def _innermost(venv: Any) -> Any:
    from stable_baselines3.common.vec_env import VecEnvWrapper

    while isinstance(venv, VecEnvWrapper):
        venv = venv.venv
    return venv


def env_from_training(training_env: Any) -> gym.Env[Any, Any]:
    """Make one more copy of the training env's first env from its spec.

    Parameters
    ----------
    training_env : VecEnv or gymnasium.Env
        The env the model trains on (``model.get_env()``).

    Returns
    -------
    gymnasium.Env
        ``gym.make`` of the same id with the same keyword arguments, wrapped in the same
        gymnasium wrappers (``Monitor`` left out); no ``VecEnv`` wrapper (see
        :func:`mirror_vec_wrappers`).

    Raises
    ------
    ValueError
        The training env has no spec (it was not made by ``gym.make``), or one of its wrappers
        cannot be rebuilt (it records no arguments and needs some): pass ``eval_env``.
    """
    from gymnasium.envs.registration import load_env_creator
    from stable_baselines3.common.vec_env import VecEnv

    inner = _innermost(training_env)
    spec = inner.get_attr("spec", indices=[0])[0] if isinstance(inner, VecEnv) else inner.spec
    if spec is None:
        raise ValueError(
            "eval_env is None, so the callback rebuilds the training env from its spec, but the "
            "training env has none (it was not made with gym.make); pass eval_env."
        )
    env: gym.Env[Any, Any] = gym.make(dataclasses.replace(spec, additional_wrappers=()))
    for wrapper in spec.additional_wrappers:
        if wrapper.entry_point in _RECORDERS:
            continue
        cls: Any = load_env_creator(wrapper.entry_point)
        try:
            env = cls(env, **(wrapper.kwargs or {}))
        except TypeError as e:
            raise ValueError(
                f"eval_env is None, and the training env's wrapper {wrapper.name} cannot be "
                f"rebuilt from its spec ({e}); pass eval_env, an env wrapped as for training."
            ) from e
    return env


class _Shared:
    """Read-only data that the rollouts' ``copy.deepcopy`` of the env shares, not copies."""

    def __init__(self, value: Any):
        self.value = value

    def __deepcopy__(self, memo: dict[int, Any]) -> _Shared:
        return self


class _Normalize(gym.ObservationWrapper[Any, Any, Any]):
    """Observations normalised by a frozen copy of a ``VecNormalize`` (its statistics only)."""

    def __init__(self, env: gym.Env[Any, Any], vec_normalize: Any):
        super().__init__(env)
        # Pickled as VecNormalize.save does: its __getstate__ drops the venv, so what is copied
        # is the statistics, the clipping and epsilon; normalize_obs needs no venv.
        self._stats = _Shared(pickle.loads(pickle.dumps(vec_normalize)))

    @property
    def stats(self) -> Any:
        """The frozen ``VecNormalize`` (no venv) whose ``normalize_obs`` is applied."""
        return self._stats.value

    def observation(self, observation: Any) -> Any:
        """``VecNormalize.normalize_obs`` of one observation."""
        return self.stats.normalize_obs(observation)

    def observation_batch(self, observations: Any) -> Any:
        """Return ``normalize_obs`` of a batch (rows); the batched rollout applies it."""
        return self.stats.normalize_obs(observations)


def _batch(observation: Any) -> Any:
    if isinstance(observation, dict):
        return {k: np.asarray(v)[None] for k, v in observation.items()}
    return np.asarray(observation)[None]


def _unbatch(observation: Any) -> Any:
    if isinstance(observation, dict):
        return {k: v[0] for k, v in observation.items()}
    return observation[0]


class _FrameStack(gym.Wrapper[Any, Any, Any, Any]):
    """``VecFrameStack`` for one env, through SB3's ``StackedObservations``."""

    def __init__(self, env: gym.Env[Any, Any], vec_frame_stack: Any):
        from stable_baselines3.common.vec_env.stacked_observations import StackedObservations

        super().__init__(env)
        trained = vec_frame_stack.stacked_obs
        order: Any
        if isinstance(env.observation_space, spaces.Dict):
            order = {
                k: "first" if sub.channels_first else "last"
                for k, sub in trained.sub_stacked_observations.items()
            }
        else:
            order = "first" if trained.channels_first else "last"
        space: Any = env.observation_space
        self._stack = StackedObservations(1, trained.n_stack, space, order)
        self.observation_space = self._stack.stacked_observation_space

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        """Reset and start a new stack (zeros, then the first observation)."""
        obs, info = self.env.reset(seed=seed, options=options)
        return _unbatch(self._stack.reset(_batch(obs))), info

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        """Step and push the observation onto the stack."""
        obs, reward, terminated, truncated, info = self.env.step(action)
        stacked, _ = self._stack.update(_batch(obs), np.zeros(1, dtype=bool), [info])
        return _unbatch(stacked), reward, terminated, truncated, info


class _Transpose(gym.ObservationWrapper[Any, Any, Any]):
    """``VecTransposeImage`` for one env: channel-last images become channel-first."""

    def __init__(self, env: gym.Env[Any, Any], vec_transpose: Any):
        super().__init__(env)
        self.observation_space = vec_transpose.observation_space
        self.keys = list(getattr(vec_transpose, "image_space_keys", []) or [])

    def observation(self, observation: Any) -> Any:
        """Transpose the image (or the image keys of a dict observation)."""
        from stable_baselines3.common.vec_env import VecTransposeImage

        if isinstance(observation, dict):
            out = dict(observation)
            for k in self.keys:
                out[k] = VecTransposeImage.transpose_image(out[k])
            return out
        return VecTransposeImage.transpose_image(observation)

    def observation_batch(self, observations: Any) -> Any:
        """Return a batch transposed (``transpose_image`` takes one image or a batch)."""
        return self.observation(observations)


def mirror_vec_wrappers(env: gym.Env[Any, Any], training_env: Any) -> gym.Env[Any, Any]:
    """Wrap ``env`` as the training env's ``VecEnv`` wrappers wrap its envs, innermost first.

    ``VecNormalize`` (observations only, with the statistics of now; see
    :func:`sync_normalization`), ``VecFrameStack`` and ``VecTransposeImage`` are repeated;
    ``VecMonitor`` and ``VecCheckNan`` only watch and are left out.

    Raises
    ------
    ValueError
        Another ``VecEnv`` wrapper, which the callback cannot repeat: pass ``eval_env``.
    """
    from stable_baselines3.common.vec_env import (
        VecCheckNan,
        VecEnvWrapper,
        VecFrameStack,
        VecMonitor,
        VecNormalize,
        VecTransposeImage,
    )

    chain = []
    venv = training_env
    while isinstance(venv, VecEnvWrapper):
        chain.append(venv)
        venv = venv.venv
    for wrapper in reversed(chain):
        if isinstance(wrapper, VecNormalize):
            env = _Normalize(env, wrapper)
        elif isinstance(wrapper, VecFrameStack):
            env = _FrameStack(env, wrapper)
        elif isinstance(wrapper, VecTransposeImage):
            env = _Transpose(env, wrapper)
        elif not isinstance(wrapper, (VecMonitor, VecCheckNan)):
            raise ValueError(
                f"the training env is wrapped in {type(wrapper).__name__}, which the callback "
                "cannot repeat on its evaluation env (it repeats VecNormalize, VecFrameStack and "
                "VecTransposeImage); pass eval_env, an env whose observations are the model's."
            )
    return env


def sync_normalization(env: gym.Env[Any, Any], training_env: Any) -> int:
    """Copy the training env's ``VecNormalize`` statistics into ``env``'s mirrors of it.

    As ``stable_baselines3.common.vec_env.sync_envs_normalization`` does for a vectorised
    evaluation env: ``obs_rms`` is deep-copied, in wrapper order.

    Returns
    -------
    int
        How many statistics were copied.
    """
    from stable_baselines3.common.vec_env import VecEnvWrapper, VecNormalize

    trained = []
    venv = training_env
    while isinstance(venv, VecEnvWrapper):
        if isinstance(venv, VecNormalize):
            trained.append(venv)
        venv = venv.venv
    mirrors = []
    e: Any = env
    while isinstance(e, gym.Wrapper):
        if isinstance(e, _Normalize):
            mirrors.append(e)
        e = e.env
    for source, mirror in zip(trained, mirrors, strict=False):
        mirror.stats.obs_rms = copy.deepcopy(source.obs_rms)
    return min(len(trained), len(mirrors))


def check_spaces(env: gym.Env[Any, Any], model: Any) -> None:
    """Raise ``ValueError`` unless ``env``'s observation and action spaces are the model's."""
    for name in ("observation_space", "action_space"):
        ours, theirs = getattr(env, name), getattr(model, name, None)
        if theirs is not None and ours != theirs:
            raise ValueError(
                f"eval_env's {name} must be the model's {theirs}; got {ours}. Build the "
                "evaluation env as the training env (or leave eval_env=None: the callback "
                "then rebuilds it from the training env)."
            )
