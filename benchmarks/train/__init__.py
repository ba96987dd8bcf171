"""``smembed train``: train an agent and log its sensorimotor embedding at every checkpoint.

Flags follow rl-baselines3-zoo's ``train.py``. The run folder is the zoo's
(``<log-folder>/<algo>/<env>_<n>/``) and holds the final model, ``config.yml``,
``embedding.csv`` (one row per checkpoint) and ``figures/``; TensorBoard logs go under
``--tensorboard-log``.

One source of flags (CleanRL's pattern): each field of :class:`TrainConfig` is a flag of the
same name, and :func:`add_arguments` and :func:`config_from_args` are generated from the
fields, so a new setting is one field with its help text, nothing else.

:func:`prepare` does the work in steps that each do one thing: :func:`resolve` checks the
configuration and fills in the hyperparameter file (nothing is built or written),
:func:`check_outputs_and_device`, :func:`make_envs` (which checks the env kwargs by making the
env), :func:`make_model`, :func:`make_embedding_callback`, then the run folder and
:func:`write_config`. Nothing is written before every check has passed.

What a run guarantees (``docs/reliability.md``): SIGINT and SIGTERM stop training at the next
step; the model is then saved (atomically: a temporary file in the run folder, then
``os.replace``) with the CSV complete up to the last checkpoint, and the process exits 130 or
143. ``<run>/status.yml`` says ``running``, ``completed``, ``interrupted`` or ``failed`` (and
why); a run that crashed saves no model, and a run in which no checkpoint could be measured is
``failed`` and exits 1.
"""

from __future__ import annotations

import argparse
import contextlib
import difflib
import inspect
import os
import signal
import tempfile
import time
import typing
from collections.abc import Iterator
from dataclasses import Field, asdict, dataclass, field, fields, replace
from pathlib import Path
from typing import Any

from smembed._checks import Int, OneOf, ParameterError, Real, check
from smembed.benchmarks.common.errors import UsageError
from smembed.benchmarks.common.io import (
    STATUS_FILE,  # noqa: F401  (re-exported: tests read a run's status through it)
    StopOnSignal,
    _yaml_safe,
    save_atomic,
    write_status,
)
from smembed.benchmarks.train.literal import parse_key_values, parse_value
from smembed.benchmarks.train.zoo_keys import SCHEDULE_KEYS, ZOO_KEYS, ZooKeys, resolve_zoo_keys

#: ``benchmarks/hyperparams/``: rl-baselines3-zoo-format files, one per algorithm.
HYPERPARAMS_DIR = Path(__file__).parent.parent / "hyperparams"


def _meta(help: str, short: str | None = None, **extra: Any) -> dict[str, Any]:
    """Describe a :class:`TrainConfig` field's flag: help, a short alias, argparse extras."""
    return {"help": help, "short": short, "argparse": extra}


def _flag(default: Any, help: str, short: str | None = None, **extra: Any) -> Any:
    """Make a :class:`TrainConfig` field with a default and its flag's :func:`_meta`."""
    return field(default=default, metadata=_meta(help, short, **extra))


@dataclass
class TrainConfig:
    """What ``smembed train`` runs: every field is the flag ``--<field-name>`` (``_`` as ``-``).

    A boolean field that defaults to True is the flag ``--no-<name>``; a dict field takes
    ``KEY:VALUE`` pairs (see :func:`parse_value`).
    """

    algo: str = _flag(
        "lspi",
        "lspi, ppo, dqn, a2c, sac, td3, ddpg, sb3-contrib names, or package.module:ClassName",
    )
    env: str = _flag("GridWorld-v0", "gymnasium id (ours need no prefix)")
    n_timesteps: int | None = _flag(
        None, "training budget (default: the hyperparameter file's; LSPI: samples)", short="-n"
    )
    seed: int = _flag(0, "seeds the model, the training env and the evaluation starts")
    env_kwargs: dict[str, Any] = field(
        default_factory=dict,
        metadata=_meta(
            "keyword arguments of gym.make (training and evaluation env), e.g. layout:barrier"
        ),
    )
    hyperparams: dict[str, Any] = field(
        default_factory=dict,
        metadata=_meta(
            "override the hyperparameter file's entry, e.g. gamma:0.95 "
            "policy_kwargs:'dict(net_arch=[64])'",
            short="-params",
        ),
    )
    eval_freq: int | None = _flag(
        None,
        "callback calls between embedding checkpoints "
        "(default: every iteration of a batch algorithm such as LSPI; 10 per run otherwise)",
    )
    n_eval_starts: int | None = _flag(None, "evaluation starts (default: the env's)")
    distance: str = _flag(
        "dtw",
        "trajectory distance of the embedding: dtw is the paper's, erp-cut the graded one "
        "(docs/measures.md)",
    )
    eval_max_steps: int | None = _flag(
        None, "step cap of the evaluation rollouts (default: the env's max_episode_steps)"
    )
    tensorboard_log: str | None = _flag(
        "logs/tensorboard", "TensorBoard folder ('' for none)", short="-tb"
    )
    log_folder: str = _flag("logs", "run folders go here", short="-f")
    progress: bool = _flag(False, "show a progress bar")
    device: str = _flag("cpu", "torch device")
    save_freq: int = _flag(-1, "checkpoint the model every N callback calls (-1: final model only)")
    vec_env: str = _flag(
        "dummy", "vectorised training env when n_envs > 1", choices=("dummy", "subproc")
    )
    figures: bool = _flag(True, "skip the figures (faster checkpoints)")
    num_threads: int = _flag(
        1, "torch threads; small networks run fastest on one (0 leaves torch's choice)"
    )
    verbose: int = _flag(1, "0 silent, 1 a row per checkpoint")
    conf_file: str | None = _flag(
        None,
        "hyperparameter YAML in the zoo's format (default: ours, hyperparams/<algo>.yml)",
        short="-conf",
    )


