"""sensorimotor-embedding: how much geometry does a policy know.

One import namespace for the distribution ``sensorimotor-embedding``. The repository keeps the
design's top-level folders (``envs/``, ``agents/``, ``embedding/``, ``benchmarks/``); the
installed distribution maps them to ``smembed.envs``, ``smembed.agents``, ``smembed.embedding``
and ``smembed.benchmarks`` (a setuptools ``package-dir`` mapping), so that a user's own ``envs/``
or ``agents/`` package cannot shadow ours. Nothing is imported here, so ``smembed --help`` and
``import smembed.embedding`` pay only for what they use; ``import smembed.envs`` registers
``GridWorld-v0``, ``RovingEye-v0`` and ``RovingEyeBallistic-v0`` with gymnasium.
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("sensorimotor-embedding")
except PackageNotFoundError:  # pragma: no cover - a source tree that was not installed
    __version__ = "0+unknown"
