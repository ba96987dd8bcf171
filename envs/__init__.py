"""Sensorimotor environments: ``GridWorld-v0`` and ``RovingEye-v0``.

Importing this package registers them with gymnasium; ``gym.make("envs:GridWorld-v0")`` imports it
for you.
"""

from gymnasium.envs.registration import register, registry

from envs.grid_world import Action, GridWorldEnv
from envs.layouts import LAYOUTS

__all__ = ["LAYOUTS", "Action", "GridWorldEnv"]

#: Ids this package registers, with the keyword variants the tests run ``check_env`` on.
ENV_IDS: tuple[str, ...] = ("GridWorld-v0",)

if "GridWorld-v0" not in registry:
    register(id="GridWorld-v0", entry_point="envs.grid_world:GridWorldEnv", max_episode_steps=100)