# -- safe, strict value parsing ------------------------------------------------------------------


# -- hyperparameters -----------------------------------------------------------------------------
def load_hyperparams(
    algo: str, env_id: str, directory: Path = HYPERPARAMS_DIR, conf_file: str | None = None
) -> dict[str, Any]:
    """Read the zoo-format entry for ``env_id`` (or ``default``) of ``<directory>/<algo>.yml``.

    With ``conf_file`` (``-conf``), that file instead; it must exist and have the entry.
    Values are parsed by :func:`parse_value` (never evaluated); :func:`raw_hyperparams` gives
    them as written, for the zoo's ``config.yml``.
    """
    name, entry = _entry(algo, env_id, directory, conf_file)
    return {
        k: parse_value(v, key=f"{name} {k}") if isinstance(v, str) and k != "policy" else v
        for k, v in entry.items()
    }


def raw_hyperparams(
    algo: str, env_id: str, directory: Path = HYPERPARAMS_DIR, conf_file: str | None = None
) -> dict[str, Any]:
    """Return the entry :func:`load_hyperparams` reads, with its values as written."""
    return dict(_entry(algo, env_id, directory, conf_file)[1])


def _entry(
    algo: str, env_id: str, directory: Path, conf_file: str | None
) -> tuple[str, dict[str, Any]]:
    import yaml

    path = directory / f"{algo}.yml" if conf_file is None else Path(conf_file)
    # a user's file is named by its flag, ours by its name
    what = f"hyperparameter file {path}" if conf_file is None else f"-conf {path}"
    if conf_file is not None and not path.is_file():
        kind = "a directory" if path.is_dir() else "no file"
        raise ValueError(f"-conf must be an existing YAML file; got {conf_file!r} ({kind}).")
    if not path.exists():
        return path.name, {}
    try:
        table = yaml.safe_load(path.read_bytes().decode("utf-8")) or {}
    except UnicodeDecodeError as e:
        raise ValueError(
            f"{what} must be a YAML file; byte {e.start} is not UTF-8 text ({e.reason})."
        ) from None
    except yaml.YAMLError as e:
        where = " ".join(str(e).split())  # PyYAML's message spans lines
        raise ValueError(f"{what} is not valid YAML: {where}") from None
    if not isinstance(table, dict):
        raise ValueError(f"{what} must map env ids to entries; got a {type(table).__name__}.")
    if conf_file is not None and env_id not in table and "default" not in table:
        raise ValueError(
            f"{what} has no entry for {env_id!r} and no 'default' "
            f"(entries: {', '.join(map(str, table))})."
        )
    entry = table.get(env_id, table.get("default", {})) or {}
    if not isinstance(entry, dict):
        raise ValueError(
            f"{what}: the entry for {env_id} must be a mapping of "
            f"hyperparameters; got a {type(entry).__name__}."
        )
    return path.name, entry


def hp_source(algo: str, conf_file: str | None) -> str:
    """Name the hyperparameter file that ``algo``'s values come from, for messages."""
    return Path(conf_file).name if conf_file else f"{algo}.yml"


# -- env checks ----------------------------------------------------------------------------------
def check_env_id(env_id: str) -> str:
    """Return the id if gymnasium knows it, else raise ``ValueError`` with the close matches."""
    import gymnasium as gym

    from smembed import envs  # registers ours
    from smembed.agents.registry import import_from_cwd
    from smembed.embedding import recipes  # registers the recipes' ids

    module, sep, bare = env_id.rpartition(":")
    if sep and module:  # gymnasium's "module:Id": import the module (from cwd too), then Id
        try:
            import_from_cwd(module)
        except ImportError as e:
            raise ValueError(f"env {env_id!r}: cannot import module {module!r} ({e}).") from e
        env_id = bare
    if env_id in gym.registry:
        return env_id
    close = difflib.get_close_matches(env_id, list(gym.registry), n=3, cutoff=0.5)
    hint = f" Did you mean {' or '.join(map(repr, close))}?" if close else ""
    ours = ", ".join(repr(i) for i in (*envs.ENV_IDS, *recipes.RECIPE_IDS))
    raise ValueError(f"env {env_id!r} is not registered (ours: {ours}).{hint}")


