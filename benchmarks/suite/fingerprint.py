"""What a trial ran with: the suite definition that shapes its result, recorded per trial.

:func:`definition` gives, for one trial, a flat mapping from each field that can change its
result, named as the suite file spells it (``experiments['grid/open'].competence``,
``experiments['grid/open'].budget.lspi``, ``checkpoints``, ``measures``, ``reading.levels``), to
its value. It is derived from the parsed dataclasses (:class:`~.definition.Suite`,
:class:`~.definition.Experiment`, :class:`~.trial.TrialSpec` and any dataclass inside them), so
a field added to them later is part of it with nothing changed here; what is left out is named
in :data:`SUITE_OUT`, :data:`EXPERIMENT_OUT` and :data:`SPEC_OUT` (names, descriptions, where the
file is, what a run selects: none of them changes a trial's rows or scores). Fields keyed by
algorithm (:data:`PER_ALGORITHM`: the budget, the hyperparameters, the skips) hold the trial's
algorithm's entry only, the budget as the trial runs it (scaled by ``quick.budget_scale`` in a
``--quick`` run), so that changing PPO's budget leaves LSPI's trials as they were. A learner's
definition also holds the entry of its hyperparameter file (``benchmarks/hyperparams/``) that the
trial merges, as written, under ``hyperparams file <algo>.yml[<env>]`` (:data:`ENTRY`; without
``n_timesteps``, which the suite's budget replaces): editing it between a run and its
``--resume`` would otherwise mix trials of two settings in one folder without a word.

:func:`fingerprint` is a short hash of it: ``trials.csv`` records one per trial (column
``definition``) and ``definitions.json`` (:data:`DEFINITIONS`) the mapping behind each, so that
:func:`compare` can name the first field that differs, the folder's value and the new one.
Definitions recorded before the entries were (v4's and older folders) lack them; :func:`compare`
then compares the rest, and so does a report (the files are not the folder's: editing an entry
after a run changes no row it wrote).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from pathlib import Path
from typing import Any

from smembed.benchmarks.common.io import write_text_atomic
from smembed.benchmarks.suite.definition import BAND, REFERENCES, Suite, SuiteError
from smembed.benchmarks.suite.trial import TrialSpec

#: The file of a run folder that holds the definition behind each fingerprint.
DEFINITIONS = "definitions.json"
#: The column of ``trials.csv`` that holds a trial's fingerprint.
COLUMN = "definition"

#: Suite fields that change no trial's result: its name and version (compared as the folder's
#: tag), its text, where it was read from, and what a run selects (the experiments are the
#: trials' own, the families and the quick scale are in each trial's resolved budget).
SUITE_OUT = frozenset(
    {"name", "version", "description", "path", "seeds", "algorithms", "families",
     "experiments", "quick_experiments", "quick_algorithms", "quick_seeds",
     "quick_budget_scale", "learners"}
)  # fmt: skip
#: Experiment fields that change no result: its id (part of the trial's key) and its text.
EXPERIMENT_OUT = frozenset({"id", "description"})
#: Trial fields that are its key (the experiment's fields are listed apart; the budget is
#: the experiment's ``budget`` entry); a plug-in's class (``learner``, the suite's
#: ``learners``) is ``trial.learner`` where it is set, so other trials' definitions lack it.
SPEC_OUT = frozenset({"experiment", "algo", "seed", "budget", "learner"})
#: Experiment fields keyed by algorithm or family: a trial's definition holds its own entry.
PER_ALGORITHM = frozenset({"budget", "hyperparams", "skip"})
#: How a learner's definition names its hyperparameter file's entry (``... ppo.yml[GridWorld-v0]``).
ENTRY = "hyperparams file "


def _plain(value: Any) -> Any:
    """``value`` as JSON data (tuples as lists, dataclasses as mappings)."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: _plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, Path):
        return str(value)
    return value


