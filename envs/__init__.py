"""Sensorimotor environments: ``GridWorld-v0`` and ``RovingEye-v0``.

Importing this package registers them with gymnasium; ``gym.make("smembed.envs:GridWorld-v0")``
imports it for you.
"""

from gymnasium.envs.registration import register, registry

from smembed.envs.grid_world import Action, GridWorldEnv
from smembed.envs.layouts import LAYOUTS
from smembed.envs.roving_eye import EyeAction, RovingEyeEnv, default_image, load_image
from smembed.envs.wrappers import PoseObservation, StepCost

__all__ = [
    "LAYOUTS",
    "Action",
    "EyeAction",
    "GridWorldEnv",
    "PoseObservation",
    "RovingEyeEnv",
    "StepCost",
    "default_image",
    "load_image",
]

#: Ids this package registers, with the keyword variants the tests run ``check_env`` on.
ENV_IDS: tuple[str, ...] = ("GridWorld-v0", "RovingEye-v0", "RovingEyeBallistic-v0")

if "GridWorld-v0" not in registry:
    register(
        id="GridWorld-v0", entry_point="smembed.envs.grid_world:GridWorldEnv", max_episode_steps=100
    )
# RovingEye counts its own steps (max_steps=100): its last step pays the distance reward, which a
# TimeLimit wrapper could not do, so it is registered without max_episode_steps.
if "RovingEye-v0" not in registry:
    register(id="RovingEye-v0", entry_point="smembed.envs.roving_eye:RovingEyeEnv")
if "RovingEyeBallistic-v0" not in registry:
    register(
        id="RovingEyeBallistic-v0",
        entry_point="smembed.envs.roving_eye:RovingEyeEnv",
        kwargs={"action_type": "continuous", "ballistic": True},
    )
