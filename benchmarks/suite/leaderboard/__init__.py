"""The report of a competence-format suite (geometry-v1): geometry at matched competence.

Everything is computed here, at report time, from the rows of ``results.csv`` (so a finished run
is re-reported by newer code): the per-run scores (:func:`scores.competence_table`), then per
(learner, experiment) *cell* the competent runs, and per learner the aggregates:

- a cell is **ranked** when it has at least :data:`scores.MIN_RUNS` competent runs; a cell with
  fewer shows its numbers but gets no rank and no verdict ("too few runs");
- the **geometry score** ``1 - E / E_random`` (0 = random walk on the same starts, 1 = perfect
  recovery) is aggregated (IQM over experiments x seeds, stratified bootstrap 95 % intervals)
  over the competent runs of ranked cells only: at competence (primary), at the final checkpoint
  (second column), for every measure of the suite (the first is primary);
- **quality** is aggregated per kind (SPL on grids, the normalised score elsewhere), never
  across kinds;
- the **optimal-policy band** (the ``optimal`` reference: optimal policies with random
  tie-breaks on the same starts) is the 5-95 % range of the IQM a learner made of those draws
  would get (:func:`stats.band_spread`) over the same experiments; per experiment, the 5-95 % of
  its draws. A difference between two learners smaller than that width is "within the
  optimal-policy spread".

The verdict follows :data:`CRITERION` (in :mod:`metrics`), fixed before any geometry-v1 result
was seen. Files: ``scores.csv``, ``leaderboard.md`` (and its short form for the README,
``leaderboard-readme.md``), ``experiments.md``, ``competence.csv``,
``improvement.csv``, ``iqm.png``, ``profiles.png``, ``heatmap.png``, ``steps.png``,
``example.md`` (a worked example for ``docs/suite.md``) and ``summary.md``.

The parts, each reading the one before:

- :mod:`~smembed.benchmarks.suite.leaderboard.metrics`: :class:`Cell`, :class:`Board`,
  :func:`build`, :func:`aggregate` (the rows, pairs and worlds) and :data:`CRITERION`;
- :mod:`~smembed.benchmarks.suite.leaderboard.tables`: the leaderboard, its README form, the
  competence rates, the per-experiment tables and the CSV files;
- :mod:`~smembed.benchmarks.suite.leaderboard.figures`: ``iqm.png``, ``profiles.png``,
  ``heatmap.png``, ``steps.png``;
- :mod:`~smembed.benchmarks.suite.leaderboard.summary`: the verdict, ``summary.md``, the worked
  example and :func:`write_competence_report`, which writes every file.

**The levels format** (geometry-v3: runs read at quality levels, :mod:`benchmarks.suite.reading`)
builds one such board per level and writes its own report,
:func:`~smembed.benchmarks.suite.leaderboard.levels_summary.write_levels_report`:

- :mod:`~smembed.benchmarks.suite.leaderboard.levels`: :class:`LevelBoards`, the boards per
  level and the pairs judged by :data:`reading.RULE` with the margin of :data:`reading.MARGIN`;
- :mod:`~smembed.benchmarks.suite.leaderboard.verdicts`: the null models and the flag of
  :data:`CREDIT`, the pairs per scope (every unflagged experiment, each domain), the headline
  drawn from shared pairs, the saturated domains and the re-read with half the snapshots;
- :mod:`~smembed.benchmarks.suite.leaderboard.levels_tables`: ``leaderboard.md``, its README
  form and ``experiments.md``;
- :mod:`~smembed.benchmarks.suite.leaderboard.diagnostics`: ``diagnostics.md`` (with
  :mod:`~smembed.benchmarks.suite.leaderboard.landing`: the within-run test of where a read's
  snapshot landed, :data:`~smembed.benchmarks.suite.reading.LANDING_RULE`);
- :mod:`~smembed.benchmarks.suite.leaderboard.levels_figures`: ``profiles.png``, ``iqm.png``,
  ``poi.png``, ``curves.png``, ``heatmap.png``, ``steps.png``;
- :mod:`~smembed.benchmarks.suite.leaderboard.levels_summary`: ``summary.md`` and
  :func:`write_levels_report`.

The formatting it shares with the geometry-v0 report (:mod:`~smembed.benchmarks.suite.report`)
is :mod:`~smembed.benchmarks.suite.formatting`.
"""

from smembed.benchmarks.suite.leaderboard.figures import TAUS
from smembed.benchmarks.suite.leaderboard.levels_summary import (
    readme_section as levels_readme_section,
)
from smembed.benchmarks.suite.leaderboard.levels_summary import write_levels_report
from smembed.benchmarks.suite.leaderboard.metrics import (
    CRITERION,
    QUALITY_NAMES,
    Board,
    Cell,
    aggregate,
    build,
)
from smembed.benchmarks.suite.leaderboard.summary import example, verdict, write_competence_report
from smembed.benchmarks.suite.leaderboard.tables import (
    compact,
    competence_rates,
    experiment_tables,
    leaderboard,
    ranked_on,
)
from smembed.benchmarks.suite.leaderboard.verdicts import CREDIT, cannot_credit

__all__ = [
    "CREDIT",
    "CRITERION",
    "QUALITY_NAMES",
    "TAUS",
    "Board",
    "Cell",
    "aggregate",
    "build",
    "cannot_credit",
    "compact",
    "competence_rates",
    "example",
    "experiment_tables",
    "leaderboard",
    "levels_readme_section",
    "ranked_on",
    "verdict",
    "write_competence_report",
    "write_levels_report",
]
