"""Small numerical work on one thread: BLAS (numpy's and scipy's) and torch, scoped.

A checkpoint's linear algebra is small (a 100 x 100 eigenproblem; a policy's forward pass on
at most a few hundred observations). Splitting it over threads costs more than it saves, and
on a machine whose cores are busy (the training beside it, other jobs) the libraries' spinning
worker threads made it far slower: measured on the 2-core machine under load, ``scipy.linalg.eigh``
of a 100 x 100 matrix took 220-410 ms on OpenBLAS's 2 threads and 4.8 ms on one, and SB3's
``predict`` on 99 observations 4-5x longer on torch's 2 threads than on one
(``smembed bench checkpoint`` prints every stage beside its limit). These context managers set
one thread for the block and restore the setting after; the BLAS limit is threadpoolctl's
(scikit-learn's own dependency), the torch one ``torch.set_num_threads``. torch is not imported
here: a process without it is untouched.
"""

from __future__ import annotations

import sys
from collections.abc import Iterator
from contextlib import contextmanager, nullcontext
from typing import Any

__all__ = ["SERIAL_BLAS_UP_TO", "one_blas_thread", "torch_threads"]

#: Matrices up to this many rows run their BLAS on one thread (:func:`one_blas_thread`).
SERIAL_BLAS_UP_TO = 1000

_controller: list[Any] = []


def one_blas_thread(n: int) -> Any:
    """Return a context manager running BLAS on one thread when ``n <= SERIAL_BLAS_UP_TO``."""
    if n > SERIAL_BLAS_UP_TO:
        return nullcontext()
    if not _controller:
        from threadpoolctl import ThreadpoolController

        _controller.append(ThreadpoolController())  # finds the libraries once (~0.5 ms)
    return _controller[0].limit(limits=1, user_api="blas")


@contextmanager
def torch_threads(n: int) -> Iterator[None]:
    """Let torch (if the process has loaded it) use at most ``n`` intra-op threads; restore."""
    torch = sys.modules.get("torch")
    before = torch.get_num_threads() if torch is not None else None
    if torch is not None and before is not None and before > n:
        torch.set_num_threads(n)
    try:
        yield
    finally:
        if torch is not None and before is not None and torch.get_num_threads() != before:
            torch.set_num_threads(before)
