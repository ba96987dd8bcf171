"""Sensorimotor embedding: rollouts, trajectory distances, classical MDS, Procrustes, baselines.

Talks to environments only through the sensorimotor protocol and to policies only through
``predict``; imports neither ``envs`` nor ``agents``.

``evaluate(policy, env)`` is the paper's whole measurement in one call; the pieces are
:func:`rollout`, :func:`embedding.distances.trajectory_distances`, :class:`ClassicalMDS` /
:func:`classical_mds` and :func:`procrustes`; :func:`evaluate_ballistic` is the ballistic special
case and :func:`evaluate_baseline` runs the baselines (embodied Isomap, sensor MDS, random walk).
"""

from smembed.embedding.adapter import SensorimotorAdapter
from smembed.embedding.baselines import (
    BASELINES,
    evaluate_are,
    evaluate_baseline,
    evaluate_isomap,
    evaluate_random_walk,
    evaluate_sensor_mds,
    exploration_graph,
)
from smembed.embedding.distances import DISTANCES, trajectory_distances
from smembed.embedding.landmark import LandmarkMDS
from smembed.embedding.mds import ClassicalMDS, classical_mds
from smembed.embedding.nulls import PoseEchoPolicy
from smembed.embedding.pipeline import (
    EmbeddingReport,
    embed_distances,
    embed_sequences,
    evaluate,
    evaluate_ballistic,
)
from smembed.embedding.procrustes import ProcrustesResult, procrustes
from smembed.embedding.protocol import Policy, SensorimotorEnv, check_sensorimotor_env
from smembed.embedding.rollouts import RandomPolicy, Trajectories, rollout

__all__ = [
    "BASELINES",
    "DISTANCES",
    "ClassicalMDS",
    "EmbeddingReport",
    "LandmarkMDS",
    "Policy",
    "PoseEchoPolicy",
    "ProcrustesResult",
    "RandomPolicy",
    "SensorimotorAdapter",
    "SensorimotorEnv",
    "Trajectories",
    "check_sensorimotor_env",
    "classical_mds",
    "embed_distances",
    "embed_sequences",
    "evaluate",
    "evaluate_are",
    "evaluate_ballistic",
    "evaluate_baseline",
    "evaluate_isomap",
    "evaluate_random_walk",
    "evaluate_sensor_mds",
    "exploration_graph",
    "procrustes",
    "rollout",
    "trajectory_distances",
]
