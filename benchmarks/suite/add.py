"""``smembed suite add``: learners added to a finished run, into a new folder (docs/suite.md).

The folder ``--from`` names (a committed run, ``results/suite-v2``) is only read: never locked,
never written, so it may be read-only. Its tables are verified (:func:`integrity.verify`: a
damaged one is refused naming the file), it must be complete, and its trials' definitions
are checked against the suite the new folder runs (its ``suite.yml``, or ``--suite FILE``, with
the new learners). The new folder ``-o`` then gets a copy: ``results.csv`` byte for byte,
``trials.csv`` with each trial's fingerprint, ``definitions.json``, ``suite.yml`` with the new
learners in a ``learners`` block at its end (:func:`with_learners`), and ``run.json`` with the
source's invocations marked as the source's. The copy is made in a temporary folder beside
``-o``, verified again, and renamed into place, so a half copy is never ``-o``. Then the new
learners' trials run through :func:`~smembed.benchmarks.suite.runner.run_suite` (the same
planner, checks, lock and Ray runner as ``suite run``), on the source's experiments and seeds
or fewer (``--experiments``, ``--seeds``): every reference trial there is the source's, so only
the learners' trials run.

A plug-in (``package.module:ClassName``, or a registry name under another ``--name``) becomes
a learner of the suite's ``learners``: its name is its key in the tables (trial ids, the rows'
``algo``); its class and budget family are recorded in ``trials.csv`` and ``run.json``. Its
budget: the suite file's key for its name or class, else ``--budget N`` on every experiment,
else, per experiment, the largest budget the suite gives a learner of its ``--family`` there
(geometry-v3 keys PPO, A2C and TRPO apart, with no ``policy`` key: ``--family policy`` takes
the largest of the three). The budgets are written into the new folder's ``suite.yml``, so it
says what the plug-in got; a ``--quick`` run scales them as it scales every budget.
"""

from __future__ import annotations

import contextlib
import os
import shlex
import shutil
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from smembed.benchmarks.common.io import FolderLock, write_text_atomic
from smembed.benchmarks.suite import fingerprint
from smembed.benchmarks.suite.definition import (
    DEFAULT_FAMILY,
    LEARNER_NAME,
    REFERENCES,
    Suite,
    SuiteError,
    _hint,
    load_suite,
    parse_suite,
)
from smembed.benchmarks.suite.folder import (
    SOURCE,
    check_definitions,
    invocations,
    read_info,
    scale_of,
)
from smembed.benchmarks.suite.plan import RunConfig, _check_flags, plan
from smembed.benchmarks.suite.results import (
    RESULTS,
    RUN_INFO,
    SUITE_COPY,
    TRIALS,
    check_tables,
    write_trials,
)

#: The line ``smembed suite add`` puts above the ``learners`` block it appends to a suite file.
ADDED = "# learners added by `smembed suite add` (docs/suite.md)"


@dataclass
class AddConfig:
    """What ``smembed suite add`` does (every field is a flag)."""

    source: Path
    """``--from``: the finished run whose trials are the baseline (only read)."""
    output: Path
    """``-o``: the new folder."""
    algorithms: list[str]
    """``--algos``: plug-ins (``package.module:ClassName``) or registry names."""
    names: list[str] | None = None
    """``--name``: each learner's name in the tables (default: a plug-in's class, lower case)."""
    family: str | None = None
    """``--family``: the suite's budget family a plug-in takes its budget from."""
    budget: int | None = None
    """``--budget``: a plug-in's own budget on every experiment."""
    suite: str | None = None
    """``--suite``: the suite file to run (default: the source's ``suite.yml``)."""
    experiments: list[str] | None = None
    seeds: int | None = None
    resume: bool = False
    address: str | None = None
    max_concurrent: int | None = None
    retries: int = 1
    storage: str | None = None
    progress: bool = True


