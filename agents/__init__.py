"""Agents: LSPI (an SB3 algorithm), basis functions, scripted policies, the algorithm registry."""

# Scripted policies (RovingEye; RandomPolicy works with any env).
from agents.scripted import (
    BallisticPolicy,
    EpsilonGradientPolicy,
    GradientPolicy,
    HandCodedOraclePolicy,
    RandomPolicy,
)

__all__ = [
    "BallisticPolicy",
    "EpsilonGradientPolicy",
    "GradientPolicy",
    "HandCodedOraclePolicy",
    "RandomPolicy",
]
