"""``smembed suite run``: every (experiment, algorithm, seed) as a Ray task, rows as they come.

Why Ray tasks and not Ray Tune trials: a trial here is one function call with no search space,
no scheduler and no checkpoint to restore from (an interrupted trial is rerun from scratch), so
Tune's machinery would only add to it. Tasks run in long-lived worker processes, so torch, SB3,
numba's compiled DTW and RovingEye's saliency maps are loaded once per worker instead of once
per trial (a Tune function trainable starts a fresh actor per trial); Ray's own ``max_retries``
with ``retry_exceptions`` is the failure config; and resume is driven by this module's own
results table, which can also *add* trials (more seeds, another algorithm) to a folder, which
restoring a Tune experiment cannot. Rows reach the driver through a Ray queue
(``ray.util.queue.Queue``) the moment a checkpoint is measured.

The output folder holds:

- ``results.csv``: one row per checkpoint of every trial (``trial``, ``attempt``,
  ``experiment``, ``algo``, ``seed``, ``budget`` and every column of the embedding
  callback's row; the optimal-policy band's rows are its draws, numbered by ``draw``: a row's
  key is :func:`trial.row_key`). Appended and flushed row by row, so a crash loses at most the
  checkpoint in flight; a new column widens the file.
- ``trials.csv``: one row per finished trial: ``done``, ``skipped`` (with the reason) or
  ``failed`` (with the error, after Ray's retries), with how many rows it wrote, their
  checksum (:mod:`benchmarks.suite.integrity`) and the Ray node it ran on. Rewritten
  atomically (a temporary file, fsync, ``os.replace``) after every trial.
- ``suite.yml`` (the suite it was made with) and ``run.json`` (its version, the command).

``--resume`` first checks the tables against each other (:func:`integrity.verify`): a finished
trial whose rows are missing, extra, repeated, undecodable or differ from its checksum is
named on stderr and run again, after a copy of the damaged file is kept beside it
(``results.csv.damaged-<time>``). It then drops the rows of trials that did not finish (they are
rerun from scratch) and runs the planned trials that ``trials.csv`` does not mark done or
skipped: no row is lost or written twice. Rows of a retried attempt replace those of the attempt
that raised.

SIGINT and SIGTERM (handlers installed once Ray is up, so Ray's own handler does not abort the
process) stop the run: no new trial starts, the trials in flight are dropped and their rows
dropped (resume runs them again), the tables are written, Ray is shut down, the resume command
is printed and the process exits 130 or 143 (``smembed train``'s contract).
"""

from __future__ import annotations

import contextlib
import csv
import json
import os
import shlex
import shutil
import socket
import sys
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from smembed.benchmarks.common.io import StopOnSignal, write_csv_atomic, write_text_atomic
from smembed.benchmarks.suite import integrity
from smembed.benchmarks.suite.definition import BAND, REFERENCES, Suite, SuiteError
from smembed.benchmarks.suite.trial import TrialSpec, run_trial

RESULTS, TRIALS, SUITE_COPY, RUN_INFO = "results.csv", "trials.csv", "suite.yml", "run.json"
TRIAL_COLUMNS = (
    "trial",
    "experiment",
    "algo",
    "seed",
    "status",
    "reason",
    "error",
    "attempt",
    "n_rows",
    "checksum",
    "node",
    "wall_time",
    "eval_time",
    "task_time",
    "driver_time",
)
DONE = ("done", "skipped")


# -- the results table ---------------------------------------------------------------------------
class ResultsTable:
    """``results.csv``: rows appended and flushed one by one; columns widen when rows bring more.

    Parameters
    ----------
    path : Path
        The CSV file (created on the first row).
    """

    def __init__(self, path: Path) -> None:
        self.path = path
        read = integrity.read_table(path)
        self.read = read
        """The table as found (its bad records and whether it was readable at all)."""
        self.columns: list[str] = list(read.columns)
        self.rows: list[dict[str, str]] = read.rows

    def of(self, trial: str) -> list[dict[str, str]]:
        """Return the rows of one trial."""
        return [r for r in self.rows if r.get("trial") == trial]

    def add(self, row: dict[str, Any]) -> None:
        """Append one row (values formatted as text; None is empty)."""
        text = {k: _cell(v) for k, v in row.items()}
        new = [k for k in text if k not in self.columns]
        self.rows.append(text)
        if new or not self.path.exists():
            self.columns += new
            self._rewrite()
            return
        with open(self.path, "a", newline="") as f:
            csv.DictWriter(f, fieldnames=self.columns).writerow(text)
            f.flush()
            os.fsync(f.fileno())

    def drop(self, trials: Iterable[str], rewrite: bool = False) -> int:
        """Remove every row of the given trials; return how many rows went.

        The file is rewritten when rows went, or when ``rewrite`` (to leave out bad records).
        """
        gone = set(trials)
        keep = [r for r in self.rows if r.get("trial") not in gone]
        n = len(self.rows) - len(keep)
        self.rows = keep
        if n or (rewrite and self.path.exists()):
            self._rewrite()
        return n

    def _rewrite(self) -> None:
        write_csv_atomic(self.path, self.columns, self.rows)


