"""The geometry suite: experiments (data) x algorithms x seeds on Ray, scored and reported.

``definition`` reads the versioned suite file, ``trial`` runs one (experiment, algorithm, seed),
``runner`` schedules the trials on Ray and writes the results table, ``scores`` turns rows into
per-trial scores, ``stats`` holds rliable's estimators, ``report`` writes the report (the
geometry-v0 format itself, the competence format through the ``leaderboard`` package), and
``formatting`` holds what the two share; ``cli`` is ``smembed suite list|run|report``. See
``docs/suite.md``.
"""
