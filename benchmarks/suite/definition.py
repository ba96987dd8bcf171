"""The suite definition: experiments as data, read from a versioned YAML file.

A suite file (``geometry-v<N>.yml`` ship with the package; ``--suite FILE`` reads a user's own)
names the experiments (env id and keyword arguments, evaluation starts, quality measure and
competence threshold, training budget per algorithm or family, declared skips), the learners,
the checkpoint schedule, the measures that are scored and the optimal-policy band. Every key is
checked here, before anything runs: an unknown key is rejected by its name with the valid ones
listed. The format is documented in ``docs/suite.md``.
"""

from __future__ import annotations

import difflib
import math
import re
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any


def _newest_shipped() -> Path:
    """Return the shipped ``geometry-v<N>.yml`` with the highest N (the default suite)."""
    files = Path(__file__).parent.glob("geometry-v*.yml")
    return max(files, key=lambda p: int(p.stem.rsplit("-v", 1)[1]))


#: The suite ``smembed suite`` runs by default: the newest that ships with the package (older
#: versions ship beside it and stay loadable and reportable by path).
DEFAULT_SUITE = _newest_shipped()

#: Reference policies measured on every experiment: the random walk (the scale's 0), the
#: oracle, and (suites with a ``band``) the optimal policies with random tie-breaks.
RANDOM, ORACLE, BAND = "random", "oracle", "optimal"
#: The pose echo (:class:`smembed.embedding.nulls.PoseEchoPolicy`): a null model a levels-format
#: suite measures on every experiment and seed, beside each learner's untrained policy.
ECHO = "echo"
REFERENCES = (RANDOM, ORACLE, BAND, ECHO)
#: Quality columns an experiment may score policies by. ``normalized_score`` is computed at
#: report time: ``(mean_score - random) / (oracle - random)`` on the same experiment and seed.
QUALITIES = ("optimality", "mean_score", "success_rate", "normalized_score")
NORMALIZED = "normalized_score"

_TOP_KEYS = set(
    "name version description seeds algorithms families checkpoints measures band quick "
    "experiments reading margin learners".split()
)
_QUICK_KEYS = {"experiments", "algorithms", "seeds", "budget_scale"}
_BAND_KEYS = {"policies"}
_READING_KEYS = set(
    "levels primary snapshots coarse spacing_check landing_check bridge_steps "
    "bridge_tolerance".split()
)
_MARGIN_KEYS = {"floor", "fresh_starts"}
_LEARNER_KEYS = {"class", "family", "budget"}
#: What a learner's name in the tables may be (a suite file's ``learners``, ``suite add --name``).
LEARNER_NAME = re.compile(r"[a-z][a-z0-9_.+-]*\Z")
_EXPERIMENT_KEYS = set(
    "description env env_kwargs starts quality competence budget hyperparams skip levels".split()
)
#: Budget of an algorithm that no family lists.
DEFAULT_FAMILY = "default"
_DEFAULT_BUDGET = 10_000


class SuiteError(ValueError):
    """A suite file, or a request against it, is invalid (the message names what and where)."""


@dataclass(frozen=True)
class Experiment:
    """One world of the suite."""

    id: str
    env: str
    env_kwargs: dict[str, Any]
    starts: int | None
    """Evaluation starts per seed: None for the env's default set (GridWorld: every free cell)."""
    quality: str
    """The policy-quality column this experiment reports (:data:`QUALITIES`)."""
    budget: dict[str, int]
    """Training budget per algorithm or family (timesteps; LSPI: samples); an algorithm's own
    key wins over its family's."""
    hyperparams: dict[str, dict[str, Any]] = field(default_factory=dict)
    """Per-algorithm overrides of ``benchmarks/hyperparams/<algo>.yml``."""
    skip: dict[str, str] = field(default_factory=dict)
    """Algorithms not run here, with the reason."""
    description: str = ""
    competence: float | None = None
    """Threshold on ``quality``: a trial is competent from its first checkpoint at or above it
    (None in suites of the first format, which score the final checkpoint)."""
    levels: dict[str, float] = field(default_factory=dict)
    """Quality levels a run is read at (suites with ``reading``), in rising order; the
    suite's ``reading.primary`` level is ``competence``."""