def command_line(cfg: AddConfig) -> str:
    """Return the ``smembed suite add`` command of ``cfg`` (without ``--resume``)."""
    parts = ["smembed", "suite", "add", "--from", str(cfg.source)]
    for flag, value in (("--suite", cfg.suite), ("--family", cfg.family),
                        ("--budget", cfg.budget), ("--seeds", cfg.seeds),
                        ("--address", cfg.address), ("--max-concurrent", cfg.max_concurrent),
                        ("--storage", cfg.storage)):  # fmt: skip
        if value is not None:
            parts += [flag, str(value)]
    for flag, values in (("--algos", cfg.algorithms), ("--name", cfg.names),
                         ("--experiments", cfg.experiments)):  # fmt: skip
        if values:
            parts += [flag, *values]
    if cfg.retries != 1:
        parts += ["--retries", str(cfg.retries)]
    return shlex.join([*parts, "-o", str(cfg.output)])


def with_learners(text: str, added: dict[str, dict[str, Any]], where: str) -> str:
    """Return a suite file's text with learners added in a ``learners`` block at its end.

    ``added``: name -> ``class`` and optional ``family`` and ``budget``. The text above the
    block is the file's own, byte for byte; a block an earlier ``smembed suite add`` appended
    (below :data:`ADDED`) is merged with the new learners. A file that declares ``learners``
    itself is refused (``where`` names it): name the new learners there.
    """
    import yaml

    head, marker, block = text.partition("\n" + ADDED + "\n")
    raw = yaml.safe_load(head)
    if isinstance(raw, dict) and "learners" in raw:
        raise SuiteError(
            f"{where} declares learners itself: add the new ones to its learners key instead, "
            "and run the file with `smembed suite run --resume` on a copy of the folder."
        )
    merged = dict((yaml.safe_load(block) or {}).get("learners", {})) if marker else {}
    for name, entry in added.items():
        merged[name] = {k: v for k, v in entry.items() if v is not None}
    if not merged:
        return text
    dumped = yaml.safe_dump({"learners": merged}, default_flow_style=None, sort_keys=False)
    return head.rstrip("\n") + "\n\n" + ADDED + "\n" + dumped


def prepare(cfg: AddConfig) -> RunConfig:
    """Check everything, copy the baseline into ``-o`` (unless ``--resume``); return the run.

    Raises
    ------
    SuiteError
        One line naming the flag: a ``--from`` that holds no complete, intact run (or is being
        written), an ``-o`` that is not a new folder, a name that clashes, a plug-in without a
        budget, an experiment or seed the source did not run, a suite that defines the
        baselines' trials otherwise than they ran. Nothing is written then.
    """
    src, out = cfg.source, cfg.output
    _check_source(src)
    _check_output(cfg)
    base = Path(cfg.suite) if cfg.suite else (out if cfg.resume else src) / SUITE_COPY
    before = load_suite(src / SUITE_COPY)
    trials = check_tables(src)[2].rows
    baselines = {t["algo"].lower() for t in trials if t["algo"] not in REFERENCES}
    names, entries = _learners(cfg, load_suite(base), baselines)
    text = with_learners(base.read_text(encoding="utf-8"), entries, f"--suite {base}")
    suite = _parse(text, out / SUITE_COPY)
    if suite.tag != before.tag:
        raise SuiteError(
            f"--suite {base} is {suite.tag}; --from {src} holds a run of {before.tag}: add to a "
            "run of the same suite."
        )
    quick = bool(read_info(src).get("quick"))
    config = RunConfig(
        suite=suite, output=out, algorithms=names, quick=quick, resume=True,
        experiments=_experiments(cfg, trials), seeds=_seeds(cfg, trials),
        address=cfg.address, max_concurrent=cfg.max_concurrent, retries=cfg.retries,
        storage=cfg.storage, progress=cfg.progress, command=command_line(cfg),
        invocation=command_line(cfg) + (" --resume" if cfg.resume else ""),
    )  # fmt: skip
    specs = plan(config)  # every name, env and hyperparameter, before anything is written
    _check_flags(config)
    if cfg.resume:
        _check_resume(out, text, names)
    else:
        _copy(src, out, suite, text)
    config.suite = load_suite(out / SUITE_COPY)
    _say(config, specs)
    return config


