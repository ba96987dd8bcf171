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
:func:`make_envs`, :func:`make_model`, :func:`make_embedding_callback`, then the run folder and
:func:`write_config`.
"""

from __future__ import annotations

import argparse
import ast
import difflib
import re
import time
import typing
from dataclasses import Field, asdict, dataclass, field, fields, replace
from pathlib import Path
from typing import Any

HYPERPARAMS_DIR = Path(__file__).parent / "hyperparams"

#: Activation functions the hyperparameter values may name (``nn.ReLU``): no ``eval``.
_SAFE_NAMES = ("ReLU", "Tanh", "ELU", "LeakyReLU", "GELU", "SiLU", "Sigmoid")
#: Classes of ours the values may name bare (``features_extractor_class=PooledEyeExtractor``).
_SAFE_CLASSES = {"PooledEyeExtractor": "smembed.agents.extractors"}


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


# -- safe, strict value parsing ------------------------------------------------------------------
#: A value kept as a string when it is no Python literal: a name, a path, ``four-rooms``.
_BARE_WORD = re.compile(r"[A-Za-z_/~][\w\-./:~]*")


def parse_value(text: str, key: str | None = None) -> Any:
    """Parse a command-line value without ``eval``.

    Python literals (``0.99``, ``[64, 64]``, ``{'a': 1}``, ``True``), ``dict(a=1)`` calls with
    literal arguments (the zoo's ``policy_kwargs`` style), ``nn.<Activation>`` names and our
    feature extractors by name (``PooledEyeExtractor``). Anything else is kept as a string only
    when it is a bare word (a name or a path: ``barrier``, ``four-rooms``, ``/tmp/eye.png``);
    otherwise (``0.9.9``, ``dict(activation_fn=nn.Softmax)``) it is an error.

    Raises
    ------
    ValueError
        Naming ``key`` (when given), the text and why it does not parse.
    """
    try:
        return _literal(ast.parse(text.strip(), mode="eval").body)
    except (SyntaxError, ValueError, TypeError) as e:
        if _BARE_WORD.fullmatch(text) and not text.startswith("nn."):
            return text
        where = f"{key}: " if key else ""
        reason = e.msg if isinstance(e, SyntaxError) else str(e)
        raise ValueError(
            f"{where}{text!r} is neither a Python literal nor a bare word ({reason}); "
            "quote a string, e.g. name:\"'a b'\"."
        ) from None


def _literal(node: ast.AST) -> Any:
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "dict":
        if node.args:
            raise ValueError("dict() takes keyword arguments only")
        return {kw.arg: _literal(kw.value) for kw in node.keywords}
    if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name):
        if node.value.id == "nn" and node.attr in _SAFE_NAMES:
            import torch.nn as nn

            return getattr(nn, node.attr)
        allowed = ", ".join(f"nn.{n}" for n in _SAFE_NAMES)
        raise ValueError(f"name {node.value.id}.{node.attr} is not allowed (allowed: {allowed})")
    if isinstance(node, ast.Name) and node.id in _SAFE_CLASSES:
        import importlib

        return getattr(importlib.import_module(_SAFE_CLASSES[node.id]), node.id)
    if isinstance(node, ast.Dict):
        return {_literal(k): _literal(v) for k, v in zip(node.keys, node.values, strict=True)}  # type: ignore[arg-type]
    if isinstance(node, (ast.List, ast.Tuple)):
        items = [_literal(e) for e in node.elts]
        return items if isinstance(node, ast.List) else tuple(items)
    if isinstance(node, ast.Name):
        raise ValueError(f"name {node.id} is not a literal")
    try:
        return ast.literal_eval(node)
    except ValueError:
        raise ValueError(f"{ast.unparse(node)} is not a literal") from None


def parse_key_values(items: list[str] | None, flag: str) -> dict[str, Any]:
    """Parse ``key:value`` pairs (the zoo's ``StoreDict``) safely and strictly.

    Raises
    ------
    ValueError
        An item without ``key:``, or a value :func:`parse_value` rejects (naming flag and key).
    """
    out: dict[str, Any] = {}
    for item in items or []:
        key, sep, value = item.partition(":")
        if not sep or not key:
            raise ValueError(f"{flag} takes key:value pairs; got {item!r}.")
        out[key] = parse_value(value, key=f"{flag} {key}")
    return out


# -- hyperparameters -----------------------------------------------------------------------------
def load_hyperparams(algo: str, env_id: str, directory: Path = HYPERPARAMS_DIR) -> dict[str, Any]:
    """Read the zoo-format entry for ``env_id`` (or ``default``) of ``<directory>/<algo>.yml``."""
    import yaml

    path = directory / f"{algo}.yml"
    if not path.exists():
        return {}
    with open(path) as f:
        table = yaml.safe_load(f) or {}
    entry = table.get(env_id, table.get("default", {}))
    return {
        k: parse_value(v, key=f"{path.name} {k}") if isinstance(v, str) and k != "policy" else v
        for k, v in entry.items()
    }


# -- env checks ----------------------------------------------------------------------------------
def check_env_id(env_id: str) -> str:
    """Return the id if gymnasium knows it, else raise ``ValueError`` with the close matches."""
    import gymnasium as gym

    from smembed import envs  # registers ours

    if env_id in gym.registry:
        return env_id
    close = difflib.get_close_matches(env_id, list(gym.registry), n=3, cutoff=0.5)
    hint = f" Did you mean {' or '.join(map(repr, close))}?" if close else ""
    ours = ", ".join(repr(i) for i in envs.ENV_IDS)
    raise ValueError(f"env {env_id!r} is not registered (ours: {ours}).{hint}")


def next_run_folder(log_folder: str, algo: str, env_id: str) -> Path:
    """``<log_folder>/<algo>/<env>_<n>`` with ``n`` one more than the largest existing run."""
    base = Path(log_folder) / algo
    base.mkdir(parents=True, exist_ok=True)
    ids = [
        int(p.name.rsplit("_", 1)[1])
        for p in base.glob(f"{env_id}_*")
        if p.name.rsplit("_", 1)[1].isdigit()
    ]
    run = base / f"{env_id}_{max(ids, default=0) + 1}"
    run.mkdir()
    return run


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


def resolve(config: TrainConfig) -> Settings:
    """Check ``config`` and merge it with the hyperparameter file; builds and writes nothing.

    Raises
    ------
    ValueError, TypeError, ImportError
        Unknown algorithm or env (with close matches) or a bad value, naming the setting.
    """
    from smembed.agents.registry import algorithm_name, resolve_algorithm

    if config.num_threads < 0:
        raise ValueError(f"num_threads must be >= 0; got {config.num_threads}.")
    algo_cls = resolve_algorithm(config.algo)
    algo = algorithm_name(algo_cls)
    algo_label = algo if ":" not in algo else algo_cls.__name__.lower()
    env_id = check_env_id(config.env)
    if config.vec_env not in ("dummy", "subproc"):
        raise ValueError(f"vec_env must be 'dummy' or 'subproc'; got {config.vec_env!r}.")
    if config.eval_freq is not None and config.eval_freq < 1:
        raise ValueError(f"eval_freq must be a positive int; got {config.eval_freq}.")
    if config.eval_max_steps is not None and config.eval_max_steps < 1:
        raise ValueError(f"--eval-max-steps must be an int >= 1; got {config.eval_max_steps}.")
    from smembed.embedding.distances import DISTANCES

    if config.distance not in DISTANCES:
        raise ValueError(f"--distance must be one of {sorted(DISTANCES)}; got {config.distance!r}.")

    hp = load_hyperparams(algo_label, env_id)
    hp.update(config.hyperparams)
    budget = hp.pop("n_timesteps", 10_000)
    n_timesteps = int(budget if config.n_timesteps is None else config.n_timesteps)
    if n_timesteps < 1:
        raise ValueError(f"n_timesteps must be a positive int; got {n_timesteps}.")
    policy = hp.pop("policy", None) or _default_policy(algo_cls)
    n_envs = int(hp.pop("n_envs", 1))
    env_kwargs = {**hp.pop("env_kwargs", {}), **config.env_kwargs}
    batch = bool(getattr(algo_cls, "batch_learning", False))
    eval_freq = config.eval_freq or (1 if batch else max(1, n_timesteps // (10 * n_envs)))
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
    )


def make_envs(s: Settings) -> tuple[Any, Any]:
    """Make the training env (plain for batch algorithms, else vectorised) and the eval env."""
    import gymnasium as gym
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    from smembed import envs

    env_id = s.config.env
    eval_env = gym.make(env_id, **s.env_kwargs)
    if s.batch:
        return gym.make(env_id, **s.env_kwargs), eval_env
    vec_cls = SubprocVecEnv if s.config.vec_env == "subproc" else DummyVecEnv
    # "smembed.envs:<id>" makes worker processes import (and so register) our envs themselves.
    make_id = f"smembed.envs:{env_id}" if env_id in envs.ENV_IDS else env_id
    train_env = make_vec_env(
        make_id, n_envs=s.n_envs, seed=s.config.seed, env_kwargs=s.env_kwargs, vec_env_cls=vec_cls
    )
    return train_env, eval_env


def make_model(s: Settings, train_env: Any) -> Any:
    """Build the algorithm on ``train_env``; an action space it cannot act in: ``ValueError``."""
    cfg = s.config
    if cfg.num_threads:
        import torch

        # Tiny networks: a second thread only adds wake-up latency (10x slower on 2 busy cores).
        torch.set_num_threads(cfg.num_threads)
    try:
        return s.algo_cls(
            s.policy,
            train_env,
            seed=cfg.seed,
            tensorboard_log=cfg.tensorboard_log,
            device=cfg.device,
            verbose=0,
            **s.hyperparams,
        )
    except AssertionError as e:  # SB3 asserts the action space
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
    train_env, eval_env = make_envs(s)
    model = make_model(s, train_env)
    embedding_cb = make_embedding_callback(s, eval_env)
    # Only now, with everything valid, is the run folder made.
    run_dir = next_run_folder(s.config.log_folder, s.algo_label, s.config.env)
    embedding_cb.set_log_path(run_dir)
    write_config(s, run_dir)
    callbacks: list[Any] = [embedding_cb]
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


def _yaml_safe(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _yaml_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_yaml_safe(v) for v in value]
    if isinstance(value, (str, int, float, bool)) or value is None:
        return value
    if isinstance(value, type):
        return f"{value.__module__}.{value.__qualname__}"
    return repr(value)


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
        """Train; on Ctrl-C or an error, still save the model (logs and CSV are already flushed).

        Returns
        -------
        dict
            ``run_dir``, ``model_path``, ``csv_path``, ``tensorboard_log``, ``interrupted``,
            ``history`` (the callback's rows), ``wall_time`` and ``embedding_time`` (seconds).
        """
        from stable_baselines3.common.callbacks import CallbackList

        cfg, cb = self.config, self.embedding_callback
        if cfg.verbose:
            print(
                f"training {self.algo_label} on {cfg.env} for {self.n_timesteps:,} timesteps "
                f"-> {self.run_dir}"
            )
        interrupted = False
        t0 = time.perf_counter()
        try:
            self.model.learn(
                self.n_timesteps,
                callback=CallbackList(self.callbacks),
                progress_bar=cfg.progress,
                tb_log_name=self.tb_log_name,
            )
        except KeyboardInterrupt:
            interrupted = True
            if cfg.verbose:
                print(
                    "interrupted: saving the model; the CSV is complete up to the last checkpoint"
                )
        finally:
            wall = time.perf_counter() - t0
            self.model.save(self.model_path)
            self.train_env.close()
            self.eval_env.close()
        tb_dir = getattr(self.model.logger, "dir", None) if cfg.tensorboard_log else None
        if cfg.verbose:
            self._print_summary(wall, tb_dir)
        return {
            "run_dir": self.run_dir,
            "model_path": self.model_path,
            "csv_path": cb.csv_path,
            "tensorboard_log": tb_dir,
            "interrupted": interrupted,
            "history": cb.history,
            "wall_time": wall,
            "embedding_time": cb.total_time,
        }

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
            value = parse_key_values(value, _option_strings(f, dict)[-1])
        elif value == "" and type(None) in typing.get_args(hints[f.name]):
            value = None  # '' for none: -tb ''
        values[f.name] = value
    return TrainConfig(**values)


def run(args: argparse.Namespace) -> int:
    """Run from parsed flags; bad input exits with its message, not a traceback."""
    try:
        prepared = prepare(config_from_args(args))
    except (ValueError, TypeError, ImportError) as e:
        raise SystemExit(f"smembed train: error: {e}") from e
    prepared.train()
    return 0
