"""Tables and CSV shared by the reproductions, the suite and the benches: one writer each."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from smembed.benchmarks.common.io import write_csv_atomic


def write_csv(path: Path, rows: Sequence[dict[str, Any]]) -> Path:
    """Write dict rows (columns: the union of keys, in first-seen order), atomically.

    Through :func:`~smembed.benchmarks.common.io.write_csv_atomic`: the old file or the whole
    new one, never a 0-byte or half file (a full disk raises, naming ``path``).
    """
    columns: list[str] = []
    for row in rows:
        columns += [k for k in row if k not in columns]
    path.parent.mkdir(parents=True, exist_ok=True)
    write_csv_atomic(path, columns, ({k: _fmt_csv(row.get(k)) for k in columns} for row in rows))
    return path


def _fmt_csv(v: Any) -> Any:
    if v is None:
        return ""
    if isinstance(v, float):
        return repr(round(v, 10))
    return v


def markdown_table(
    header: Sequence[str], rows: Sequence[Sequence[Any]], digits: int = 3, align: bool = False
) -> str:
    """Render a GitHub markdown table: the one table writer of the summaries and benchmarks.

    Parameters
    ----------
    header : sequence of str
    rows : sequence of sequences
        Cells: floats get ``digits`` decimals, None is ``-``, anything else ``str``.
    digits : int, default=3
    align : bool, default=False
        Pad every column to its widest cell, so the table also reads in a terminal (the
        ``smembed bench`` tables); summaries leave it off.
    """

    def cell(v: Any) -> str:
        if v is None:
            return "-"
        if isinstance(v, float):
            return f"{v:.{digits}f}"
        return str(v)

    cells = [list(header), *([cell(v) for v in row] for row in rows)]
    widths = [max(len(r[i]) for r in cells) if align else 0 for i in range(len(header))]
    lines = [
        "| " + " | ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)) + " |" for r in cells
    ]
    rule = "|" + "|".join("-" * (w + 2) if align else "---" for w in widths) + "|"
    return "\n".join([lines[0], rule, *lines[1:]])


def mean_sd(values: Sequence[float]) -> str:
    """``mean ± sd`` (sample sd; just the mean for one value)."""
    v = np.asarray([x for x in values if x is not None], dtype=float)
    if v.size == 0:
        return "-"
    if v.size == 1:
        return f"{v[0]:.3f}"
    return f"{v.mean():.3f} ± {v.std(ddof=1):.3f}"


def spearman(x: Sequence[float | None], y: Sequence[float | None]) -> tuple[float | None, int]:
    """Spearman's rank correlation of the pairs where both are known; None if undefined.

    The experiments' one rank correlation (``scipy.stats.spearmanr``, ties ranked by their mean).

    Returns
    -------
    rho : float or None
        None with fewer than 3 pairs or a constant side.
    n : int
        Pairs used.
    """
    from scipy.stats import spearmanr

    pairs = [(a, b) for a, b in zip(x, y, strict=True) if a is not None and b is not None]
    if len(pairs) < 3:
        return None, len(pairs)
    a, b = np.array(pairs, dtype=float).T
    if np.ptp(a) == 0 or np.ptp(b) == 0:
        return None, len(pairs)
    return float(spearmanr(a, b).statistic), len(pairs)