def _check_resume(out: Path, text: str, names: list[str]) -> None:
    """Refuse a resume with other learners, or whose copy of the baseline is damaged."""
    if (out / SUITE_COPY).read_text(encoding="utf-8") != text:
        raise SuiteError(
            f"--resume: -o {out} was made with other learners or another suite (its "
            f"{SUITE_COPY}); give the flags it was made with (its run.json's command)."
        )
    damaged = [t for t in check_tables(out)[0].damaged if t.split("|")[1] not in names]
    if damaged:
        raise SuiteError(
            f"-o {out}: the copied trial {damaged[0]} is damaged; make the folder again from "
            "--from (a new -o, without --resume)."
        )


def _parse(text: str, path: Path) -> Suite:
    import yaml

    return parse_suite(yaml.safe_load(text), str(path))


def _check_source(src: Path) -> None:
    """Refuse a ``--from`` that holds no run, is being written, is damaged or is partial."""
    missing = [n for n in (RESULTS, TRIALS, SUITE_COPY, RUN_INFO) if not (src / n).is_file()]
    if missing:
        raise SuiteError(f"--from {src} holds no finished suite run (no {', '.join(missing)}).")
    if (src / FolderLock.NAME).exists():
        holder = FolderLock(src, "", f"--from {src}", SuiteError).holder()
        raise SuiteError(
            f"--from {src} is being written (its {FolderLock.NAME}: pid {holder.get('pid')} on "
            f"{holder.get('host')}, {holder.get('command', '?')}): add from it once that ends "
            f"(if no process writes it, delete {src / FolderLock.NAME})."
        )
    verdict, _, trials = check_tables(src)
    if not verdict.ok:
        more = len(verdict.problems) - 1
        also = f" (and {more} more problem{'s' * (more > 1)})" if more else ""
        raise SuiteError(
            f"--from {src}/{verdict.problems[0]}{also}: nothing is copied from a damaged run "
            "(`smembed suite run --resume` on it runs the damaged trials again)."
        )
    planned = int(read_info(src).get("planned") or 0)
    if planned > len(trials.rows):
        raise SuiteError(
            f"--from {src} is a partial run ({len(trials.rows)} of {planned} planned trials "
            "finished): finish it first (`smembed suite run ... --resume` with its command)."
        )


def _check_output(cfg: AddConfig) -> None:
    """Refuse an ``-o`` that is ``--from`` or inside it, or not a new folder (without resume)."""
    src, out = cfg.source.resolve(), cfg.output.resolve()
    if out == src or src in out.parents:
        raise SuiteError(
            f"-o must be a new folder outside --from (the run added to is never written); "
            f"got {str(cfg.output)!r}."
        )
    holds = (cfg.output / RUN_INFO).exists()
    if cfg.resume and not holds:
        raise SuiteError(f"-o {cfg.output} holds no run to resume: leave out --resume.")
    if not cfg.resume and holds:
        raise SuiteError(
            f"-o {cfg.output} already holds a run: pass --resume to finish it, or choose "
            "another output folder (nothing was changed)."
        )
    if not cfg.resume and cfg.output.exists() and any(cfg.output.iterdir()):
        raise SuiteError(f"-o must be a new or empty folder; {str(cfg.output)!r} is not empty.")


