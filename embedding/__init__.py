"""Sensorimotor embedding: rollouts, trajectory distances, classical MDS, Procrustes, baselines.

Talks to environments only through the sensorimotor protocol and to policies only through
``predict``; imports neither ``envs`` nor ``agents``.
"""
