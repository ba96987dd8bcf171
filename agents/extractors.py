"""Feature extractors for Stable-Baselines3 policies on RovingEye's eye images.

An SB3 ``MlpPolicy`` flattens the 28 x 28 eye into 784 inputs scaled to [0, 1]. Those inputs are
dominated by the eye's mean brightness, which changes little across the region of attraction,
while what tells the way to the goal is the eye's local contrast (the gradient policy is a
handful of linear filters, :mod:`envs.saliency`). :class:`PooledEyeExtractor` standardises each
eye and average-pools it: with it, PPO's 100k-step runs reached the goal from every evaluation
start in all five seeds, against 88-100 % on the raw pixels (README, "Training SB3 agents on
RovingEye"). It is part of the policy (``policy_kwargs``), so the
model acts on the environment's own observations and the environment is unchanged.
"""

from __future__ import annotations

import gymnasium as gym
import torch as th
from stable_baselines3.common.preprocessing import is_image_space_channels_first
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn

from smembed._checks import Int, Real, check

__all__ = ["PooledEyeExtractor"]


class PooledEyeExtractor(BaseFeaturesExtractor):
    """Standardise each eye image (zero mean, unit variance), then average-pool it.

    Per observation: subtract the mean over its pixels, divide by their (population) standard
    deviation (at least ``eps``; a uniform eye becomes all zeros), average over ``pool`` x ``pool``
    blocks (``ceil_mode``: a partial block at the border is averaged over its pixels) and
    flatten. No parameters are learned here; the policy's ``net_arch`` follows.

    Parameters
    ----------
    observation_space : gymnasium.spaces.Box
        An image space, ``(C, H, W)`` (SB3 transposes ``(H, W, C)`` images for the policy) or
        ``(H, W, C)``.
    pool : int, default=2
        Block size; ``1`` only standardises. A 28 x 28 eye pools to 14 x 14 = 196 features.
    eps : float, default=1e-3
        Floor of the standard deviation (inputs are in [0, 1] after SB3's image scaling).

    Examples
    --------
    >>> from agents.extractors import PooledEyeExtractor
    >>> from stable_baselines3 import PPO                                     # doctest: +SKIP
    >>> kwargs = dict(features_extractor_class=PooledEyeExtractor, net_arch=[128, 128])
    >>> PPO("MlpPolicy", "smembed.envs:RovingEye-v0", policy_kwargs=kwargs)   # doctest: +SKIP
    """

    def __init__(self, observation_space: gym.spaces.Box, pool: int = 2, eps: float = 1e-3) -> None:
        shape = getattr(observation_space, "shape", None)
        if not isinstance(observation_space, gym.spaces.Box) or shape is None or len(shape) != 3:
            raise ValueError(
                "observation_space must be an image Box of shape (C, H, W) or (H, W, C); "
                f"got {observation_space!r}."
            )
        check("pool", pool, Int(low=1))
        check("eps", eps, Real(0, low_open=True))
        channels_first = is_image_space_channels_first(observation_space)
        c, h, w = shape if channels_first else (shape[2], shape[0], shape[1])
        n_features = c * (-(-h // pool)) * (-(-w // pool))
        super().__init__(observation_space, n_features)
        self.channels_first = channels_first
        self.pool = pool
        self.eps = float(eps)
        self.net = nn.Sequential(nn.AvgPool2d(pool, ceil_mode=True), nn.Flatten())

    def forward(self, observations: th.Tensor) -> th.Tensor:
        """Features of a batch, shape ``(n, features_dim)``.

        Parameters
        ----------
        observations : Tensor of shape (n, C, H, W) (or (n, H, W, C), as the space)
        """
        x = observations.float()
        if not self.channels_first:
            x = x.permute(0, 3, 1, 2)
        flat = x.flatten(1)
        centred = flat - flat.mean(dim=1, keepdim=True)
        # by hand: Tensor.std over a row is 6x slower on one CPU thread (SAC calls this a lot)
        std = (centred * centred).mean(dim=1, keepdim=True).sqrt().clamp_min(self.eps)
        out: th.Tensor = self.net((centred / std).view_as(x))
        return out

    def extra_repr(self) -> str:
        """Shown in ``print(model.policy)``."""
        return f"pool={self.pool}, eps={self.eps}"