def _learners(
    cfg: AddConfig, suite: Suite, baselines: set[str]
) -> tuple[list[str], dict[str, dict[str, Any]]]:
    """Return the names of the learners to add and the ``learners`` entries of the plug-ins."""
    from smembed.agents.registry import ALGOS

    algos = cfg.algorithms
    if cfg.names is not None and len(cfg.names) != len(algos):
        raise SuiteError(
            f"--name must give one name per --algos entry ({len(algos)}); got {len(cfg.names)}."
        )
    _check_family_and_budget(cfg, suite)
    names: list[str] = []
    entries: dict[str, dict[str, Any]] = {}
    for i, algo in enumerate(algos):
        given = cfg.names[i] if cfg.names else None
        if ":" not in algo and algo.lower() not in ALGOS:
            raise SuiteError(
                f"--algos must name plug-ins ('package.module:ClassName') or algorithms of "
                f"{sorted(ALGOS)}; got {algo!r}.{_hint(algo.lower(), ALGOS)}"
            )
        plain = ":" not in algo and given in (None, algo.lower())
        name = algo.lower() if plain else given or algo.rpartition(":")[2].lower()
        _check_name(name, algo, plain, baselines, names, given is not None)
        names.append(name)
        if not plain:
            cls = algo if ":" in algo else ALGOS[algo.lower()]
            budget = cfg.budget if cfg.budget is not None else _family_budget(suite, cfg.family)
            entries[name] = {"class": cls, "family": cfg.family, "budget": budget}
            _check_budget(cfg, suite, name, cls)
    if (cfg.family is not None or cfg.budget is not None) and not entries:
        raise SuiteError(
            f"--family and --budget set a plug-in's budget; {', '.join(names)} take theirs from "
            "the suite file (give one a --name to run it with another)."
        )
    return names, entries


def _check_name(
    name: str, algo: str, plain: bool, baselines: set[str], taken: list[str], given: bool
) -> None:
    """Refuse a name that is not a table key, a registry or reference name, or a baseline's."""
    from smembed.agents.registry import ALGOS

    flag = "--name" if given else f"--algos {algo}: its name"
    if plain:
        if name in baselines:
            raise SuiteError(
                f"--algos {algo}: the run added to has {name}'s trials already; give it a --name "
                "to add it again (with another --budget, say)."
            )
    elif not LEARNER_NAME.match(name):
        raise SuiteError(
            f"{flag} must be lower case letters, digits and '_.+-', starting with a letter (it "
            f"is the learner's key in the tables); got {name!r}."
        )
    elif name in ALGOS or name in REFERENCES:
        what = f"the registry's {ALGOS[name]}" if name in ALGOS else "a reference"
        raise SuiteError(f"{flag} must name no algorithm but this one; {name!r} is {what}.")
    elif name in baselines:
        raise SuiteError(
            f"{flag} must be new to the run added to; {name!r} is a baseline learner there."
        )
    if name in taken:
        raise SuiteError(f"{flag}: {name!r} is given twice; each learner needs its own name.")


def _check_family_and_budget(cfg: AddConfig, suite: Suite) -> None:
    """Refuse a ``--family`` the suite lacks and a ``--budget`` that is not an int >= 1."""
    families = sorted({*suite.families.values(), DEFAULT_FAMILY})
    if cfg.family is not None and cfg.family not in families:
        raise SuiteError(
            f"--family must be a budget family of {suite.tag} ({', '.join(families)}); got "
            f"{cfg.family!r}.{_hint(cfg.family, families)}"
        )
    b = cfg.budget
    if b is not None and (isinstance(b, bool) or not isinstance(b, int) or b < 1):
        raise SuiteError(f"--budget must be an int >= 1; got {b!r}.")


def _family_budget(suite: Suite, family: str | None) -> dict[str, int] | None:
    """Per experiment, the largest budget ``suite`` gives a learner of ``family``.

    None when the family has no learner (``default``): the plug-in then takes the experiment's
    ``default`` budget, as any algorithm no family lists.
    """
    members = [a for a, f in suite.families.items() if f == family and a not in suite.learners]
    if family is None or not members:
        return None
    return {e: max(suite.budget(e, m) for m in members) for e in suite.experiments}


def _check_budget(cfg: AddConfig, suite: Suite, name: str, cls: str) -> None:
    """Refuse a plug-in that would get no budget of its own (the suite's default, silently)."""
    families = sorted({*suite.families.values(), DEFAULT_FAMILY})
    keyed = any({name, cls.lower()} & set(e.budget) for e in suite.experiments.values())
    if (
        cfg.family is None
        and cfg.budget is None
        and not keyed
        and cls.lower() not in suite.families
    ):
        raise SuiteError(
            f"--family or --budget: {name} ({cls}) needs a budget: --family F takes, on each "
            f"experiment, the largest the suite gives a learner of F ({', '.join(families)}), "
            "--budget N its own (without either it would get the suite's default silently)."
        )