@dataclass(frozen=True)
class Reading:
    """How a suite with ``reading`` reads its runs: at quality levels (docs/suite.md).

    Each run is read where its quality first reaches each level, by interpolation between the
    two policy snapshots around it (:mod:`embedding.reading`; with ``bridge_steps``, between
    policies found between them: :mod:`embedding.bridges`). A field marked ``since`` enters a
    trial's definition only where it is not its default, so older runs keep theirs.
    """

    levels: dict[str, float]
    """Default levels, name -> value (an experiment's ``levels`` and ``competence`` override)."""
    primary: str
    """The level whose geometry is the leaderboard's primary column and verdict."""
    snapshots: int = 100
    """Policy snapshots kept over a run (one every 1 % of the budget)."""
    coarse: int = 10
    """Quality is first evaluated on every ``coarse``-th snapshot, then bisected."""
    floor: float = 0.01
    """The smallest margin (geometry scale) under which two learners are within the spread."""
    fresh_starts: int = 5
    """Oracle measurements on fresh draws of starts per experiment and seed (the
    measurement's own spread; 0: none)."""
    spacing_check: bool = field(default=False, metadata={"report_only": True})
    """Whether a verdict of knowing more must also be the verdict on every other snapshot
    (:data:`~smembed.benchmarks.suite.reading.SPACING_RULE`; geometry-v4 and later)."""
    landing_check: bool = field(default=False, metadata={"report_only": True})
    """Whether a verdict must clear the margin after what its reads' landing points could add
    (:data:`~smembed.benchmarks.suite.reading.LANDING_CHECK`; geometry-v5 and later)."""
    bridge_steps: int = field(default=0, metadata={"since": 5})
    """Quality rollouts per wide bracket searching it for a policy at its level (0: none)."""
    bridge_tolerance: float = field(default=0.01, metadata={"since": 5})
    """How far above a level a policy may be to be read as at it."""


@dataclass(frozen=True)
class Suite:
    """A parsed, validated suite file."""

    name: str
    version: int
    seeds: int
    algorithms: tuple[str, ...]
    families: dict[str, str]
    """Algorithm -> family."""
    checkpoints: int
    measures: tuple[str, ...]
    experiments: dict[str, Experiment]
    quick_experiments: tuple[str, ...]
    quick_algorithms: tuple[str, ...]
    quick_seeds: int
    quick_budget_scale: float
    path: str
    description: str = ""
    band: int = 0
    """Optimal policies with random tie-breaks per experiment and seed (0: no band)."""
    reading: Reading | None = None
    """Suites of the levels format (geometry-v3): how runs are read; None before."""
    learners: dict[str, str] = field(default_factory=dict)
    """Plug-in learners by their name in the tables -> the class each is built from
    (``package.module:ClassName``; the file's ``learners``)."""

    @property
    def levels_format(self) -> bool:
        """Whether runs are read at quality levels (``reading``; geometry-v3 and later)."""
        return self.reading is not None

    @property
    def bridged(self) -> bool:
        """Whether wide brackets are narrowed by bridges (``reading.bridge_steps`` above 0)."""
        return self.reading is not None and self.reading.bridge_steps > 0

    @property
    def competence(self) -> bool:
        """Whether the suite declares competence thresholds (the geometry-v1 format).

        Its report reads geometry at competence on the 1 - E / E_random scale.
        """
        return any(e.competence is not None for e in self.experiments.values())

    @property
    def references(self) -> tuple[str, ...]:
        """The reference policies a run measures on every experiment and seed."""
        refs = (RANDOM, ORACLE, BAND) if self.band else (RANDOM, ORACLE)
        return (*refs, ECHO) if self.levels_format else refs

    @property
    def tag(self) -> str:
        """``name-v<version>``: what a results folder is made of."""
        return f"{self.name}-v{self.version}"

    def family(self, algo: str) -> str:
        """Return the budget family of an algorithm (``default`` for one no family lists)."""
        return self.families.get(algo.lower(), DEFAULT_FAMILY)

    def budget(self, experiment: str, algo: str, scale: float = 1.0) -> int:
        """Training budget of ``algo`` on ``experiment``, times ``scale`` (at least 1).

        The algorithm's own key first, then its family's, then ``default``.
        """
        exp = self.experiments[experiment]
        fam = self.family(algo)
        base = exp.budget.get(algo.lower())
        if base is None:
            base = exp.budget.get(fam, exp.budget.get(DEFAULT_FAMILY, _DEFAULT_BUDGET))
        return max(1, round(base * scale))

    def select(
        self,
        experiments: list[str] | None = None,
        algorithms: list[str] | None = None,
        seeds: int | None = None,
        quick: bool = False,
    ) -> tuple[list[str], list[str], int, float]:
        """Experiments, algorithms, seeds and budget scale of a run; bad names raise.

        Raises
        ------
        SuiteError
            An experiment id the suite does not have (``--experiments``), seeds < 1
            (``--seeds``). Algorithm names are checked by the runner against the registry.
        """
        exps = list(experiments or (self.quick_experiments if quick else self.experiments))
        for e in exps:
            if e not in self.experiments:
                raise SuiteError(
                    f"--experiments must name experiments of {self.tag} "
                    f"({', '.join(self.experiments)}); got {e!r}.{_hint(e, self.experiments)}"
                )
        algos = list(algorithms or (self.quick_algorithms if quick else self.algorithms))
        n = seeds if seeds is not None else (self.quick_seeds if quick else self.seeds)
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise SuiteError(f"--seeds must be an int >= 1; got {n!r}.")
        return exps, algos, n, (self.quick_budget_scale if quick else 1.0)


