"""Least-squares policy iteration (LSPI) as a Stable-Baselines3 algorithm.

Laid out as SB3 lays out an algorithm (``dqn/dqn.py`` beside ``dqn/policies.py``):

- :mod:`~smembed.agents.lspi.lspi`: :class:`LSPI`, the algorithm (sampling, the
  policy-iteration loop, save/load);
- :mod:`~smembed.agents.lspi.policies`: :class:`LinearQPolicy`, the greedy policy of a linear
  Q-function, and its tie-breaking (:func:`greedy_actions`);
- :mod:`~smembed.agents.lspi.buffers`: :class:`Samples`, a batch of transitions, and the buffer
  that collects it;
- :mod:`~smembed.agents.lspi.lstdq`: the LSTDQ system, built once per batch and solved once per
  iteration.

Everything that ``smembed.agents.lspi`` offered as one module is importable from here.
"""

from smembed.agents.lspi.buffers import ENCODE_CHUNK, Samples
from smembed.agents.lspi.lspi import LSPI, SAMPLING_MODES
from smembed.agents.lspi.lstdq import DENSE_FRACTION
from smembed.agents.lspi.policies import LinearQPolicy, greedy_actions, tie_atol

__all__ = [
    "DENSE_FRACTION",
    "ENCODE_CHUNK",
    "LSPI",
    "SAMPLING_MODES",
    "LinearQPolicy",
    "Samples",
    "greedy_actions",
    "tie_atol",
]