def _cell(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return repr(v)
    return str(v)


def read_trials(folder: Path) -> dict[str, dict[str, str]]:
    """``trials.csv`` as trial id -> row (empty when there is none; bad records left out)."""
    return {r["trial"]: r for r in integrity.read_table(folder / TRIALS).rows}


def write_trials(folder: Path, trials: dict[str, dict[str, Any]]) -> None:
    """Rewrite ``trials.csv`` atomically."""
    rows = ({k: _cell(row.get(k)) for k in TRIAL_COLUMNS} for row in trials.values())
    write_csv_atomic(folder / TRIALS, TRIAL_COLUMNS, rows)


def check_tables(folder: Path) -> tuple[integrity.Verdict, integrity.Table, integrity.Table]:
    """Verify ``results.csv`` against ``trials.csv`` (see :mod:`benchmarks.suite.integrity`)."""
    results = integrity.read_table(folder / RESULTS)
    trials = integrity.read_table(folder / TRIALS)
    return integrity.verify(results, trials), results, trials


# -- the plan ------------------------------------------------------------------------------------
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
                specs.append(
                    TrialSpec(suite.experiments[exp], a, seed, budget, suite.checkpoints, n)
                )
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


def prepare_folder(config: RunConfig) -> dict[str, dict[str, Any]]:
    """Check the output folder against the run; return the trials it has finished.

    Raises
    ------
    SuiteError
        A folder made with another suite version (``-o``), or one that holds results while
        ``--resume`` is not given.
    """
    out = config.output
    info_path = out / RUN_INFO
    if info_path.exists():
        tag = read_info(out).get("suite")
        if tag != config.suite.tag:
            raise SuiteError(
                f"-o {out} holds results of suite {tag!r}, not {config.suite.tag!r}: choose "
                "another output folder (or the --suite it was made with)."
            )
        if not config.resume:
            raise SuiteError(
                f"-o {out} already holds a run of {tag}: pass --resume to finish it, or choose "
                "another output folder (nothing was changed)."
            )
    elif (out / RESULTS).exists():
        raise SuiteError(f"-o {out} holds a results.csv without run.json; choose another folder.")
    return read_trials(out) if config.resume else {}


def read_info(folder: Path) -> dict[str, Any]:
    """``run.json`` of a folder ({} when there is none); unreadable: :class:`SuiteError`."""
    path = folder / RUN_INFO
    if not path.exists():
        return {}
    try:
        info = json.loads(path.read_bytes().decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as e:
        raise SuiteError(f"{path} is not the JSON a suite run writes ({e}).") from e
    if not isinstance(info, dict):
        raise SuiteError(f"{path} is not the JSON a suite run writes (not a mapping).")
    return info


def _init_ray(config: RunConfig) -> tuple[Any, bool]:
    """Return Ray and whether it was started here (then it is shut down here too).

    Raises :class:`SuiteError` when the cluster at ``--address`` refuses this driver (Ray's
    token authentication: no token here, or another one).
    """
    import ray

    if ray.is_initialized():
        return ray, False
    env = {"env_vars": {"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "NUMBA_NUM_THREADS": "1"}}
    if config.address:
        refused = getattr(ray.exceptions, "AuthenticationError", ())  # Ray >= 2.52
        try:
            ray.init(address=config.address, runtime_env=env, log_to_driver=False)
        except refused as e:
            raise SuiteError(
                f"--address {config.address!r} refused this driver (Ray's token "
                "authentication): put the cluster's token in ~/.ray/auth_token or the file "
                "RAY_AUTH_TOKEN_PATH names, with RAY_AUTH_MODE=token (docs/suite.md, 'On a real "
                f"cluster'); Ray said: {str(e).split('. ')[0]}."
            ) from e
    else:
        ray.init(runtime_env=env, log_to_driver=False, include_dashboard=False)
    return ray, True


def _task(spec: TrialSpec, queue: Any) -> dict[str, Any]:
    """Ray task body: run the trial, put each row on the driver's queue as it is made."""
    import ray

    t0 = time.perf_counter()
    result = run_trial(spec, lambda row: queue.put((spec.trial_id, row)))
    result["task_time"] = time.perf_counter() - t0
    result["node"] = ray.get_runtime_context().get_node_id()  # which machine of the cluster
    return result


@dataclass
class Progress:
    """Trials done / running / failed and an ETA, one line per event on stderr."""

    total: int
    concurrency: int
    enabled: bool = True
    done: int = 0
    skipped: int = 0
    failed: int = 0
    running: int = 0
    durations: list[float] = field(default_factory=list)
    t0: float = field(default_factory=time.perf_counter)

    def eta(self) -> float | None:
        """Seconds left: mean trial time x trials left / concurrency (None before a trial ends)."""
        if not self.durations:
            return None
        left = self.total - self.done - self.skipped - self.failed
        return sum(self.durations) / len(self.durations) * left / max(1, self.concurrency)

    def line(self, event: str = "") -> str:
        """Return the progress line."""
        eta = self.eta()
        eta_s = "-" if eta is None else f"{eta / 60:.1f} min"
        finished = self.done + self.skipped + self.failed
        return (
            f"[{finished}/{self.total}] done {self.done}, skipped {self.skipped}, "
            f"running {self.running}, failed {self.failed}; "
            f"{time.perf_counter() - self.t0:.0f} s, ETA {eta_s}" + (f" | {event}" if event else "")
        )

    def show(self, event: str = "") -> None:
        """Print the progress line."""
        if self.enabled:
            print(self.line(event), file=sys.stderr, flush=True)


def run_suite(config: RunConfig, on_event: Callable[[str], None] | None = None) -> dict[str, Any]:
    """Run the missing trials of ``config`` on Ray; write the tables as trials report.

    Everything is checked (names, address, folder) before Ray starts or a file is written.

    Returns
    -------
    dict
        ``output``, ``trials`` (id -> trials.csv row), ``ran`` (ids run now), ``wall_time``,
        ``failed`` (ids), ``planned`` (how many trials the run has), ``repaired`` (finished
        trials whose rows were not intact, run again), ``signal`` (SIGINT or SIGTERM when one
        stopped the run, else None) and ``dropped`` (ids of the trials it cut off).
    """
    specs = plan(config)
    _check_flags(config)
    finished = prepare_folder(config)
    out = config.output
    verdict = check_tables(out)[0] if config.resume else integrity.Verdict()
    for tid in verdict.damaged:
        finished.pop(tid, None)  # its rows are not intact: it runs again
    todo = [s for s in specs if finished.get(s.trial_id, {}).get("status") not in DONE]
    # a cluster is joined before a file is written: one that refuses us leaves -o as it was
    connected = _init_ray(config) if todo and config.address else None
    try:
        return _write_and_run(config, specs, finished, verdict, todo, connected)
    except BaseException:
        if connected is not None and connected[1]:
            connected[0].shutdown()
        raise


def _write_and_run(
    config: RunConfig,
    specs: list[TrialSpec],
    finished: dict[str, dict[str, Any]],
    verdict: integrity.Verdict,
    todo: list[TrialSpec],
    connected: tuple[Any, bool] | None,
) -> dict[str, Any]:
    """:func:`run_suite` once everything is checked: the folder's files, then the trials."""
    out = config.output
    out.mkdir(parents=True, exist_ok=True)
    if not verdict.ok:
        _keep_damaged(out, verdict)
    write_text_atomic(out / SUITE_COPY, Path(config.suite.path).read_text())
    info: dict[str, Any] = {
        "suite": config.suite.tag,
        "command": config.command or command_line(config),
        "quick": config.quick,
        "machine": f"{os.cpu_count()} CPU cores",
        "wall_time": float(read_info(out).get("wall_time", 0.0)),
        "planned": len(specs),
    }
    write_text_atomic(out / RUN_INFO, json.dumps(info, indent=1) + "\n")
    table = _open_results(out, finished)
    trials: dict[str, dict[str, Any]] = {k: v for k, v in finished.items() if v["status"] in DONE}
    write_trials(out, trials)

    t_start = time.perf_counter()
    ran: list[str] = []
    stopped: dict[str, Any] = {}
    if todo:
        ran = _execute(config, todo, table, trials, stopped, connected)
    info["wall_time"] += time.perf_counter() - t_start  # over every invocation (resumes too)
    write_text_atomic(out / RUN_INFO, json.dumps(info, indent=1) + "\n")
    mirror_to_storage(config, out)
    return {
        "output": out,
        "trials": trials,
        "ran": ran,
        "wall_time": time.perf_counter() - t_start,
        "failed": [k for k, v in trials.items() if v["status"] == "failed"],
        "signal": stopped.get("signal"),
        "dropped": stopped.get("dropped", []),
        "planned": len(specs),
        "repaired": sorted(verdict.damaged),
    }


def _open_results(out: Path, finished: dict[str, dict[str, Any]]) -> ResultsTable:
    """Open ``results.csv`` without the rows of unfinished trials (and any bad record)."""
    table = ResultsTable(out / RESULTS)
    table.drop(
        (r["trial"] for r in table.rows if finished.get(r["trial"], {}).get("status") not in DONE),
        rewrite=bool(table.read.bad or table.read.unreadable),  # bad records go too
    )
    return table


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


def _keep_damaged(out: Path, verdict: integrity.Verdict) -> None:
    """Copy the damaged tables aside and say on stderr which trials run again."""
    stamp = time.strftime("%Y%m%d-%H%M%S")
    for name in (RESULTS, TRIALS):
        if (out / name).exists():
            shutil.copy2(out / name, out / f"{name}.damaged-{stamp}")
    for line in verdict.problems:
        print(f"resume: {line}", file=sys.stderr)
    print(
        "resume: the trials named run again (their rows are not intact); the tables as found "
        f"are kept as {out / RESULTS}.damaged-{stamp} and {TRIALS}.damaged-{stamp}",
        file=sys.stderr,
        flush=True,
    )


def _execute(
    config: RunConfig,
    todo: list[TrialSpec],
    table: ResultsTable,
    trials: dict[str, dict[str, Any]],
    stopped: dict[str, Any],
    connected: tuple[Any, bool] | None = None,
) -> list[str]:
    """Run ``todo`` on Ray; on SIGINT/SIGTERM, fill ``stopped`` (``signal``, ``dropped``).

    ``connected``: :func:`_init_ray`'s answer when the cluster was joined already.
    """
    ray: Any = None
    started = False
    with StopOnSignal(
        doing="no new trial starts; the trials in flight are dropped, the tables written",
        again="already stopping; the tables are being written",
    ) as stop:
        try:
            ray, started = connected if connected is not None else _init_ray(config)
            stop.install()  # again: Ray's core worker puts its own (aborting) SIGTERM handler
            ran: list[str] = []
            if stop.signum is None:  # a signal during ray.init: no trial starts
                ran = _loop(ray, config, todo, table, trials, stop, stopped)
        finally:
            if started:
                ray.shutdown()
        if stop.signum is not None:
            stopped.setdefault("dropped", [])
            stopped["signal"] = stop.signum
    return ran


def _loop(
    ray: Any,
    config: RunConfig,
    todo: list[TrialSpec],
    table: ResultsTable,
    trials: dict[str, dict[str, Any]],
    stop: Any,
    stopped: dict[str, Any],
) -> list[str]:
    from ray.util.queue import Queue

    cpus = int(ray.cluster_resources().get("CPU", 1))
    k = config.max_concurrent or cpus
    queue = Queue()
    task = ray.remote(num_cpus=1, max_retries=config.retries, retry_exceptions=True)(_task)
    progress = Progress(total=len(todo), concurrency=min(k, len(todo)), enabled=config.progress)
    attempts: dict[str, str] = {}
    pending: dict[Any, tuple[TrialSpec, float]] = {}
    waiting = list(todo)
    ran: list[str] = []

    def drain() -> None:
        while not queue.empty():
            for tid, row in queue.get_nowait_batch(queue.size()):
                if attempts.get(tid) not in (None, row["attempt"]):
                    table.drop([tid])  # a retried attempt: its rows replace the failed one's
                attempts[tid] = row["attempt"]
                table.add(row)

    progress.show(f"{len(todo)} trials on {cpus} CPUs, {k} at a time -> {config.output}")
    while (waiting or pending) and stop.signum is None:
        while waiting and len(pending) < k:
            spec = waiting.pop(0)
            pending[task.remote(spec, queue)] = (spec, time.perf_counter())
        progress.running = len(pending)
        ready, _ = ray.wait(list(pending), num_returns=1, timeout=1.0)
        if stop.signum is not None:
            break  # a trial that ended just now is dropped with the others: it reruns
        drain()
        for ref in ready:
            spec, started = pending.pop(ref)
            event = _finish(ray, ref, spec, started, table, trials, progress, drain)
            ran.append(spec.trial_id)
            write_trials(config.output, trials)
            mirror_to_storage(config, config.output)
            progress.running = len(pending)
            progress.show(event)
    if stop.signum is not None:
        dropped = [spec.trial_id for spec, _ in pending.values()]
        # Not ray.cancel: force-cancelling a task that is just completing trips a check in
        # Ray's core worker that aborts the driver (seen in CI); ray.shutdown() in _execute
        # ends the local workers, and a cluster ends a finished driver's tasks itself.
        with contextlib.suppress(Exception):  # rows still on their way are not needed
            drain()
        table.drop(dropped)
        write_trials(config.output, trials)
        stopped.update(signal=stop.signum, dropped=dropped)
    return ran


def _finish(
    ray: Any,
    ref: Any,
    spec: TrialSpec,
    started: float,
    table: ResultsTable,
    trials: dict[str, dict[str, Any]],
    progress: Progress,
    drain: Callable[[], None],
) -> str:
    """Record a trial that returned (done, skipped or failed); return the progress event."""
    tid = spec.trial_id
    base = {"trial": tid, "experiment": spec.experiment.id, "algo": spec.algo, "seed": spec.seed}
    try:
        result = ray.get(ref)
    except Exception as e:  # Ray's retries are spent: the trial failed
        drain()
        table.drop([tid])
        error = str(e).strip().splitlines()[-1][:300] if str(e).strip() else repr(e)
        trials[tid] = {**base, "status": "failed", "error": error}
        progress.failed += 1
        return f"{tid} FAILED: {error}"
    drain()
    rows = table.of(tid)
    if len(rows) != result["n_rows"]:  # rows lost between the worker and this table
        table.drop([tid])
        error = f"the trial made {result['n_rows']} rows; {len(rows)} reached the driver"
        trials[tid] = {**base, "status": "failed", "error": error}
        progress.failed += 1
        return f"{tid} FAILED: {error}"
    # driver_time - task_time: what Ray adds (scheduling, transfer, the queue)
    trials[tid] = {
        **base,
        **result,
        "checksum": integrity.checksum(rows),
        "driver_time": time.perf_counter() - started,
    }
    if result["status"] == "skipped":
        progress.skipped += 1
        return f"{tid} skipped: {result['reason']}"
    progress.done += 1
    progress.durations.append(time.perf_counter() - started)
    return f"{tid} done in {result['wall_time']:.1f} s"


def _storage(uri: str) -> tuple[Any, str]:
    """Return the pyarrow filesystem and path of ``--storage`` (Ray's storage layer)."""
    import pyarrow.fs as pafs

    try:
        return pafs.FileSystem.from_uri(uri if "://" in uri else str(Path(uri).resolve()))
    except Exception as e:  # pyarrow raises several types for bad URIs
        raise SuiteError(f"--storage must be a path or a filesystem URI pyarrow knows; {e}") from e


def mirror_to_storage(config: RunConfig, out: Path) -> None:
    """Copy the output folder ``out`` to ``config.storage`` (nothing without one)."""
    if not config.storage:
        return
    import pyarrow.fs as pafs

    fs, path = _storage(config.storage)
    fs.create_dir(path, recursive=True)
    pafs.copy_files(str(out.resolve()), path, destination_filesystem=fs)


# -- command line --------------------------------------------------------------------------------
def command_line(config: RunConfig) -> str:
    """Return the command that makes this run (for ``run.json`` and the summary)."""
    from smembed.benchmarks.suite.definition import DEFAULT_SUITE

    parts = ["smembed", "suite", "run"]
    if Path(config.suite.path).resolve() != DEFAULT_SUITE.resolve():
        parts += ["--suite", config.suite.path]
    for flag, value in (("--algos", config.algorithms), ("--experiments", config.experiments)):
        if value:
            parts += [flag, *value]
    if config.seeds is not None:
        parts += ["--seeds", str(config.seeds)]
    if config.quick:
        parts.append("--quick")
    if config.max_concurrent:
        parts += ["--max-concurrent", str(config.max_concurrent)]
    if config.retries != 1:
        parts += ["--retries", str(config.retries)]
    for flag, text in (("--address", config.address), ("--storage", config.storage)):
        if text:
            parts += [flag, text]
    parts += ["-o", str(config.output)]
    return shlex.join(parts)


def resume_command(config: RunConfig) -> str:
    """Return the command that finishes this run."""
    return command_line(config) + " --resume"
