"""Ties: the error over many exactly optimal policies that differ only in how they break ties.

On most layouts several moves are equally short from many cells. Every policy drawn here
(:class:`benchmarks.reproduce._grid.TieBreakPolicy`, an oracle that reads the shortest-path
distances) is optimal (SPL 1) and picks one of the shortest moves per cell at random; the
spread of its error says how much of a reported number is tie-breaking rather than policy
quality. Figures 1 and 2 place their own numbers in these distributions.

Files: ``ties.csv`` (layout, seed, policy, error under the paper's DTW and the graded distance,
aliased share), ``ties.png`` (the distributions per layout).
"""

from smembed.benchmarks.reproduce.ties.analysis import CLAIM
from smembed.benchmarks.reproduce.ties.run import run

__all__ = ["CLAIM", "run"]
