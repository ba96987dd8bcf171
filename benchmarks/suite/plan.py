"""What ``smembed suite run`` runs: :class:`RunConfig` (its flags) and :func:`plan` (its trials).

Everything here is checked before Ray starts or a file is written: every name of the suite
file against what exists (:func:`check_names`: its measures, algorithms, families and the
algorithms its experiments' ``hyperparams`` and ``skip`` name), the algorithm names and
hyperparameters of the run (:func:`plan`), that each experiment's env can be made
(:func:`check_envs`), the cluster's address (:func:`check_address`), that ``-o`` can be written
and the other flags (:func:`_check_flags`, :func:`_storage`).
"""

from __future__ import annotations

import socket
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from smembed.benchmarks.common.io import writable_problem
from smembed.benchmarks.suite.definition import REFERENCES, Suite, SuiteError, _hint
from smembed.benchmarks.suite.fingerprint import spec_of
from smembed.benchmarks.suite.trial import TrialSpec

#: Columns of the callback's row that are not measurements of the policy (no ``measures``).
NOT_MEASURES = ("checkpoint", "timesteps", "n_points", "eval_time", "warnings")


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
    """The command that makes the folder (``run.json``'s ``command``; default: this run's)."""
    invocation: str = ""
    """The command as given this time, for ``run.json``'s invocations (default: ``command``,
    with ``--resume`` when resuming)."""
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
    check_names(suite)
    check_envs(suite, exps)
    for a in algos:
        if a in REFERENCES:
            raise SuiteError(f"{where}: {a!r} is a reference, always run; name learners only.")
        try:
            resolve_algorithm(suite.learners.get(a, a))
        except (ValueError, ImportError) as err:
            raise SuiteError(f"{where}: {err}") from err
    check_hyperparams(suite, exps, algos)
    # seed by seed: a run stopped half way has every experiment with its first seeds
    return [
        spec_of(suite, exp, a, seed, scale)
        for seed in range(seeds)
        for exp in exps
        for a in [*suite.references, *algos]
    ]


def valid_measures() -> tuple[str, ...]:
    """Return the names ``measures`` may hold: the callback's measurement columns, measures."""
    from smembed.embedding.report import MEASURES
    from smembed.embedding.writers import CSV_COLUMNS

    names = [c for c in CSV_COLUMNS if c not in NOT_MEASURES]
    return tuple(dict.fromkeys([*names, *(m.name for m in MEASURES)]))


def _known_algorithm(name: str, suite: Suite | None = None) -> bool:
    from smembed.agents.registry import ALGOS

    return name.lower() in ALGOS or ":" in name or (suite is not None and name in suite.learners)


def check_names(suite: Suite) -> None:
    """Raise :class:`SuiteError` for a name of the suite file that names nothing that exists.

    Its ``measures`` (columns the embedding callback writes), its ``algorithms``,
    ``quick.algorithms`` and the members of its ``families`` (registry names or
    ``module:Class``, or names of its ``learners``; plug-ins are imported when they run), and
    the keys of each experiment's ``hyperparams`` and ``skip`` (algorithms the suite or the
    registry knows, or references): a misspelled one would otherwise empty a column, or change
    nothing, without a word. A learner's name may not be a registry name.
    """
    from smembed.agents.registry import ALGOS

    where = f"--suite {suite.path}"
    for name, cls in suite.learners.items():
        if name in ALGOS:
            raise SuiteError(
                f"{where}: learners.{name}: a learner's name must not be a registry name "
                f"({name!r} is {ALGOS[name]}); choose another for {cls}."
            )
    measures = valid_measures()
    for m in suite.measures:
        if m not in measures:
            raise SuiteError(
                f"{where}: measures must name columns the embedding callback writes "
                f"({', '.join(measures)}); got {m!r}.{_hint(m, measures)}"
            )
    for key, names in (
        ("algorithms", suite.algorithms),
        ("quick.algorithms", suite.quick_algorithms),
        *((f"families.{f}", [a for a, g in suite.families.items() if g == f])
          for f in dict.fromkeys(suite.families.values())),
    ):  # fmt: skip
        for a in names:
            if a in REFERENCES and not key.startswith("families"):
                raise SuiteError(
                    f"{where}: {key}: {a!r} is a reference, always run; name learners only."
                )
            if not _known_algorithm(a, suite):
                _unknown_algorithm(where, key, a)
    named = {a.lower() for a in (*suite.algorithms, *suite.quick_algorithms, *suite.families)}
    named |= set(suite.learners)
    for e in suite.experiments.values():
        for key in ("hyperparams", "skip"):
            for a in getattr(e, key):
                if a not in named and a not in REFERENCES and not _known_algorithm(a):
                    _unknown_algorithm(where, f"experiments[{e.id!r}].{key}", a)


def _unknown_algorithm(where: str, key: str, name: str) -> None:
    from smembed.agents.registry import ALGOS

    raise SuiteError(
        f"{where}: {key}: algo must be one of {sorted(ALGOS)} or 'package.module:ClassName'; "
        f"got {name!r}.{_hint(name.lower(), ALGOS)}"
    )


def check_hyperparams(suite: Suite, experiments: Sequence[str], algos: Sequence[str]) -> None:
    """Check each run experiment's ``hyperparams`` of a run learner as ``smembed train`` does.

    A misspelled hyperparameter is one line naming the experiment's key, not a failed trial
    per seed.
    """
    from smembed.benchmarks.train import TrainConfig, describe_error, resolve

    for eid in experiments:
        exp = suite.experiments[eid]
        for a in algos:
            given = exp.hyperparams.get(a.lower())
            if not given or a.lower() in exp.skip:
                continue
            config = TrainConfig(
                algo=suite.learners.get(a, a), env=exp.env, hyperparams=dict(given)
            )
            try:
                resolve(config)
            except (ValueError, TypeError) as e:
                raise SuiteError(
                    f"--suite {suite.path}: experiments[{eid!r}].hyperparams.{a}: "
                    f"{describe_error(e, config)}"
                ) from e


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
    problem = writable_problem(config.output)
    if problem:
        raise SuiteError(
            f"-o must be a folder that can be written; got {str(config.output)!r} ({problem})."
        )
    if config.storage:
        _check_storage(config.storage)


def _check_storage(uri: str) -> None:
    """Raise :class:`SuiteError` unless ``--storage`` can be written (a local path) or reached."""
    import pyarrow.fs as pafs

    fs, path = _storage(uri)
    if isinstance(fs, pafs.LocalFileSystem):
        problem = writable_problem(path)
        if problem:
            raise SuiteError(
                f"--storage must be a folder that can be written or a filesystem URI; got "
                f"{uri!r} ({problem})."
            )
        return
    try:
        fs.get_file_info(path)
    except Exception as e:  # pyarrow raises several types for a storage it cannot reach
        raise SuiteError(f"--storage {uri!r} cannot be reached: {e}") from e


def _storage(uri: str) -> tuple[Any, str]:
    """Return the pyarrow filesystem and path of ``--storage`` (Ray's storage layer)."""
    import pyarrow.fs as pafs

    try:
        return pafs.FileSystem.from_uri(uri if "://" in uri else str(Path(uri).resolve()))
    except Exception as e:  # pyarrow raises several types for bad URIs
        raise SuiteError(f"--storage must be a path or a filesystem URI pyarrow knows; {e}") from e