def next_run_folder(log_folder: str, algo: str, env_id: str) -> Path:
    """Make ``<log_folder>/<algo>/<env>_<n>``, ``n`` one more than the largest existing run.

    Two runs started together into one folder get two folders: ``mkdir`` either makes the
    folder or fails, and the loser takes the next number.
    """
    base = Path(log_folder) / algo
    base.mkdir(parents=True, exist_ok=True)
    ids = [
        int(p.name.rsplit("_", 1)[1])
        for p in base.glob(f"{env_id}_*")
        if p.name.rsplit("_", 1)[1].isdigit()
    ]
    n = max(ids, default=0) + 1
    while True:
        run = base / f"{env_id}_{n}"
        try:
            run.mkdir()
            return run
        except FileExistsError:
            n += 1


# -- the steps of prepare ------------------------------------------------------------------------
@dataclass(frozen=True)
class Settings:
    """A checked configuration with the hyperparameter file filled in (nothing built yet)."""

    config: TrainConfig
    algo_cls: type[Any]
    algo: str
    """Registry name (or the plug-in's ``module:Class``), as ``config.yml`` records it."""
    algo_label: str
    """Folder and TensorBoard name of the algorithm."""
    batch: bool
    """A batch algorithm (class attribute ``batch_learning``, e.g. LSPI): one plain env, one
    callback call per iteration."""
    policy: str
    n_timesteps: int
    n_envs: int
    eval_freq: int
    env_kwargs: dict[str, Any]
    hyperparams: dict[str, Any]
    zoo: ZooKeys = field(default_factory=lambda: ZooKeys())
    """The zoo's env and callback keys (``normalize``, ``env_wrapper``, ``frame_stack``,
    ``callback``), resolved."""
    saved_hyperparams: dict[str, Any] = field(default_factory=dict)
    """The entry as written plus the overrides: the zoo's ``<run>/<env>/config.yml``."""
    env_module: str | None = None
    """The module of ``--env module:Id`` (it registers the id), for worker processes to import."""


