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
  ``failed`` (with the error, after Ray's retries).
- ``suite.yml`` (the suite it was made with) and ``run.json`` (its version, the command).

``--resume`` first drops the rows of trials that did not finish (they are rerun from scratch),
then runs the planned trials that ``trials.csv`` does not mark done or skipped: no row is lost or
written twice. Rows of a retried attempt replace those of the attempt that raised.
"""

from __future__ import annotations

import csv
import json
import os
import shlex
import socket
import sys
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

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
        self.columns: list[str] = []
        self.rows: list[dict[str, str]] = []
        if path.exists():
            with open(path, newline="") as f:
                reader = csv.DictReader(f)
                self.columns = list(reader.fieldnames or [])
                self.rows = [dict(r) for r in reader]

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

    def drop(self, trials: Iterable[str]) -> int:
        """Remove every row of the given trials; return how many rows went."""
        gone = set(trials)
        keep = [r for r in self.rows if r.get("trial") not in gone]
        n = len(self.rows) - len(keep)
        if n:
            self.rows = keep
            self._rewrite()
        return n

    def _rewrite(self) -> None:
        tmp = self.path.with_suffix(".csv.tmp")
        with open(tmp, "w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=self.columns)
            writer.writeheader()
            writer.writerows(self.rows)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, self.path)  # atomic: a crash leaves the old file or the new one


def _cell(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return repr(v)
    return str(v)


def read_trials(folder: Path) -> dict[str, dict[str, str]]:
    """``trials.csv`` as trial id -> row (empty when there is none)."""
    path = folder / TRIALS
    if not path.exists():
        return {}
    with open(path, newline="") as f:
        return {r["trial"]: dict(r) for r in csv.DictReader(f)}


def write_trials(folder: Path, trials: dict[str, dict[str, Any]]) -> None:
    """Rewrite ``trials.csv`` atomically."""
    tmp = folder / (TRIALS + ".tmp")
    with open(tmp, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=TRIAL_COLUMNS, extrasaction="ignore")
        writer.writeheader()
        for row in trials.values():
            writer.writerow({k: _cell(row.get(k)) for k in TRIAL_COLUMNS})
    os.replace(tmp, folder / TRIALS)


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
    for a in algos:
        if a in REFERENCES:
            raise SuiteError(f"--algos: {a!r} is a reference, always run; name learners only.")
        try:
            resolve_algorithm(a)
        except (ValueError, ImportError) as err:
            raise SuiteError(f"--algos: {err}") from err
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
        tag = json.loads(info_path.read_text()).get("suite")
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


def _init_ray(config: RunConfig) -> Any:
    import ray

    if ray.is_initialized():
        return ray
    env = {"env_vars": {"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "NUMBA_NUM_THREADS": "1"}}
    if config.address:
        ray.init(address=config.address, runtime_env=env, log_to_driver=False)
    else:
        ray.init(runtime_env=env, log_to_driver=False, include_dashboard=False)
    return ray


def _task(spec: TrialSpec, queue: Any) -> dict[str, Any]:
    """Ray task body: run the trial, put each row on the driver's queue as it is made."""
    t0 = time.perf_counter()
    result = run_trial(spec, lambda row: queue.put((spec.trial_id, row)))
    result["task_time"] = time.perf_counter() - t0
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
        ``failed`` (ids).
    """
    specs = plan(config)
    if config.address:
        check_address(config.address)
    if config.max_concurrent is not None and config.max_concurrent < 1:
        raise SuiteError(f"--max-concurrent must be an int >= 1; got {config.max_concurrent}.")
    if config.storage:
        _storage(config.storage)
    finished = prepare_folder(config)
    todo = [s for s in specs if finished.get(s.trial_id, {}).get("status") not in DONE]

    out = config.output
    out.mkdir(parents=True, exist_ok=True)
    (out / SUITE_COPY).write_text(Path(config.suite.path).read_text())
    old = json.loads((out / RUN_INFO).read_text()) if (out / RUN_INFO).exists() else {}
    info: dict[str, Any] = {
        "suite": config.suite.tag,
        "command": config.command or command_line(config),
        "quick": config.quick,
        "machine": f"{os.cpu_count()} CPU cores",
        "wall_time": float(old.get("wall_time", 0.0)),
        "planned": len(specs),
    }
    (out / RUN_INFO).write_text(json.dumps(info, indent=1) + "\n")
    table = ResultsTable(out / RESULTS)
    table.drop(
        r["trial"] for r in table.rows if finished.get(r["trial"], {}).get("status") not in DONE
    )
    trials: dict[str, dict[str, Any]] = {k: v for k, v in finished.items() if v["status"] in DONE}
    write_trials(out, trials)

    t_start = time.perf_counter()
    ran: list[str] = []
    if todo:
        ran = _execute(config, todo, table, trials)
    info["wall_time"] += time.perf_counter() - t_start  # over every invocation (resumes too)
    (out / RUN_INFO).write_text(json.dumps(info, indent=1) + "\n")
    mirror_to_storage(config, out)
    return {
        "output": out,
        "trials": trials,
        "ran": ran,
        "wall_time": time.perf_counter() - t_start,
        "failed": [k for k, v in trials.items() if v["status"] == "failed"],
    }


def _execute(
    config: RunConfig,
    todo: list[TrialSpec],
    table: ResultsTable,
    trials: dict[str, dict[str, Any]],
) -> list[str]:
    ray = _init_ray(config)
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
    while waiting or pending:
        while waiting and len(pending) < k:
            spec = waiting.pop(0)
            pending[task.remote(spec, queue)] = (spec, time.perf_counter())
        progress.running = len(pending)
        ready, _ = ray.wait(list(pending), num_returns=1, timeout=1.0)
        drain()
        for ref in ready:
            spec, started = pending.pop(ref)
            base = {
                "trial": spec.trial_id,
                "experiment": spec.experiment.id,
                "algo": spec.algo,
                "seed": spec.seed,
            }
            try:
                result = ray.get(ref)
            except Exception as e:  # Ray's retries are spent: the trial failed
                drain()
                table.drop([spec.trial_id])
                error = str(e).strip().splitlines()[-1][:300] if str(e).strip() else repr(e)
                trials[spec.trial_id] = {**base, "status": "failed", "error": error}
                progress.failed += 1
                event = f"{spec.trial_id} FAILED: {error}"
            else:
                drain()
                # driver_time - task_time: what Ray adds (scheduling, transfer, the queue)
                trials[spec.trial_id] = {
                    **base,
                    **result,
                    "driver_time": time.perf_counter() - started,
                }
                if result["status"] == "skipped":
                    progress.skipped += 1
                    event = f"{spec.trial_id} skipped: {result['reason']}"
                else:
                    progress.done += 1
                    progress.durations.append(time.perf_counter() - started)
                    event = f"{spec.trial_id} done in {result['wall_time']:.1f} s"
            ran.append(spec.trial_id)
            write_trials(config.output, trials)
            mirror_to_storage(config, config.output)
            progress.running = len(pending)
            progress.show(event)
    return ran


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
    parts += ["-o", str(config.output)]
    return shlex.join(parts)
