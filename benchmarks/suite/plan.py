"""What ``smembed suite run`` runs: :class:`RunConfig` (its flags) and :func:`plan` (its trials).

Everything here is checked before Ray starts or a file is written: the algorithm names
(:func:`plan`), that each experiment's env can be made (:func:`check_envs`), the cluster's
address (:func:`check_address`) and the other flags (:func:`_check_flags`, :func:`_storage`).
"""

from __future__ import annotations

import socket
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from smembed.benchmarks.suite.definition import BAND, REFERENCES, Suite, SuiteError
from smembed.benchmarks.suite.trial import TrialSpec


@dataclass
class RunConfig:
    """What ``smembed suite run`` does (every field is a flag)."""

    suite: Suite
    output: Path = Path("results/suite")
    experiments: list[str] | None = None
    algorithms: list[str] | None = None
    seeds: int | None = None
    quick: bool = False
    address: str | None = None
    max_concurrent: int | None = None
    resume: bool = False
    retries: int = 1
    """Ray retries of a trial that raises (``max_retries`` with ``retry_exceptions``)."""
    storage: str | None = None
    """Where the output folder is mirrored after each trial: any pyarrow filesystem URI
    (``s3://bucket/run``, ``gs://...``, a local path), as Ray's storage; None: only ``output``."""
    progress: bool = True
    command: str = ""
    specs: list[TrialSpec] = field(default_factory=list)


def plan(config: RunConfig) -> list[TrialSpec]:
    """Return every trial of the run, seed by seed; raise :class:`SuiteError` on bad names."""
    from smembed.agents.registry import resolve_algorithm

    suite = config.suite
    exps, algos, seeds, scale = suite.select(
        config.experiments, config.algorithms, config.seeds, config.quick
    )
    # where the names came from: the flag, or the suite file's key
    if config.algorithms:
        where = "--algos"
    else:
        key = "quick.algorithms" if config.quick else "algorithms"
        where = f"--suite {suite.path}: {key}"
    check_envs(suite, exps)
    for a in algos:
        if a in REFERENCES:
            raise SuiteError(f"{where}: {a!r} is a reference, always run; name learners only.")
        try:
            resolve_algorithm(a)
        except (ValueError, ImportError) as err:
            raise SuiteError(f"{where}: {err}") from err
    specs = []
    # seed by seed: a run stopped half way has every experiment with its first seeds
    for seed in range(seeds):
        for exp in exps:
            for a in [*suite.references, *algos]:
                budget = 1 if a in REFERENCES else suite.budget(exp, a, scale)
                n = suite.band if a == BAND else 0
                e = suite.experiments[exp]
                spec = TrialSpec(e, a, seed, budget, suite.checkpoints, n, suite.reading)
                specs.append(spec)
    return specs


def check_envs(suite: Suite, experiments: Sequence[str]) -> None:
    """Make each experiment's env once, here, before any trial starts.

    An env a trial could not make (a missing extra such as ``maze``, a bad ``env_kwargs``) is a
    :class:`SuiteError` naming the experiment, not one failed trial per seed and learner.
    """
    import gymnasium as gym

    import smembed.envs  # noqa: F401  (registers the envs)
    from smembed.embedding import recipes  # noqa: F401  (registers the recipes' ids)

    for eid in experiments:
        exp = suite.experiments[eid]
        try:
            gym.make(exp.env, **exp.env_kwargs).close()
        except (ImportError, gym.error.Error, ValueError, TypeError) as e:
            first = str(e).splitlines()[0] if str(e) else type(e).__name__
            raise SuiteError(
                f"--suite {suite.path}: experiments.{eid} cannot make {exp.env} here ({first}); "
                "install what it names, or leave the experiment out with --experiments."
            ) from e


def check_address(address: str, timeout: float = 5.0) -> None:
    """Raise :class:`SuiteError` unless ``host:port`` (or ``ray://...``) accepts a connection.

    ``auto`` and ``local`` are left to Ray.
    """
    if address in ("auto", "local"):
        return
    target = address.split("://", 1)[-1]
    host, sep, port = target.rpartition(":")
    if not sep or not port.isdigit() or not host:
        raise SuiteError(f"--address must be host:port or ray://host:port; got {address!r}.")
    try:
        with socket.create_connection((host, int(port)), timeout=timeout):
            pass
    except OSError as e:
        raise SuiteError(f"--address {address!r} is unreachable: {e}.") from e


def _check_flags(config: RunConfig) -> None:
    """Raise :class:`SuiteError` naming the flag of a bad address, concurrency, retries, storage."""
    if config.address:
        check_address(config.address)
    if config.max_concurrent is not None and config.max_concurrent < 1:
        raise SuiteError(f"--max-concurrent must be an int >= 1; got {config.max_concurrent}.")
    r = config.retries
    if isinstance(r, bool) or not isinstance(r, int) or r < 0:
        raise SuiteError(f"--retries must be an int >= 0; got {r!r}.")
    if config.storage:
        _storage(config.storage)


def _storage(uri: str) -> tuple[Any, str]:
    """Return the pyarrow filesystem and path of ``--storage`` (Ray's storage layer)."""
    import pyarrow.fs as pafs

    try:
        return pafs.FileSystem.from_uri(uri if "://" in uri else str(Path(uri).resolve()))
    except Exception as e:  # pyarrow raises several types for bad URIs
        raise SuiteError(f"--storage must be a path or a filesystem URI pyarrow knows; {e}") from e
