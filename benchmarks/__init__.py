"""Wiring of ``envs``, ``agents`` and ``embedding``: the ``smembed`` CLI, training, reproductions.

Nothing in the library imports this package.
"""
