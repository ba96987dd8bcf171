"""Null models: policies that know nothing about the task, to measure the embedding against.

A measure of "how much geometry a policy knows" has to score a policy that knows nothing
below one that knows the task. The random walk is one such policy, but not the hardest to
beat: a deterministic policy whose action is a *smooth function of the observation* gives
nearby starts alike action sequences whatever it knows about the goal, and where the
observation holds the pose (the PointMaze's ``observation`` and ``achieved_goal``) DTW then
recovers the start positions from an echo of the pose (issue 33). :class:`PoseEchoPolicy` is
that echo, made on purpose: a fixed random smooth map from the observation to an action.

The other null model of ``results/null-models/DECLARED.md`` needs no class: a learner's freshly
built model (its checkpoint 0, measured before any update).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt

__all__ = ["PoseEchoPolicy"]

#: Observation spaces :class:`PoseEchoPolicy` flattens (and ``Dict``/``Tuple`` of them).
OBSERVATION_SPACES = ("Box", "Discrete", "MultiBinary", "MultiDiscrete", "Dict", "Tuple")


class PoseEchoPolicy:
    """A fixed random smooth map from the observation to an action: the *pose echo* null model.

    A two-layer tanh network whose weights are drawn once from the policy's own generator and
    never trained: ``h = tanh(W1 x + b1)``, ``z = W2 h + b2``, with Glorot-uniform weights
    (Glorot and Bengio 2010: uniform in ``[-a, a]``, ``a = sqrt(6 / (fan_in + fan_out))``) and
    zero biases. The action is ``z`` squashed into the action space: for a ``Box``,
    ``low + (tanh(z) + 1) / 2 * (high - low)``; for a ``Discrete``, ``start + argmax(z)``.

    It is for measuring, as a reference: a policy that **knows no goal and reads no ground
    truth** (no pose, no ``info``, no reward; nothing but the observation the learners get),
    yet acts as a smooth function of what it sees, as a freshly initialised network does. A
    measure that scores it as well as the oracle cannot credit knowledge of the task on that
    world (``results/null-models/``). Several seeds give several draws of the echo.

    The input ``x`` is the observation flattened as :func:`gymnasium.spaces.flatten` does it
    (``Dict`` entries in the space's key order, ``Discrete`` one-hot, ``MultiDiscrete``
    concatenated one-hots, ``Box`` raveled), in float64, with one change that makes it the
    observation **as an SB3 learner sees it**: a ``Box`` that SB3 treats as an image
    (:func:`stable_baselines3.common.preprocessing.is_image_space`, uint8 in [0, 255]) is
    divided by 255, as SB3's policies do (``normalize_images=True``).

    Parameters
    ----------
    observation_space : gymnasium.spaces.Space
        A ``Box``, ``Discrete``, ``MultiBinary``, ``MultiDiscrete``, or a ``Dict`` or
        ``Tuple`` of them.
    action_space : gymnasium.spaces.Box or gymnasium.spaces.Discrete
        A bounded ``Box`` or a ``Discrete``.
    seed : int, optional
        Seeds the policy's generator, which draws the weights (the same seed, the same map).
    hidden : int, default=64
        Width of the hidden layer (the learners' maze networks are 64 wide).

    Attributes
    ----------
    n_inputs : int
        Length of the flattened observation (:func:`gymnasium.spaces.flatdim`).
    w1 : ndarray of shape (hidden, n_inputs)
    b1 : ndarray of shape (hidden,)
    w2 : ndarray of shape (n_outputs, hidden)
        ``n_outputs`` is the ``Box``'s size or the ``Discrete``'s ``n``.
    b2 : ndarray of shape (n_outputs,)

    Raises
    ------
    TypeError
        An observation or action space of an unsupported kind, naming it.
    ValueError
        An unbounded ``Box`` action space, or ``hidden`` not an int >= 1.

    Examples
    --------
    >>> import gymnasium as gym
    >>> from smembed.embedding.nulls import PoseEchoPolicy
    >>> obs_space = gym.spaces.Box(-1.0, 1.0, (4,))
    >>> echo = PoseEchoPolicy(obs_space, gym.spaces.Box(-1.0, 1.0, (2,)), seed=0)
    >>> actions, _ = echo.predict(np.zeros((3, 4)))
    >>> actions.shape
    (3, 2)
    """

    def __init__(
        self, observation_space: Any, action_space: Any, seed: int | None = None, hidden: int = 64
    ) -> None:
        from gymnasium import spaces

        _check_observation_space(observation_space)
        if isinstance(action_space, spaces.Box):
            if not action_space.is_bounded("both"):
                raise ValueError(f"action_space must be a bounded Box; got {action_space}.")
            n_outputs = int(np.prod(action_space.shape))
        elif isinstance(action_space, spaces.Discrete):
            n_outputs = int(action_space.n)
        else:
            raise TypeError(
                f"action_space must be a gymnasium Box or Discrete space; got {action_space!r}."
            )
        if isinstance(hidden, bool) or not isinstance(hidden, (int, np.integer)) or hidden < 1:
            raise ValueError(f"hidden must be an int >= 1; got {hidden!r}.")
        self.observation_space = observation_space
        self.action_space = action_space
        self.hidden = int(hidden)
        self.n_inputs = int(spaces.flatdim(observation_space))
        self._rng = np.random.default_rng(seed)
        self.w1 = _glorot(self._rng, self.n_inputs, self.hidden)
        self.b1 = np.zeros(self.hidden)
        self.w2 = _glorot(self._rng, self.hidden, n_outputs)
        self.b2 = np.zeros(n_outputs)

    def flatten(self, observation: Any) -> npt.NDArray[np.float64]:
        """Return a batch of observations as the network's input, shape ``(n, n_inputs)``.

        A single observation (the space's own shape) is a batch of one.
        """
        n, _ = _batch_size(self.observation_space, observation)
        return _flatten(self.observation_space, observation, n)

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = False,
    ) -> tuple[npt.NDArray[Any], None]:
        """Return the action of every observation of the batch, as SB3's ``predict`` does.

        Parameters
        ----------
        observation : ndarray or dict of ndarray
            A batch (first axis) of observations of ``observation_space``, or a single one,
            which gets a single action back.
        state, episode_start
            Ignored (no recurrent state).
        deterministic : bool, default=False
            Ignored: the map is deterministic.

        Returns
        -------
        actions : ndarray of shape (n, *action_space.shape)
            Within the action space: ``Box`` actions in its dtype, ``Discrete`` ones as int64.
        state : None
        """
        from gymnasium import spaces

        n, single = _batch_size(self.observation_space, observation)
        x = _flatten(self.observation_space, observation, n)
        z = np.tanh(x @ self.w1.T + self.b1) @ self.w2.T + self.b2
        space = self.action_space
        actions: npt.NDArray[Any]
        if isinstance(space, spaces.Discrete):
            actions = (int(space.start) + np.argmax(z, axis=1)).astype(np.int64)
        else:
            low = np.asarray(space.low, dtype=np.float64).ravel()
            high = np.asarray(space.high, dtype=np.float64).ravel()
            a = low + (np.tanh(z) + 1.0) / 2.0 * (high - low)
            actions = np.clip(a, low, high).reshape(n, *space.shape).astype(space.dtype)
        return (actions[0] if single else actions), None

    def __repr__(self) -> str:
        return (
            f"PoseEchoPolicy({self.observation_space}, {self.action_space}, hidden={self.hidden})"
        )


def _glorot(rng: np.random.Generator, fan_in: int, fan_out: int) -> npt.NDArray[np.float64]:
    """Glorot-uniform weights of shape ``(fan_out, fan_in)``."""
    a = np.sqrt(6.0 / (fan_in + fan_out))
    return rng.uniform(-a, a, size=(fan_out, fan_in))


def _check_observation_space(space: Any, where: str = "observation_space") -> None:
    """Raise ``TypeError`` naming the (sub)space that :func:`_flatten` cannot flatten."""
    from gymnasium import spaces

    if isinstance(space, spaces.Dict):
        for key, sub in space.spaces.items():
            _check_observation_space(sub, f"{where}[{key!r}]")
        return
    if isinstance(space, spaces.Tuple):
        for i, sub in enumerate(space.spaces):
            _check_observation_space(sub, f"{where}[{i}]")
        return
    kinds = (spaces.Box, spaces.Discrete, spaces.MultiBinary, spaces.MultiDiscrete)
    if not isinstance(space, kinds):
        raise TypeError(
            f"{where} must be one of {OBSERVATION_SPACES} (PoseEchoPolicy flattens those); "
            f"got {space!r}."
        )


def _batch_size(space: Any, observation: Any) -> tuple[int, bool]:
    """Return ``(n, single)``: the batch size, and whether ``observation`` is one unbatched."""
    from gymnasium import spaces

    if isinstance(space, spaces.Dict):
        key = next(iter(space.spaces))
        return _batch_size(space.spaces[key], observation[key])
    if isinstance(space, spaces.Tuple):
        return _batch_size(space.spaces[0], observation[0])
    obs = np.asarray(observation)
    if obs.shape == tuple(space.shape):
        return 1, True
    return int(obs.shape[0]), False


def _flatten(space: Any, observation: Any, n: int) -> npt.NDArray[np.float64]:
    """Flatten a batch of ``n`` observations as ``gymnasium.spaces.flatten`` does each one.

    ``Box`` images (SB3's ``is_image_space``) are divided by 255 (the class docstring).
    """
    from gymnasium import spaces

    if isinstance(space, spaces.Dict):
        return np.hstack([_flatten(sub, observation[k], n) for k, sub in space.spaces.items()])
    if isinstance(space, spaces.Tuple):
        return np.hstack([_flatten(sub, observation[i], n) for i, sub in enumerate(space.spaces)])
    obs = np.asarray(observation).reshape(n, *space.shape)
    if isinstance(space, spaces.Discrete):
        return np.eye(int(space.n))[obs.astype(np.int64) - int(space.start)]
    if isinstance(space, spaces.MultiDiscrete):
        nvec = np.asarray(space.nvec).ravel()
        start = np.asarray(space.start).ravel()
        flat = obs.reshape(n, -1).astype(np.int64) - start
        return np.hstack([np.eye(int(k))[flat[:, j]] for j, k in enumerate(nvec)])
    x = obs.reshape(n, -1).astype(np.float64)
    if isinstance(space, spaces.Box) and _is_image(space):
        x = x / 255.0
    return x


def _is_image(space: Any) -> bool:
    """Whether SB3's policies would divide this ``Box`` by 255."""
    from stable_baselines3.common.preprocessing import is_image_space

    return bool(is_image_space(space, check_channels=False))