def _put(out: dict[str, Any], name: str, value: Any) -> None:
    """Add ``value`` under ``name``; a dataclass's fields one by one (``reading.levels``)."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        for f in dataclasses.fields(value):
            v = getattr(value, f.name)
            if f.metadata.get("report_only"):  # how the report judges, not what a trial ran
                continue
            if "since" in f.metadata and v == f.default:  # added later: older runs lack it
                continue
            _put(out, f"{name}.{f.name}", v)
    else:
        out[name] = _plain(value)


def definition(suite: Suite, spec: TrialSpec, entries: bool = True) -> dict[str, Any]:
    """Every field of the suite that shapes this trial's result, by its name in the suite file.

    With ``entries`` (the default), a learner's also holds its hyperparameter file's entry
    (:data:`ENTRY`).
    """
    exp = spec.experiment
    where = f"experiments[{exp.id!r}]"
    algo = spec.algo.lower()
    out: dict[str, Any] = {}
    for f in dataclasses.fields(exp):
        if f.name in EXPERIMENT_OUT:
            continue
        value = getattr(exp, f.name)
        if f.name in PER_ALGORITHM:
            entry = spec.budget if f.name == "budget" else dict(value).get(algo)
            _put(out, f"{where}.{f.name}.{spec.algo}", entry)
        else:
            _put(out, f"{where}.{f.name}", value)
    for f in dataclasses.fields(suite):
        if f.name not in SUITE_OUT:
            _put(out, f.name, getattr(suite, f.name))
    for f in dataclasses.fields(spec):
        if f.name not in SPEC_OUT:
            _put(out, f"trial.{f.name}", getattr(spec, f.name))
    if spec.learner:
        out["trial.learner"] = spec.learner
    if entries and spec.algo not in REFERENCES:
        from smembed.benchmarks.train import file_entry

        name, entry = file_entry(spec.learner or spec.algo, exp.env)
        out[ENTRY + name] = _plain({k: v for k, v in entry.items() if k != "n_timesteps"})
    return out


def fingerprint(fields: dict[str, Any]) -> str:
    """Return the first 16 hex digits of SHA-256 over the canonical JSON of a definition."""
    text = json.dumps(fields, sort_keys=True, separators=(",", ":"), default=repr)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]


def spec_of(suite: Suite, experiment: str, algo: str, seed: int, scale: float) -> TrialSpec:
    """Return the trial (experiment, algo, seed) as the suite defines it (``scale``: quick's).

    The trial carries the suite's own value of every field the two dataclasses name alike
    (``checkpoints``, and ``reading`` where the suite has it), so a setting added to both
    reaches the trial, and its definition, with nothing changed here.
    """
    budget = 1 if algo in REFERENCES else suite.budget(experiment, algo, scale)
    policies = suite.band if algo == BAND else 0
    named = {f.name for f in dataclasses.fields(suite)} - {"experiments"}
    carried = {
        f.name: getattr(suite, f.name) for f in dataclasses.fields(TrialSpec) if f.name in named
    }
    learner = suite.learners.get(algo)
    return TrialSpec(
        suite.experiments[experiment], algo, seed, budget, policies=policies, learner=learner,
        **carried,
    )  # fmt: skip


def read_definitions(folder: Path) -> dict[str, dict[str, Any]]:
    """``definitions.json`` of a run folder ({} when there is none or it cannot be read)."""
    path = folder / DEFINITIONS
    try:
        data = json.loads(path.read_bytes().decode("utf-8"))
    except (OSError, UnicodeDecodeError, ValueError):
        return {}
    return data if isinstance(data, dict) else {}


def write_definitions(folder: Path, definitions: dict[str, dict[str, Any]]) -> None:
    """Rewrite ``definitions.json`` atomically (every fingerprint the folder's trials hold)."""
    text = json.dumps(definitions, indent=1, sort_keys=True, default=repr)
    write_text_atomic(folder / DEFINITIONS, text + "\n")


def _show(value: Any) -> str:
    text = json.dumps(value, sort_keys=True, default=repr)
    return text if len(text) <= 120 else text[:117] + "..."


def difference(
    old: dict[str, Any], new: dict[str, Any], entries: bool = True
) -> tuple[str, Any, Any] | None:
    """Return the first field (in the new definition's order) whose values differ, and both.

    A field one of them lacks is ``<not set>`` there. Hyperparameter files' entries
    (:data:`ENTRY`) count only with ``entries`` and where ``old`` has one (else it was recorded
    before entries were).
    """
    missing = "<not set>"
    with_entries = entries and any(k.startswith(ENTRY) for k in old)
    for name in [*new, *(k for k in old if k not in new)]:
        if name.startswith(ENTRY) and not with_entries:
            continue
        a, b = old.get(name, missing), new.get(name, missing)
        if a != b:
            return name, a, b
    return None


def compare(
    suite: Suite,
    trials: dict[str, dict[str, str]],
    recorded: dict[str, dict[str, Any]],
    scale: float,
    folder_was: str,
    new_is: str,
    entries: bool = True,
) -> str | None:
    """Return the first trial whose recorded definition the suite no longer gives (one line).

    Parameters
    ----------
    suite : Suite
        The definition to check against.
    trials : dict
        ``trials.csv``'s finished trials (id -> row) that record a fingerprint.
    recorded : dict
        ``definitions.json``: fingerprint -> definition.
    scale : float
        The budget scale of the run (``quick.budget_scale`` for a ``--quick`` run, else 1).
    folder_was, new_is : str
        How to name the two sides (``ran with`` / ``--suite FILE gives``).
    entries : bool
        Compare the hyperparameter files' entries too (a resume: they are what its new trials
        would run with); a report does not (they are not the folder's).

    Returns
    -------
    str or None
        ``trial X: <field> <folder_was> <old>; <new_is> <new>`` (None when every trial's
        definition is the suite's).
    """
    for tid, row in trials.items():
        eid, algo = row["experiment"], row["algo"]
        if eid not in suite.experiments:
            return f"trial {tid}: experiments[{eid!r}] {folder_was} an experiment; {new_is} none"
        try:
            new = definition(suite, spec_of(suite, eid, algo, int(row["seed"]), scale), entries)
        except (KeyError, ValueError) as e:  # pragma: no cover - a table checked before
            raise SuiteError(f"trial {tid}: cannot be defined by {suite.tag} ({e}).") from e
        print_ = row.get(COLUMN, "")
        if fingerprint(new) == print_:
            continue
        old = recorded.get(print_)
        if old is None:
            return (
                f"trial {tid}: its definition {print_} is not in {DEFINITIONS} (so which field "
                f"changed is unknown); {new_is} {fingerprint(new)}"
            )
        diff = difference(old, new, entries)
        if diff is None:  # equal but for an entry recorded on one side only
            continue
        name, a, b = diff
        return f"trial {tid}: {name} {folder_was} {_show(a)}; {new_is} {_show(b)}"
    return None
