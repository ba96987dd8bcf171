"""Agents: LSPI (an SB3 algorithm), basis functions, scripted policies, the algorithm registry."""

# A feature extractor for SB3 policies on RovingEye's eye images (agents/extractors.py).
from smembed.agents.extractors import PooledEyeExtractor

# LSPI and its basis functions (agents/lspi/, agents/features.py).
from smembed.agents.features import BasisFunction, RBFFeatures, TabularFeatures, make_features
from smembed.agents.lspi import LSPI, LinearQPolicy, Samples

# Scripted policies (RovingEye; PointMaze's waypoint oracle). The random walk is
# embedding.RandomPolicy.
from smembed.agents.scripted import (
    BallisticPolicy,
    EpsilonGradientPolicy,
    GradientPolicy,
    HandCodedOraclePolicy,
    ShortestPathOraclePolicy,
    WaypointOraclePolicy,
)

__all__ = [
    # LSPI and its basis functions
    "LSPI",
    "BasisFunction",
    "LinearQPolicy",
    "RBFFeatures",
    "Samples",
    "TabularFeatures",
    "make_features",
]
# the feature extractor
__all__ += ["PooledEyeExtractor"]
# scripted policies
__all__ += [
    "BallisticPolicy",
    "EpsilonGradientPolicy",
    "GradientPolicy",
    "HandCodedOraclePolicy",
    "ShortestPathOraclePolicy",
    "WaypointOraclePolicy",
]