def resolve(config: TrainConfig) -> Settings:
    """Check ``config`` and merge it with the hyperparameter file; builds and writes nothing.

    Raises
    ------
    ValueError, TypeError, ImportError
        Unknown algorithm or env (with close matches) or a bad value, naming the setting.
    """
    from smembed.agents.registry import algorithm_name, resolve_algorithm
    from smembed.embedding.distances import DISTANCES

    _check_config(config)
    check("distance", config.distance, OneOf(tuple(DISTANCES)))
    algo_cls = resolve_algorithm(config.algo)
    algo = algorithm_name(algo_cls)
    algo_label = algo if ":" not in algo else algo_cls.__name__.lower()
    env_id = check_env_id(config.env)
    if config.eval_max_steps is not None and config.eval_max_steps < 1:
        raise ValueError(f"--eval-max-steps must be an int >= 1; got {config.eval_max_steps}.")

    hp = load_hyperparams(algo_label, env_id, conf_file=config.conf_file)
    saved_hp = raw_hyperparams(algo_label, env_id, conf_file=config.conf_file)
    saved_hp.update(config.hyperparams)
    _check_hyperparams(hp, where=f"{hp_source(algo_label, config.conf_file)} ")
    _check_hyperparams(config.hyperparams)
    hp.update(config.hyperparams)
    budget = hp.pop("n_timesteps", 10_000)
    n_timesteps = int(budget if config.n_timesteps is None else config.n_timesteps)
    policy = hp.pop("policy", None) or _default_policy(algo_cls)
    n_envs = int(hp.pop("n_envs", 1))
    env_kwargs = {**hp.pop("env_kwargs", {}), **config.env_kwargs}
    batch = bool(getattr(algo_cls, "batch_learning", False))
    eval_freq = config.eval_freq or (1 if batch else max(1, n_timesteps // (10 * n_envs)))
    zoo = resolve_zoo_keys(hp, batch=batch, algo=algo_label)
    _check_hyperparam_names(algo_cls, hp)
    saved_hp.update(n_timesteps=n_timesteps, policy=policy, n_envs=n_envs, env_kwargs=env_kwargs)
    return Settings(
        config=replace(config, env=env_id),
        algo_cls=algo_cls,
        algo=algo,
        algo_label=algo_label,
        batch=batch,
        policy=policy,
        n_timesteps=n_timesteps,
        n_envs=n_envs,
        eval_freq=eval_freq,
        env_kwargs=env_kwargs,
        hyperparams=hp,
        zoo=zoo,
        saved_hyperparams=dict(sorted(saved_hp.items())),
        env_module=config.env.rpartition(":")[0] or None,
    )


# -- rl-baselines3-zoo's keys --------------------------------------------------------------------


#: Types of the flags that argparse does not check when a script builds TrainConfig itself.
_CONFIG_RULES: dict[str, Any] = {
    "n_timesteps": Int(low=1, none=True),
    "seed": Int(),
    "eval_freq": Int(low=1, none=True),
    "n_eval_starts": Int(low=1, none=True),
    "save_freq": Int(),
    "vec_env": OneOf(("dummy", "subproc")),
    "num_threads": Int(low=0),
    "verbose": Int(low=0),
}

#: What the common SB3 hyperparameters must be (a callable, a schedule, is always accepted).
_HYPERPARAM_RULES: dict[str, Any] = {
    "n_timesteps": Int(low=1),
    "n_envs": Int(low=1),
    "learning_rate": Real(0, low_open=True),
    "gamma": Real(0, 1),
    "gae_lambda": Real(0, 1),
    "tau": Real(0, 1),
    "batch_size": Int(low=1),
    "n_steps": Int(low=1),
    "n_epochs": Int(low=1),
    "buffer_size": Int(low=1),
    "learning_starts": Int(low=0),
    "gradient_steps": Int(low=-1),
    "target_update_interval": Int(low=1),
    "max_grad_norm": Real(0, low_open=True),
    "exploration_fraction": Real(0, 1),
    "exploration_initial_eps": Real(0, 1),
    "exploration_final_eps": Real(0, 1),
}


def _check_config(config: TrainConfig) -> None:
    for name, must in _CONFIG_RULES.items():
        check(name, getattr(config, name), must)


def _check_hyperparams(hp: dict[str, Any], where: str = "") -> None:
    """Check the values of the common hyperparameters; ``where`` prefixes the names (a file)."""
    for name, must in _HYPERPARAM_RULES.items():
        value = hp.get(name)
        if name in SCHEDULE_KEYS and isinstance(value, str) and value.startswith("lin_"):
            continue  # a zoo schedule, checked by resolve_zoo_keys
        if name in hp and not callable(value):
            check(where + name, hp[name], must)
    for name in ("policy_kwargs", "env_kwargs"):
        if name in hp and not isinstance(hp[name], dict):
            raise ParameterError(where + name, "a dict, e.g. dict(net_arch=[64])", hp[name])


def _check_hyperparam_names(algo_cls: type[Any], hp: dict[str, Any]) -> None:
    """Unknown names are errors with close matches (not ``TypeError: unexpected keyword``)."""
    params = inspect.signature(algo_cls.__init__).parameters
    if any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params.values()):
        return
    known = [n for n in params if n not in ("self", "policy", "env")]
    for name in hp:
        if name not in known:
            close = difflib.get_close_matches(name, [*known, *ZOO_KEYS], n=3, cutoff=0.6)
            hint = f" Did you mean {' or '.join(map(repr, close))}?" if close else ""
            zoo = ", ".join(ZOO_KEYS)
            must = f"names of {algo_cls.__name__}'s hyperparameters or zoo keys ({zoo})"
            raise ParameterError("hyperparams", must, name).with_hint(hint)


def check_outputs_and_device(config: TrainConfig) -> None:
    """Check that the run and TensorBoard folders can be written and the device exists.

    Writes nothing that stays: a temporary file in the nearest existing folder tells whether it
    can be written (``os.access`` would say yes to root on a read-only mount).
    """
    check_writable("log_folder", config.log_folder)
    if config.tensorboard_log:
        check_writable("tensorboard_log", config.tensorboard_log)
    check_device(config.device)


def check_writable(name: str, folder: str | Path) -> None:
    """Raise a :class:`ParameterError` naming ``name`` unless ``folder`` can be made and written."""
    path = Path(folder).absolute()
    existing = path
    while not existing.exists():
        existing = existing.parent
    if not existing.is_dir():
        raise ParameterError(name, "a folder", str(folder)).with_hint(f" {existing} is a file.")
    try:
        tempfile.TemporaryFile(dir=existing).close()
    except OSError as e:
        raise ParameterError(name, "a folder that can be written", str(folder)).with_hint(
            f" {existing}: {e.strerror}."
        ) from None


def check_device(device: str) -> None:
    """Raise a :class:`ParameterError` unless torch has ``device`` (SB3's ``auto`` included)."""
    import torch

    if device == "auto":
        return
    try:
        d = torch.device(device)
    except (RuntimeError, TypeError, ValueError):
        raise ParameterError(
            "device", "a torch device such as cpu, cuda or cuda:0", device
        ) from None
    n_cuda = torch.cuda.device_count() if d.type == "cuda" else 0
    available = {
        "cpu": True,
        "cuda": n_cuda > 0 and (d.index is None or d.index < n_cuda),
        "mps": d.type == "mps" and torch.backends.mps.is_available(),
    }.get(d.type, False)
    if not available:
        cuda = f", cuda:0..cuda:{n_cuda - 1}" if n_cuda else ""
        raise ParameterError("device", f"a device this machine has (cpu{cuda})", device)


def make_envs(s: Settings) -> tuple[Any, Any]:
    """Make the training env (plain for batch algorithms, else vectorised) and the eval env."""
    import gymnasium as gym
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import (
        DummyVecEnv,
        SubprocVecEnv,
        VecFrameStack,
        VecNormalize,
    )

    from smembed import envs
    from smembed.embedding import recipes

    env_id = s.config.env
    # The evaluation env is a gymnasium env: the callback repeats the VecEnv wrappers on it.
    eval_env = s.zoo.wrap(gym.make(env_id, **s.env_kwargs))
    if s.batch:
        return s.zoo.wrap(gym.make(env_id, **s.env_kwargs)), eval_env
    vec_cls = SubprocVecEnv if s.config.vec_env == "subproc" else DummyVecEnv
    # "<module>:<id>" makes worker processes import (and so register) our envs themselves.
    make_id = env_id
    if s.env_module:  # --env module:Id: the workers import the module, as this process did
        make_id = f"{s.env_module}:{env_id}"
    elif env_id in envs.ENV_IDS:
        make_id = f"smembed.envs:{env_id}"
    elif env_id in recipes.RECIPE_IDS:
        make_id = f"smembed.embedding.recipes:{env_id}"
    # Workers started while SIGINT is ignored keep ignoring it, so Ctrl-C (sent to the whole
    # process group) reaches only this process, which stops them in order.
    with _ignoring(signal.SIGINT) if vec_cls is SubprocVecEnv else contextlib.nullcontext():
        train_env = make_vec_env(
            make_id,
            n_envs=s.n_envs,
            seed=s.config.seed,
            env_kwargs=s.env_kwargs,
            vec_env_cls=vec_cls,
            wrapper_class=s.zoo.wrap if s.zoo.env_wrappers else None,
        )
    if s.zoo.normalize is not None:
        _check_normalizable(train_env, s)
        train_env = VecNormalize(train_env, **s.zoo.normalize)
    if s.zoo.frame_stack:
        train_env = VecFrameStack(train_env, s.zoo.frame_stack)
    return train_env, eval_env


def _check_normalizable(train_env: Any, s: Settings) -> None:
    """Refuse ``normalize`` on an observation ``VecNormalize`` cannot scale, saying what to set."""
    from gymnasium import spaces

    space = train_env.observation_space
    subspaces = space.spaces.values() if isinstance(space, spaces.Dict) else [space]
    if all(isinstance(sub, spaces.Box) for sub in subspaces):
        return
    train_env.close()
    fix = (
        "set env_kwargs obs_type: onehot (--env-kwargs obs_type:onehot)"
        if "obs_type" in _env_parameters(s.config.env)
        else "give the env a Box observation (an env_wrapper) or drop normalize"
    )
    raise ParameterError(
        "normalize",
        f"used with a Box observation space (VecNormalize scales real vectors); {fix}",
        f"{s.config.env}'s {space}",
    )


def _env_parameters(env_id: str) -> set[str]:
    """Keyword arguments the env's entry point takes (empty when unknown)."""
    import inspect

    import gymnasium as gym

    try:
        entry = gym.spec(env_id).entry_point
        fn = gym.envs.registration.load_env_creator(entry) if isinstance(entry, str) else entry
        return set(inspect.signature(fn).parameters) if callable(fn) else set()
    except (gym.error.Error, ValueError, TypeError, ImportError, AttributeError):
        return set()


@contextlib.contextmanager
def _ignoring(signum: int) -> Iterator[None]:
    previous = signal.signal(signum, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signum, previous)


def make_model(s: Settings, train_env: Any) -> Any:
    """Build the algorithm on ``train_env``; an action space it cannot act in: ``ValueError``."""
    cfg = s.config
    if cfg.num_threads:
        import torch

        # Tiny networks: a second thread only adds wake-up latency (10x slower on 2 busy cores).
        torch.set_num_threads(cfg.num_threads)
    _check_hyperparam_names(s.algo_cls, s.hyperparams)
    extra: dict[str, Any] = {}
    if s.zoo.noise is not None:  # the zoo's noise_type / noise_std
        extra["action_noise"] = s.zoo.action_noise(train_env.action_space)
    try:
        return s.algo_cls(
            s.policy,
            train_env,
            seed=cfg.seed,
            tensorboard_log=cfg.tensorboard_log,
            device=cfg.device,
            verbose=0,
            **s.hyperparams,
            **extra,
        )
    except (AssertionError, TypeError) as e:  # SB3 asserts the action space, LSPI raises
        if "action space" not in str(e):
            raise
        raise ValueError(
            f"algo {cfg.algo!r} cannot act in {cfg.env}'s action space "
            f"{train_env.action_space}: {e}"
        ) from e


def make_embedding_callback(s: Settings, eval_env: Any) -> Any:
    """Build the run's :class:`SensorimotorEmbeddingCallback` (its folder is set later)."""
    from smembed.embedding.callback import SensorimotorEmbeddingCallback

    cfg = s.config
    return SensorimotorEmbeddingCallback(
        eval_env,
        eval_freq=s.eval_freq,
        n_eval_starts=cfg.n_eval_starts,
        distance=cfg.distance,
        max_steps=cfg.eval_max_steps,
        log_figures=cfg.figures,
        seed=cfg.seed,
        verbose=cfg.verbose,
        hparams=_yaml_safe(
            {"algo": s.algo, "env": cfg.env, "seed": cfg.seed}
            | {f"env_kwargs.{k}": v for k, v in s.env_kwargs.items()}
            | {k: v for k, v in s.saved_hyperparams.items() if k != "env_kwargs"}
        ),
    )


def write_config(s: Settings, run_dir: Path) -> None:
    """``<run_dir>/config.yml``: the flags with the hyperparameter file's values filled in."""
    import yaml

    saved = {
        **{k: v for k, v in asdict(s.config).items() if k not in ("hyperparams", "env_kwargs")},
        "algo": s.algo,
        "n_timesteps": s.n_timesteps,
        "eval_freq": s.eval_freq,
        "policy": s.policy,
        "n_envs": s.n_envs,
        "env_kwargs": s.env_kwargs,
        "hyperparams": s.hyperparams,
    }
    with open(run_dir / "config.yml", "w") as f:
        yaml.safe_dump(_yaml_safe(saved), f, sort_keys=False)
    # rl-baselines3-zoo's layout, so that `python -m rl_zoo3.enjoy` loads the run with its kwargs.
    zoo_dir = zoo_params_dir(run_dir, s.config.env)
    zoo_dir.mkdir(exist_ok=True)
    with open(zoo_dir / "config.yml", "w") as f:
        yaml.safe_dump(_yaml_safe(s.saved_hyperparams), f)
    zoo_args = {
        **{k: v for k, v in asdict(s.config).items() if k != "hyperparams"},
        "algo": s.algo_label,
        "env_kwargs": s.env_kwargs,
        "hyperparams": s.config.hyperparams or None,
        "n_timesteps": s.n_timesteps,
    }
    with open(zoo_dir / "args.yml", "w") as f:
        yaml.safe_dump(_yaml_safe(dict(sorted(zoo_args.items()))), f)


def zoo_params_dir(run_dir: Path, env_id: str) -> Path:
    """``<run>/<env>/``: the zoo's folder for ``config.yml``, ``args.yml``, ``vecnormalize.pkl``."""
    return run_dir / env_id.replace(":", "-").replace("/", "-")


def prepare(config: TrainConfig) -> TrainingRun:
    """Validate the config and build envs, model and callbacks; raise on bad input.

    Raises
    ------
    ValueError, TypeError, ImportError
        Unknown algorithm or env (with close matches), bad values, an algorithm that cannot act
        in the env's action space — all before anything is trained or written.
    """
    from stable_baselines3.common.callbacks import CheckpointCallback

    s = resolve(config)
    check_outputs_and_device(s.config)
    train_env, eval_env = make_envs(s)
    model = make_model(s, train_env)
    embedding_cb = make_embedding_callback(s, eval_env)
    embedding_cb.setup(model)  # the eval env's spaces against the model's, before any folder
    # Only now, with everything valid, is the run folder made.
    run_dir = next_run_folder(s.config.log_folder, s.algo_label, s.config.env)
    embedding_cb.set_log_path(run_dir)
    write_config(s, run_dir)
    callbacks: list[Any] = [embedding_cb, *(cls(**kw) for cls, kw in s.zoo.callbacks)]
    if s.config.save_freq > 0:
        checkpoints = str(run_dir / "checkpoints")
        callbacks.append(
            CheckpointCallback(s.config.save_freq, checkpoints, name_prefix=s.algo_label)
        )
    return TrainingRun(
        config=s.config,
        model=model,
        train_env=train_env,
        eval_env=eval_env,
        embedding_callback=embedding_cb,
        callbacks=callbacks,
        n_timesteps=s.n_timesteps,
        run_dir=run_dir,
        tb_log_name=f"{s.algo_label}_{s.config.env}_{run_dir.name.rsplit('_', 1)[1]}",
        algo_label=s.algo_label,
    )


def _default_policy(algo_cls: type[Any]) -> str:
    """``MlpPolicy`` where the algorithm has one, else its first policy alias."""
    aliases = list(getattr(algo_cls, "policy_aliases", {}))
    return "MlpPolicy" if "MlpPolicy" in aliases or not aliases else aliases[0]


# -- the run -------------------------------------------------------------------------------------
@dataclass
class TrainingRun:
    """A prepared run: everything is built and validated, nothing is trained yet."""

    config: TrainConfig
    model: Any
    train_env: Any
    eval_env: Any
    embedding_callback: Any
    callbacks: list[Any]
    n_timesteps: int
    run_dir: Path
    tb_log_name: str
    algo_label: str

    @property
    def model_path(self) -> Path:
        """Where the final model is saved."""
        return self.run_dir / f"{self.config.env}.zip"

    def train(self) -> dict[str, Any]:
        """Train until done or until SIGINT/SIGTERM; save the model atomically; record the status.

        A signal stops training at the next step (also a ``KeyboardInterrupt`` raised inside
        training, for scripts); further signals only say that it is stopping. Signals never
        interrupt a save. A training error saves no model, records ``failed`` and is raised.

        Returns
        -------
        dict
            ``run_dir``, ``model_path``, ``csv_path``, ``tensorboard_log``, ``interrupted``,
            ``status`` (``completed``, ``interrupted`` or ``failed``), ``exit_code`` (0, 128 +
            the signal number, or 1 when no checkpoint could be measured), ``history`` (the
            callback's rows), ``wall_time`` and ``embedding_time`` (seconds).
        """
        from stable_baselines3.common.callbacks import CallbackList

        cfg, cb = self.config, self.embedding_callback
        if cfg.verbose:
            print(self._announcement())
        write_status(self.run_dir, "running", pid=os.getpid())
        t0 = time.perf_counter()
        with StopOnSignal() as stop:
            try:
                self.model.learn(
                    self.n_timesteps,
                    callback=CallbackList([*self.callbacks, stop.callback()]),
                    progress_bar=cfg.progress,
                    tb_log_name=self.tb_log_name,
                )
            except KeyboardInterrupt:
                stop.request(signal.SIGINT)
            except BaseException as e:
                self._close()
                write_status(self.run_dir, "failed", reason=f"{type(e).__name__}: {e}")
                raise
            wall = time.perf_counter() - t0
            self._save()
            self._close()
            status, exit_code, reason = self._outcome(stop.signum)
            write_status(self.run_dir, status, reason=reason, model=self.model_path.name)
        tb_dir = getattr(self.model.logger, "dir", None) if cfg.tensorboard_log else None
        if cfg.verbose:
            if stop.signum is not None:
                print("stopped: the model is saved; the CSV is complete up to the last checkpoint")
            self._print_summary(wall, tb_dir)
        return {
            "run_dir": self.run_dir,
            "model_path": self.model_path,
            "csv_path": cb.csv_path,
            "tensorboard_log": tb_dir,
            "interrupted": stop.signum is not None,
            "status": status,
            "exit_code": exit_code,
            "history": cb.history,
            "wall_time": wall,
            "embedding_time": cb.total_time,
        }

    def _announcement(self) -> str:
        return (
            f"training {self.algo_label} on {self.config.env} for {self.n_timesteps:,} timesteps "
            f"-> {self.run_dir}"
        )

    def _save(self) -> None:
        """Save the model atomically, and a VecNormalize's statistics where the zoo looks."""
        save_atomic(self.model, self.model_path)
        get_normalizer = getattr(self.model, "get_vec_normalize_env", None)
        normalizer = get_normalizer() if callable(get_normalizer) else None
        if normalizer is not None:
            normalizer.save(str(zoo_params_dir(self.run_dir, self.config.env) / "vecnormalize.pkl"))

    def _close(self) -> None:
        self.train_env.close()
        self.eval_env.close()

    def _outcome(self, signum: int | None) -> tuple[str, int, str | None]:
        """``(status, exit code, reason)`` of a run whose learning returned."""
        if signum is not None:
            return "interrupted", 128 + signum, f"stopped by {signal.Signals(signum).name}"
        cb = self.embedding_callback
        if not cb.history or cb.n_failed == len(cb.history):
            first = next((r["warnings"] for r in cb.history if r["warnings"]), "no checkpoint ran")
            return "failed", 1, f"no checkpoint could be measured: {first}"
        return "completed", 0, None

    def _print_summary(self, wall: float, tb_dir: str | None) -> None:
        cfg, cb = self.config, self.embedding_callback
        share = 100 * cb.total_time / wall if wall > 0 else 0.0
        print(f"done in {wall:.1f} s, of which {cb.total_time:.1f} s ({share:.0f}%) embedding")
        print(f"model:       {self.model_path}")
        print(f"checkpoints: {cb.csv_path} ({len(cb.history)} rows)")
        if cfg.figures:
            print(f"figures:     {self.run_dir / 'figures'}")
        if tb_dir:
            print(f"tensorboard: tensorboard --logdir {cfg.tensorboard_log}")


def main(config: TrainConfig) -> dict[str, Any]:
    """Prepare and train (see :meth:`TrainingRun.train` for what is returned)."""
    return prepare(config).train()


# -- command line: generated from TrainConfig ----------------------------------------------------
_VALUES_HELP = """\
KEY:VALUE values: a Python literal (0.95, [64, 64], 'text', True, None), dict(a=1), nn.ReLU-style
activation names, or a bare word kept as text (barrier, four-rooms, /path/to/image.png); anything
else (0.9.9, dict(x=nn.Softmax)) is an error naming the key.
"""


def _option_strings(f: Field[Any], kind: Any) -> list[str]:
    name = f.name.replace("_", "-")
    if kind is bool and f.default is True:
        return [f"--no-{name}"]
    short = f.metadata.get("short")
    return [short, f"--{name}"] if short else [f"--{name}"]


def _field_kind(hint: Any) -> Any:
    """``int`` for ``int | None``, ``dict`` for ``dict[str, Any]``, else the type itself."""
    args = [a for a in typing.get_args(hint) if a is not type(None)]
    origin = typing.get_origin(hint)
    if origin is dict:
        return dict
    return args[0] if args and origin is not None else hint


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add one flag per :class:`TrainConfig` field (the zoo's ``train.py`` names, and ours)."""
    hints = typing.get_type_hints(TrainConfig)
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.epilog = _VALUES_HELP
    for f in fields(TrainConfig):
        kind = _field_kind(hints[f.name])
        help_ = f.metadata.get("help", "")
        opts: dict[str, Any] = {"dest": f.name, **f.metadata.get("argparse", {})}
        if kind is bool:
            opts.update(action="store_false" if f.default is True else "store_true")
        elif kind is dict:
            opts.update(nargs="+", metavar="KEY:VALUE", default=None)
        else:
            opts.update(type=kind, default=f.default)
            if f.default is not None:
                help_ += " (default: %(default)s)"
        parser.add_argument(*_option_strings(f, kind), help=help_, **opts)


def config_from_args(args: argparse.Namespace) -> TrainConfig:
    """Turn parsed flags into a :class:`TrainConfig` (``KEY:VALUE`` values parsed strictly)."""
    hints = typing.get_type_hints(TrainConfig)
    values: dict[str, Any] = {}
    for f in fields(TrainConfig):
        value = getattr(args, f.name)
        if _field_kind(hints[f.name]) is dict:
            value = parse_key_values(value, _option_strings(f, dict)[0])
        elif value == "" and type(None) in typing.get_args(hints[f.name]):
            value = None  # '' for none: -tb ''
        values[f.name] = value
    return TrainConfig(**values)


def flag_of(parameter: str, config: TrainConfig | None) -> str:
    """Return the flag through which the user set a library ``parameter`` (else the name)."""
    if parameter == "hyperparams":
        return "-params"
    if config is not None and parameter in config.hyperparams:
        return f"-params {parameter}"
    if config is not None and parameter in config.env_kwargs:
        return f"--env-kwargs {parameter}"
    if parameter in {f.name for f in fields(TrainConfig)}:
        return "--" + parameter.replace("_", "-")
    return parameter


def describe_error(error: BaseException, config: TrainConfig | None) -> str:
    """One line: a :class:`ParameterError` in ``error``'s chain said about the user's flag."""
    cause: BaseException | None = error
    while cause is not None:
        if isinstance(cause, ParameterError) and cause.parameter is not None:
            return cause.message(flag_of(cause.parameter, config))
        cause = cause.__cause__ or cause.__context__
    return str(error)


def run(args: argparse.Namespace) -> int:
    """Run from parsed flags: a bad setting is a :class:`UsageError` before anything is written.

    Returns the run's exit code: 0 completed, 1 failed (no checkpoint could be measured), 130 or
    143 stopped by SIGINT or SIGTERM.
    """
    import gymnasium

    config = None
    try:
        config = config_from_args(args)
        prepared = prepare(config)
    except (ValueError, TypeError, ImportError, OSError, gymnasium.error.Error) as e:
        raise UsageError(describe_error(e, config)) from e
    return int(prepared.train()["exit_code"])
