"""``smembed suite run``: every (experiment, algorithm, seed) as a Ray task, rows as they come.

Why Ray tasks and not Ray Tune trials: a trial here is one function call with no search space,
no scheduler and no checkpoint to restore from (an interrupted trial is rerun from scratch), so
Tune's machinery would only add to it. Tasks run in long-lived worker processes, so torch, SB3,
numba's compiled DTW and RovingEye's saliency maps are loaded once per worker instead of once
per trial (a Tune function trainable starts a fresh actor per trial); Ray's own ``max_retries``
with ``retry_exceptions`` is the failure config; and resume is driven by the run's own
results table, which can also *add* trials (more seeds, another algorithm) to a folder, which
restoring a Tune experiment cannot. Rows reach the driver through a Ray queue
(``ray.util.queue.Queue``) the moment a checkpoint is measured.

The parts of a run live beside this module: :mod:`~smembed.benchmarks.suite.plan` (the
flags, :class:`RunConfig`, and the trials, :func:`plan`, checked before Ray starts),
:mod:`~smembed.benchmarks.suite.results` (``results.csv`` and ``trials.csv``) and
:mod:`~smembed.benchmarks.suite.folder` (the rest of the output folder: ``suite.yml``,
``run.json``, the copy at ``--storage``). Every public name they hold stays importable from here.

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
import json
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from smembed.benchmarks.common.io import (
    StopOnSignal,
    is_output_error,
    output_error,
    write_csv_atomic,
    write_text_atomic,
)
from smembed.benchmarks.common.signals import init_ray
from smembed.benchmarks.suite import fingerprint, integrity
from smembed.benchmarks.suite.definition import REFERENCES, SuiteError
from smembed.benchmarks.suite.folder import (
    _keep_damaged,
    begin_invocation,
    check_definitions,
    command_line,
    end_invocation,
    lock,
    mirror_to_storage,
    prepare_folder,
    read_info,
    resume_command,
)
from smembed.benchmarks.suite.plan import RunConfig, _check_flags, check_address, check_envs, plan
from smembed.benchmarks.suite.results import (
    DONE,
    RESULTS,
    RUN_INFO,
    SUITE_COPY,
    TRIAL_COLUMNS,
    TRIALS,
    ResultsTable,
    check_tables,
    read_trials,
    write_trials,
)
from smembed.benchmarks.suite.trial import TrialSpec, run_trial

#: What ``runner`` offered as one module: the run's own names and those of the modules split
#: from it (its tables, its plan, its folder), so that every import of them keeps working.
__all__ = [
    "DONE",
    "RESULTS",
    "RUN_INFO",
    "SUITE_COPY",
    "TRIALS",
    "TRIAL_COLUMNS",
    "Progress",
    "ResultsTable",
    "RunConfig",
    "check_address",
    "check_envs",
    "check_tables",
    "command_line",
    "mirror_to_storage",
    "plan",
    "prepare_folder",
    "read_info",
    "read_trials",
    "resume_command",
    "run_suite",
    "write_csv_atomic",
    "write_text_atomic",
    "write_trials",
]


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
            init_ray(address=config.address, runtime_env=env, log_to_driver=False)
        except refused as e:
            raise SuiteError(
                f"--address {config.address!r} refused this driver (Ray's token "
                "authentication): put the cluster's token in ~/.ray/auth_token or the file "
                "RAY_AUTH_TOKEN_PATH names, with RAY_AUTH_MODE=token (docs/suite.md, 'On a real "
                f"cluster'); Ray said: {str(e).split('. ')[0]}."
            ) from e
    else:
        init_ray(runtime_env=env, log_to_driver=False, include_dashboard=False)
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

    Everything is checked (names, address, folder, the definitions of the finished trials)
    before Ray starts or a file is written. The folder is locked while the run writes it
    (:func:`folder.lock`); SIGINT and SIGTERM, from the moment the lock is taken, stop the
    run at the next trial event (the module docstring). A write the machine refuses (a full
    disk) stops it too: an :class:`OutputError` naming the file, the tables left as they were
    before that write.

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
    check_definitions(config, dict(finished))
    todo = [s for s in specs if finished.get(s.trial_id, {}).get("status") not in DONE]
    # a cluster is joined before a file is written: one that refuses us leaves -o as it was
    connected = _init_ray(config) if todo and config.address else None
    try:
        with StopOnSignal(
            doing="no new trial starts; the trials in flight are dropped, the tables written",
            again="already stopping; the tables are being written",
        ) as stop:
            with lock(config):
                return _write_and_run(config, specs, stop, connected)
    except OSError as e:
        if connected is not None and connected[1]:
            connected[0].shutdown()
        if not is_output_error(e):
            raise
        raise _stopped_by(e, config, len(specs)) from e
    except BaseException:
        if connected is not None and connected[1]:
            connected[0].shutdown()
        raise


def _stopped_by(error: OSError, config: RunConfig, planned: int) -> Exception:
    """Word a run a refused write stopped: the file, what is kept, the command that goes on."""
    out = config.output
    kept = sum(t.get("status") in DONE for t in read_trials(out).values())
    again = resume_command(config) if (out / RUN_INFO).exists() else command_line(config)
    return output_error(
        error,
        f"the run stopped: {kept} of {planned} trials finished and kept in {out}; make room "
        f"(or make it writable), then: {again}",
    )


def _write_and_run(
    config: RunConfig, specs: list[TrialSpec], stop: StopOnSignal, connected: Any
) -> dict[str, Any]:
    """Run :func:`run_suite`'s part under the lock: checks, the folder's files, the trials.

    The checks run again: another driver may have written the folder meanwhile.
    """
    out = config.output
    finished = prepare_folder(config)
    definitions, legacy = check_definitions(config, finished)
    verdict = check_tables(out)[0] if config.resume else integrity.Verdict()
    for tid in verdict.damaged:
        finished.pop(tid, None)  # its rows are not intact: it runs again
    todo = [s for s in specs if finished.get(s.trial_id, {}).get("status") not in DONE]
    planned = {s.trial_id for s in specs}
    # finished trials stay, and failed ones this run does not plan again (they are a record)
    trials: dict[str, dict[str, Any]] = {
        k: v for k, v in finished.items() if v["status"] in DONE or k not in planned
    }
    prints = {}
    for spec in specs:
        fields = fingerprint.definition(config.suite, spec)
        prints[spec.trial_id] = fingerprint.fingerprint(fields)
        definitions.setdefault(prints[spec.trial_id], fields)
    result: dict[str, Any] = {"output": out, "trials": trials, "ran": [], "wall_time": 0.0,
                              "failed": [], "signal": None, "dropped": [], "planned": len(specs),
                              "repaired": sorted(verdict.damaged)}  # fmt: skip
    info = _write_folder(config, specs, verdict, trials, definitions, legacy)
    table = _open_results(out, finished)
    t_start = time.perf_counter()
    if todo:
        result["ran"] = _execute(config, todo, table, trials, prints, result, stop, connected)
    result["wall_time"] = time.perf_counter() - t_start
    result["failed"] = [k for k, v in trials.items() if v["status"] == "failed" and k in planned]
    info = end_invocation(info, result)  # its wall time; the folder's sums its invocations'
    write_text_atomic(out / RUN_INFO, json.dumps(info, indent=1) + "\n")
    mirror_to_storage(config, out)
    return result


def _write_folder(
    config: RunConfig,
    specs: list[TrialSpec],
    verdict: integrity.Verdict,
    trials: dict[str, dict[str, Any]],
    definitions: dict[str, dict[str, Any]],
    legacy: int,
) -> dict[str, Any]:
    """Write the folder's files before any trial: ``suite.yml``, ``run.json``, the tables."""
    out = config.output
    if not verdict.ok:
        _keep_damaged(out, verdict)
    if legacy:
        print(
            f"resume: {legacy} finished trials of -o {out} predate definition fingerprints: "
            f"checked against, and recorded as run with, its {SUITE_COPY}",
            file=sys.stderr,
            flush=True,
        )
    write_text_atomic(out / SUITE_COPY, Path(config.suite.path).read_text())
    fingerprint.write_definitions(out, definitions)
    info = begin_invocation(config, specs, list(trials))  # appended to the folder's record
    write_text_atomic(out / RUN_INFO, json.dumps(info, indent=1) + "\n")
    write_trials(out, trials)
    return info