def _hint(name: str, options: Any) -> str:
    close = difflib.get_close_matches(str(name), list(options), n=2, cutoff=0.5)
    return f" Did you mean {' or '.join(map(repr, close))}?" if close else ""


def _check_keys(table: Any, allowed: set[str], where: str, fold: bool = False) -> dict[str, Any]:
    """Return ``table`` if it is a mapping whose keys are all ``allowed`` (case-blind: ``fold``)."""
    if not isinstance(table, dict):
        raise SuiteError(f"{where} must be a mapping; got {type(table).__name__}.")
    known = {str(a).lower() for a in allowed} if fold else allowed
    for key in table:
        if (str(key).lower() if fold else key) not in known:
            raise SuiteError(
                f"{where} has an unknown key {key!r}; valid keys: {', '.join(sorted(allowed))}."
                f"{_hint(key, allowed)}"
            )
    return table


def _int(value: Any, where: str, low: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < low:
        raise SuiteError(f"{where} must be an int >= {low}; got {value!r}.")
    return value


def _names(value: Any, where: str) -> tuple[str, ...]:
    if not isinstance(value, list) or not value or not all(isinstance(v, str) for v in value):
        raise SuiteError(f"{where} must be a non-empty list of names; got {value!r}.")
    return tuple(value)


def _competence(t: dict[str, Any], quality: str, where: str) -> float | None:
    value = t.get("competence")
    return None if value is None else _level_value(value, quality, f"{where}.competence")


def _levels(raw: Any, quality: str, where: str) -> dict[str, float]:
    """Check a ``levels`` mapping (name -> value on the quality's scale)."""
    if not isinstance(raw, dict) or not raw:
        raise SuiteError(f"{where}.levels must map level names to values; got {raw!r}.")
    out = {}
    for name, value in raw.items():
        if not isinstance(name, str) or not name.isidentifier():
            raise SuiteError(f"{where}.levels: a level name must be an identifier; got {name!r}.")
        out[name] = _level_value(value, quality, f"{where}.levels.{name}")
    return out


def _level_value(value: Any, quality: str, where: str) -> float:
    bounded = quality != "mean_score"  # SPL, success rate and the normalised score: (0, 1]
    ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
    if not ok or (bounded and not 0 < value <= 1):
        want = "a number in (0, 1]" if bounded else "a finite number"
        raise SuiteError(f"{where} must be {want} (on {quality}); got {value!r}.")
    return float(value)


def _experiment(eid: str, raw: Any, budget_keys: set[str], where: str) -> Experiment:
    t = _check_keys(raw, _EXPERIMENT_KEYS, where)
    for key in ("env", "budget", "quality"):
        if key not in t:  # quality too: it decides what the scores mean, so no default
            raise SuiteError(f"{where} needs the key {key!r}.")
    if not isinstance(t["env"], str):
        raise SuiteError(f"{where}.env must be a gymnasium id; got {t['env']!r}.")
    kwargs = t.get("env_kwargs") or {}
    if not isinstance(kwargs, dict):
        raise SuiteError(f"{where}.env_kwargs must be a mapping; got {kwargs!r}.")
    starts = t.get("starts", "all")
    if starts != "all":
        starts = _int(starts, f"{where}.starts", 2)
    quality = t["quality"]
    if quality not in QUALITIES:
        raise SuiteError(f"{where}.quality must be one of {QUALITIES}; got {quality!r}.")
    budget = _check_keys(t["budget"], budget_keys | {DEFAULT_FAMILY}, f"{where}.budget", fold=True)
    budget = {k.lower(): _int(v, f"{where}.budget.{k}", 1) for k, v in budget.items()}
    hyper = t.get("hyperparams") or {}
    if not isinstance(hyper, dict) or not all(isinstance(v, dict) for v in hyper.values()):
        raise SuiteError(f"{where}.hyperparams must map algorithms to mappings; got {hyper!r}.")
    skip = t.get("skip") or {}
    if not isinstance(skip, dict) or not all(isinstance(v, str) and v for v in skip.values()):
        raise SuiteError(f"{where}.skip must map algorithms to a reason; got {skip!r}.")
    return Experiment(
        id=eid,
        env=t["env"],
        env_kwargs=dict(kwargs),
        starts=None if starts == "all" else starts,
        quality=quality,
        budget=budget,
        hyperparams={k.lower(): dict(v) for k, v in hyper.items()},
        skip={k.lower(): v for k, v in skip.items()},
        description=str(t.get("description", "")),
        competence=_competence(t, quality, where),
        levels=_levels(t["levels"], quality, where) if t.get("levels") is not None else {},
    )


def _learners(
    raw: Any, families: set[str], experiments: set[str], where: str
) -> dict[str, dict[str, Any]]:
    """Check ``learners``: name -> ``class``, ``family``, ``budget`` (int, or experiment -> int)."""
    out: dict[str, dict[str, Any]] = {}
    for name, entry in _check_keys(raw or {}, set(raw or {}), f"{where}: learners").items():
        w = f"{where}: learners.{name}"
        if not isinstance(name, str) or not LEARNER_NAME.match(name):
            raise SuiteError(
                f"{where}: learners: a learner's name must be lower case letters, digits and "
                f"'_.+-', starting with a letter (it is its key in the tables); got {name!r}."
            )
        if name in REFERENCES or name in families or name == DEFAULT_FAMILY:
            raise SuiteError(f"{w}: {name!r} is a reference or budget family; choose another.")
        e = _check_keys(entry, _LEARNER_KEYS, w)
        cls = e.get("class")
        if not isinstance(cls, str) or cls.count(":") != 1 or not all(cls.split(":")):
            raise SuiteError(f"{w}.class must be 'package.module:ClassName'; got {cls!r}.")
        family = e.get("family")
        if family is not None and family not in (valid := families | {DEFAULT_FAMILY}):
            raise SuiteError(f"{w}.family must be a family of the file ({', '.join(sorted(valid))})"
                             f"; got {family!r}.{_hint(str(family), families)}")  # fmt: skip
        budget = e.get("budget")
        if isinstance(budget, dict):
            budget = _check_keys(budget, experiments, f"{w}.budget")
            budget = {str(k): _int(v, f"{w}.budget.{k}", 1) for k, v in budget.items()}
        elif budget is not None:
            budget = _int(budget, f"{w}.budget", 1)
        out[name] = {"class": cls, "family": family, "budget": budget}
    return out


def _with_learners(exp: Experiment, learners: dict[str, dict[str, Any]]) -> Experiment:
    """Return ``exp`` with each learner's entries under its name.

    Its budget: the experiment's key for its name, else for its class, else the learner's
    ``budget`` (else its family's). Its hyperparameters and skip: its name's, else its class's.
    """
    budget, hyper, skip = {**exp.budget}, dict[str, Any](exp.hyperparams), dict[str, Any](exp.skip)
    for name, entry in learners.items():
        cls, given = entry["class"].lower(), entry["budget"]
        given = given.get(exp.id) if isinstance(given, dict) else given
        own = budget.get(name, budget.get(cls, given))
        if own is not None:
            budget[name] = own
        for table in (hyper, skip):
            if name not in table and cls in table:
                table[name] = table[cls]
    return replace(exp, budget=budget, hyperparams=hyper, skip=skip)


def _families(fam_raw: dict[str, Any], where: str) -> dict[str, str]:
    """Map each algorithm (lower case) to its family."""
    return {
        a.lower(): fam
        for fam, algos in fam_raw.items()
        for a in _names(algos, f"{where}: families.{fam}")
    }


def _competence_declared(experiments: dict[str, Any], where: str) -> list[str]:
    """Return the experiments with a competence threshold: all of them or none (else SuiteError)."""
    declared = [e.id for e in experiments.values() if e.competence is not None]
    if declared and len(declared) < len(experiments):
        missing = next(e for e in experiments if e not in declared)
        raise SuiteError(
            f"{where}: experiments[{missing!r}] needs the key 'competence' (a threshold on its "
            f"quality), as {declared[0]!r} has one: declare it for every experiment or for none."
        )
    return declared


def _band(t: dict[str, Any], declared: list[str], where: str) -> int:
    """Return the number of optimal policies of the reference band (0: none), checked."""
    band = _check_keys(t.get("band") or {}, _BAND_KEYS, f"{where}: band")
    n_band = _int(band.get("policies", 0), f"{where}: band.policies", 0) if band else 0
    if band and n_band < 2:
        raise SuiteError(f"{where}: band.policies must be an int >= 2; got {n_band!r}.")
    if n_band and not declared:
        raise SuiteError(
            f"{where}: band needs competence thresholds (the key 'competence' in every "
            "experiment): the band is read on the 1 - E / E_random scale of that format."
        )
    return n_band


def _reading(t: dict[str, Any], where: str) -> Reading | None:
    """Return the suite's :class:`Reading` (None without a ``reading`` key), checked."""
    if t.get("reading") is None:
        if t.get("margin") is not None:
            raise SuiteError(f"{where}: margin needs a reading (the key 'reading').")
        return None
    r = _check_keys(t["reading"], _READING_KEYS, f"{where}: reading")
    m = _check_keys(t.get("margin") or {}, _MARGIN_KEYS, f"{where}: margin")
    if "levels" not in r or "primary" not in r:
        raise SuiteError(f"{where}: reading needs the keys 'levels' and 'primary'.")
    levels = _levels(r["levels"], "normalized_score", f"{where}: reading")
    primary = r["primary"]
    if primary not in levels:
        raise SuiteError(
            f"{where}: reading.primary must name a level ({', '.join(levels)}); got {primary!r}."
            f"{_hint(str(primary), levels)}"
        )
    floor = m.get("floor", 0.01)
    if isinstance(floor, bool) or not isinstance(floor, (int, float)) or not 0 <= floor < 1:
        raise SuiteError(f"{where}: margin.floor must be a number in [0, 1); got {floor!r}.")
    spacing, landing = r.get("spacing_check", False), r.get("landing_check", False)
    for key, value in (("spacing_check", spacing), ("landing_check", landing)):
        if not isinstance(value, bool):
            raise SuiteError(f"{where}: reading.{key} must be true or false; got {value!r}.")
    tolerance = r.get("bridge_tolerance", 0.01)
    if (
        isinstance(tolerance, bool)
        or not isinstance(tolerance, (int, float))
        or not 0 < tolerance < 1
    ):
        raise SuiteError(
            f"{where}: reading.bridge_tolerance must be a number in (0, 1); got {tolerance!r}."
        )
    return Reading(
        levels=levels,
        primary=primary,
        snapshots=_int(r.get("snapshots", 100), f"{where}: reading.snapshots", 2),
        coarse=_int(r.get("coarse", 10), f"{where}: reading.coarse", 1),
        floor=float(floor),
        fresh_starts=_int(m.get("fresh_starts", 5), f"{where}: margin.fresh_starts", 0),
        spacing_check=spacing,
        landing_check=landing,
        bridge_steps=_int(r.get("bridge_steps", 0), f"{where}: reading.bridge_steps", 0),
        bridge_tolerance=float(tolerance),
    )


def _with_levels(exp: Experiment, reading: Reading, where: str) -> Experiment:
    """Return the experiment with its levels resolved: the suite's, its own, its competence.

    The experiment's ``competence`` (when given) is the primary level; every level is checked
    on the experiment's quality scale, and the levels are kept in rising order.
    """
    levels = {**reading.levels, **exp.levels}
    if exp.competence is not None:
        levels[reading.primary] = exp.competence
    for name, value in levels.items():
        _level_value(value, exp.quality, f"{where}: experiments[{exp.id!r}].levels.{name}")
    ordered = dict(sorted(levels.items(), key=lambda kv: kv[1]))
    if len(set(ordered.values())) < len(ordered):
        raise SuiteError(
            f"{where}: experiments[{exp.id!r}] has two levels at one value: {ordered!r}."
        )
    return replace(exp, levels=ordered, competence=levels[reading.primary])


def parse_suite(raw: Any, path: str = "<suite>") -> Suite:
    """Validate a suite mapping (the YAML's content) and return the :class:`Suite`.

    Raises
    ------
    SuiteError
        With the key path (``experiments['grid/open'].budget``) of the first bad entry.
    """
    where = f"--suite {path}"
    if isinstance(raw, dict):  # ``x-`` keys hold YAML anchors for reuse (docker-compose's idiom)
        raw = {k: v for k, v in raw.items() if not str(k).startswith("x-")}
    t = _check_keys(raw, _TOP_KEYS, where)
    for key in ("name", "version", "experiments"):
        if key not in t:
            raise SuiteError(f"{where} needs the key {key!r}.")
    version = _int(t["version"], f"{where}: version", 0)
    fam_raw = _check_keys(t.get("families") or {}, set(t.get("families") or {}), f"{where}")
    families = _families(fam_raw, where)
    exps_raw = t["experiments"]
    if not isinstance(exps_raw, dict) or not exps_raw:
        raise SuiteError(f"{where}: experiments must be a non-empty mapping of id -> experiment.")
    quick = _check_keys(t.get("quick") or {}, _QUICK_KEYS, f"{where}: quick")
    algorithms = _names(t.get("algorithms", ["lspi", "ppo"]), f"{where}: algorithms")
    learners = _learners(t.get("learners"), set(fam_raw), set(map(str, exps_raw)), where)
    # budget keys: a family, or an algorithm the file names (its own key wins), as it spells
    # them (compared case-blind: a plug-in's class keeps its capitals)
    named = {*(a for members in fam_raw.values() for a in members), *algorithms, *learners,
             *(e["class"] for e in learners.values())}  # fmt: skip
    if isinstance(quick.get("algorithms"), list):
        named |= {str(a) for a in quick["algorithms"]}
    experiments = {
        str(eid): _experiment(str(eid), e, set(fam_raw) | named, f"{where}: experiments[{eid!r}]")
        for eid, e in exps_raw.items()
    }
    experiments = {k: _with_learners(e, learners) for k, e in experiments.items()}
    for name, entry in learners.items():  # a learner's family: its own, else its class's
        families[name] = entry["family"] or families.get(entry["class"].lower(), DEFAULT_FAMILY)
    reading = _reading(t, where)
    if reading is not None:
        experiments = {k: _with_levels(e, reading, where) for k, e in experiments.items()}
    elif any(e.levels for e in experiments.values()):
        eid = next(k for k, e in experiments.items() if e.levels)
        raise SuiteError(
            f"{where}: experiments[{eid!r}].levels needs a reading (the key 'reading')."
        )
    n_band = _band(t, _competence_declared(experiments, where), where)
    q_exps = _names(quick.get("experiments", list(experiments)[:2]), f"{where}: quick.experiments")
    for e in q_exps:
        if e not in experiments:
            raise SuiteError(f"{where}: quick.experiments names {e!r}, which is no experiment.")
    scale = quick.get("budget_scale", 0.1)
    if isinstance(scale, bool) or not isinstance(scale, (int, float)) or not 0 < scale <= 1:
        raise SuiteError(f"{where}: quick.budget_scale must be in (0, 1]; got {scale!r}.")
    measures = _names(t.get("measures", ["procrustes_error"]), f"{where}: measures")
    return Suite(
        name=str(t["name"]),
        version=version,
        seeds=_int(t.get("seeds", 3), f"{where}: seeds", 1),
        algorithms=algorithms,
        families=families,
        checkpoints=_int(t.get("checkpoints", 4), f"{where}: checkpoints", 1),
        measures=measures,
        experiments=experiments,
        quick_experiments=q_exps,
        quick_algorithms=_names(
            quick.get("algorithms", list(algorithms)), f"{where}: quick.algorithms"
        ),
        quick_seeds=_int(quick.get("seeds", 1), f"{where}: quick.seeds", 1),
        quick_budget_scale=float(scale),
        path=path,
        description=str(t.get("description", "")),
        band=n_band,
        reading=reading,
        learners={name: entry["class"] for name, entry in learners.items()},
    )


def shipped(name: str | Path) -> Path | None:
    """Return the shipped suite file a bare name stands for (``geometry-v3``), or None.

    A path that exists is never a name: ``--suite geometry-v3`` reads the shipped file only when
    there is no file of that name where the command runs.
    """
    text = str(name)
    if Path(text).exists() or "/" in text or "\\" in text:
        return None
    f = DEFAULT_SUITE.parent / (text if text.endswith(".yml") else f"{text}.yml")
    return f if f.is_file() and f.stem.startswith("geometry-v") else None


def load_suite(path: str | Path | None = None) -> Suite:
    """Read and validate a suite file (default: :data:`DEFAULT_SUITE`, the newest shipped).

    Raises
    ------
    SuiteError
        A missing or unreadable file (``--suite``), YAML errors, or an invalid entry.
    """
    import yaml

    p = DEFAULT_SUITE if path is None else shipped(path) or Path(path)
    if not p.is_file():
        what = "is a directory" if p.is_dir() else "does not exist"
        names = ", ".join(sorted(f.stem for f in DEFAULT_SUITE.parent.glob("geometry-v*.yml")))
        raise SuiteError(
            f"--suite must be a suite YAML file or a shipped suite's name ({names}); "
            f"{str(p)!r} {what}."
        )
    try:
        raw = yaml.safe_load(p.read_bytes().decode("utf-8"))
    except UnicodeDecodeError as e:
        raise SuiteError(f"--suite {p} must be a YAML file; byte {e.start} is not UTF-8.") from e
    except yaml.YAMLError as e:
        raise SuiteError(f"--suite {p}: not valid YAML: {' '.join(str(e).split())}") from e
    return parse_suite(raw, str(p))


def scaled(suite: Suite, **changes: Any) -> Suite:
    """Return a copy of ``suite`` with fields replaced (tests and benchmarks shrink suites)."""
    return replace(suite, **changes)