def _experiments(cfg: AddConfig, trials: list[dict[str, str]]) -> list[str]:
    """Return the experiments to run: the source's, or ``--experiments`` (of the source's)."""
    ran = list(dict.fromkeys(t["experiment"] for t in trials))
    for e in cfg.experiments or []:
        if e not in ran:
            raise SuiteError(
                f"--experiments must name experiments the run added to has ({', '.join(ran)}); "
                f"got {e!r}.{_hint(e, ran)}"
            )
    return list(cfg.experiments or ran)


def _seeds(cfg: AddConfig, trials: list[dict[str, str]]) -> int:
    """Return how many seeds run (0..N-1): the source's, or ``--seeds N`` up to the source's."""
    n = 1 + max((int(t["seed"]) for t in trials), default=-1)
    s = cfg.seeds
    if s is not None and (isinstance(s, bool) or not isinstance(s, int) or not 1 <= s <= n):
        raise SuiteError(
            f"--seeds must be an int in [1, {n}] (the run added to has {n}); got {s!r}."
        )
    return n if s is None else s


def _copy(src: Path, out: Path, suite: Suite, text: str) -> None:
    """Copy the source's run into the new folder ``out``, verified; ``src`` is only read.

    The copy is made in a temporary folder beside ``out`` and renamed into place once whole
    and verified; a failure leaves no ``out``.
    """
    data = (src / RESULTS).read_bytes()
    rows = {r["trial"]: r for r in check_tables(src)[2].rows}
    probe = RunConfig(suite=suite, output=src, quick=bool(read_info(src).get("quick")))
    then = (
        f"the suite the new folder runs ({suite.path} with the new learners) must define the "
        "trials of the run added to as they ran (nothing was written)"
    )
    definitions, _ = check_definitions(probe, rows, flag="--from", then=then)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.name}.adding-{os.getpid()}")
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir()
    try:
        (tmp / RESULTS).write_bytes(data)
        write_trials(tmp, rows)
        fingerprint.write_definitions(tmp, definitions)
        write_text_atomic(tmp / SUITE_COPY, text)
        write_text_atomic(tmp / RUN_INFO, _carried_info(src) + "\n")
        verdict = check_tables(tmp)[0]
        if not verdict.ok:  # pragma: no cover - the source verified a moment ago
            raise SuiteError(f"the copy of --from {src} does not verify: {verdict.problems[0]}")
        if out.exists():
            out.rmdir()  # empty: checked
        tmp.rename(out)
        print(
            f"add: {len(rows)} trials of --from {src} copied into -o {out}, their rows "
            "verified against their checksums",
            file=sys.stderr,
            flush=True,
        )
    finally:
        with contextlib.suppress(OSError):
            shutil.rmtree(tmp)


def _carried_info(src: Path) -> str:
    """Return the new folder's first ``run.json``: the source's invocations, marked so."""
    import json

    info = read_info(src)
    carried = [{**i, SOURCE: i.get(SOURCE) or str(src)} for i in invocations(info)]
    keep = {k: info[k] for k in ("suite", "quick", "machine", "planned") if k in info}
    return json.dumps({**keep, "wall_time": 0.0, SOURCE: str(src), "invocations": carried},
                      indent=1)  # fmt: skip


def _say(config: RunConfig, specs: list[Any]) -> None:
    """Print what runs: each new learner's class, family and budget per experiment."""
    scale = scale_of(config.suite, config.quick)
    exps = list(dict.fromkeys(s.experiment.id for s in specs))
    for name in config.algorithms or []:
        cls = config.suite.learners.get(name, name)
        budgets = ", ".join(f"{e} {config.suite.budget(e, name, scale):,}" for e in exps)
        print(
            f"add: {name} ({cls}, family {config.suite.family(name)}; budget {budgets}) "
            f"-> {config.output}",
            file=sys.stderr,
            flush=True,
        )