def _open_results(out: Path, finished: dict[str, dict[str, Any]]) -> ResultsTable:
    """Open ``results.csv`` without the rows of unfinished trials (and any bad record)."""
    table = ResultsTable(out / RESULTS)
    table.drop(
        (r["trial"] for r in table.rows if finished.get(r["trial"], {}).get("status") not in DONE),
        rewrite=bool(table.read.bad or table.read.unreadable),  # bad records go too
    )
    return table


def _execute(
    config: RunConfig,
    todo: list[TrialSpec],
    table: ResultsTable,
    trials: dict[str, dict[str, Any]],
    prints: dict[str, str],
    result: dict[str, Any],
    stop: StopOnSignal,
    connected: tuple[Any, bool] | None = None,
) -> list[str]:
    """Run ``todo`` on Ray; on SIGINT/SIGTERM, fill ``result``'s ``signal`` and ``dropped``.

    ``connected``: :func:`_init_ray`'s answer when the cluster was joined already. A signal
    before Ray is up starts no trial; one while Ray starts is acted on once it is up (it is
    then shut down).
    """
    ray, started = connected if connected is not None else (None, False)
    ran: list[str] = []
    try:
        if ray is None and stop.signum is None:
            ray, started = _init_ray(config)
            stop.install()  # again, in case Ray put its own (aborting) SIGTERM handler
        if stop.signum is None:  # a signal during ray.init: no trial starts
            ran = _loop(ray, config, todo, table, trials, prints, stop, result)
    finally:
        if started and ray is not None:
            ray.shutdown()
    if stop.signum is not None:
        result["signal"] = stop.signum
    return ran


def _loop(
    ray: Any,
    config: RunConfig,
    todo: list[TrialSpec],
    table: ResultsTable,
    trials: dict[str, dict[str, Any]],
    prints: dict[str, str],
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
            trials[spec.trial_id].update(_learner_columns(config, spec, prints[spec.trial_id]))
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


def _learner_columns(config: RunConfig, spec: TrialSpec, definition: str) -> dict[str, str]:
    """``trials.csv``'s fingerprint of a trial; a learner's also its ``class`` and ``family``."""
    from smembed.agents.registry import ALGOS

    if spec.algo in REFERENCES:
        return {fingerprint.COLUMN: definition}
    cls = spec.learner or ALGOS.get(spec.algo.lower(), spec.algo)
    return {fingerprint.COLUMN: definition, "class": cls, "family": config.suite.family(spec.algo)}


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
