"""What a result ran on: the machine and the versions of the packages that shape its numbers."""

from __future__ import annotations

import os
import platform
import sys
from importlib.metadata import PackageNotFoundError, version

PACKAGES = (
    "numpy", "scipy", "scikit-learn", "gymnasium", "stable-baselines3", "torch", "numba",
    "opencv-python-headless",
)  # fmt: skip


def versions() -> dict[str, str]:
    """Versions of Python and the packages that shape the numbers."""
    out = {"python": platform.python_version()}
    for name in PACKAGES:
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            out[name] = "not installed"
    return out


def machine(model: bool = True) -> str:
    """Return the machine a result ran on: ``2 CPUs (model name)``, or ``2 CPU cores``.

    The benches name the processor (their figures depend on it); the summaries of reproductions
    and the suite (``model=False``) give the core count that bounds their wall time.
    """
    if not model:
        return f"{os.cpu_count()} CPU cores"
    name = sys.platform
    try:
        with open("/proc/cpuinfo") as f:
            name = next(
                (line.split(":", 1)[1].strip() for line in f if line.startswith("model name")),
                name,
            )
    except OSError:
        pass
    return f"{os.cpu_count()} CPUs ({name})"
