"""Which recurrence an edit-distance kernel runs: shared by the distances and their kernels.

:mod:`embedding.edit_distances` (the definitions, no numba on import) passes one of these to the
compiled loops of :mod:`embedding._edit_kernels`, which branch on it. The codes live here, below
both, so that neither imports the other for them (the kernels are imported by the distances, on
first use).
"""

from __future__ import annotations

#: DTW with a penalty, ERP, TWED (:mod:`embedding.edit_distances`).
_DTW, _ERP, _TWED = 0, 1, 2
