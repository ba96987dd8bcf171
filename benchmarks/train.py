"""``smembed train``: train an agent and log its sensorimotor embedding at every checkpoint.

Flags follow rl-baselines3-zoo's ``train.py``. The run folder is the zoo's
(``<log-folder>/<algo>/<env>_<n>/``) and holds the final model, ``config.yml``,
``embedding.csv`` (one row per checkpoint) and ``figures/``; TensorBoard logs go under
``--tensorboard-log``.
"""

from __future__ import annotations

import argparse
import ast
import difflib
import time
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

HYPERPARAMS_DIR = Path(__file__).parent / "hyperparams"

#: Activation functions the hyperparameter values may name (``nn.ReLU``): no ``eval``.
_SAFE_NAMES = ("ReLU", "Tanh", "ELU", "LeakyReLU", "GELU", "SiLU", "Sigmoid")
#: Classes of ours the values may name bare (``features_extractor_class=PooledEyeExtractor``).
_SAFE_CLASSES = {"PooledEyeExtractor": "smembed.agents.extractors"}


@dataclass
class TrainConfig:
    """What ``smembed train`` runs (every field is a flag of the same name)."""

    algo: str = "lspi"
    """Registry name (``lspi``, ``ppo``, ``dqn``, ...) or ``package.module:ClassName``."""
    env: str = "GridWorld-v0"
    """A registered gymnasium id (ours need no prefix)."""
    n_timesteps: int | None = None
    """Training budget; ``None`` takes it from the hyperparameter file (LSPI: number of samples)."""
    seed: int = 0
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    """Keyword arguments for ``gym.make`` (training and evaluation env alike)."""
    hyperparams: dict[str, Any] = field(default_factory=dict)
    """Overrides of the hyperparameter file's entry."""
    eval_freq: int | None = None
    """Callback calls between checkpoints; ``None``: every LSPI iteration, else 10 per run."""
    n_eval_starts: int | None = None
    """Evaluation starts; ``None``: the env's default (GridWorld: every free non-goal cell)."""
    distance: str = "dtw"
    """Trajectory distance of the embedding (``dtw`` is the paper's)."""
    eval_max_steps: int | None = None
    """Step cap of the evaluation rollouts; ``None``: the env's ``max_episode_steps``."""
    tensorboard_log: str | None = "logs/tensorboard"
    log_folder: str = "logs"
    progress: bool = False
    device: str = "cpu"
    save_freq: int = -1
    """Save a checkpoint every ``save_freq`` callback calls (-1: only the final model)."""
    vec_env: str = "dummy"
    """``dummy`` or ``subproc`` for the training env when ``n_envs > 1``."""
    figures: bool = True
    num_threads: int = 1
    """torch intra-op threads; 1 is fastest for the small networks here (the zoo's flag)."""
    verbose: int = 1


# -- safe value parsing --------------------------------------------------------------------------
def parse_value(text: str) -> Any:
    """Parse a command-line value without ``eval``.

    Python literals (``0.99``, ``[64, 64]``, ``{'a': 1}``, ``True``), ``dict(a=1)`` calls with
    literal arguments (the zoo's ``policy_kwargs`` style), ``nn.<Activation>`` names, our
    feature extractors by name (``PooledEyeExtractor``) and otherwise the plain string.
    """
    try:
        node = ast.parse(text, mode="eval").body
    except SyntaxError:
        return text
    try:
        return _literal(node)
    except ValueError:
        return text


def _literal(node: ast.AST) -> Any:
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "dict":
        if node.args:
            raise ValueError("dict() takes keyword arguments only")
        return {kw.arg: _literal(kw.value) for kw in node.keywords}
    if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name):
        if node.value.id == "nn" and node.attr in _SAFE_NAMES:
            import torch.nn as nn

            return getattr(nn, node.attr)
        raise ValueError(f"name {node.value.id}.{node.attr} is not allowed")
    if isinstance(node, ast.Name) and node.id in _SAFE_CLASSES:
        import importlib

        return getattr(importlib.import_module(_SAFE_CLASSES[node.id]), node.id)
    if isinstance(node, ast.Dict):
        return {_literal(k): _literal(v) for k, v in zip(node.keys, node.values, strict=True)}  # type: ignore[arg-type]
    if isinstance(node, (ast.List, ast.Tuple)):
        items = [_literal(e) for e in node.elts]
        return items if isinstance(node, ast.List) else tuple(items)
    return ast.literal_eval(node)


def parse_key_values(items: list[str] | None, flag: str) -> dict[str, Any]:
    """Parse ``key:value`` pairs (the zoo's ``StoreDict``) safely."""
    out: dict[str, Any] = {}
    for item in items or []:
        key, sep, value = item.partition(":")
        if not sep or not key:
            raise ValueError(f"{flag} takes key:value pairs; got {item!r}.")
        out[key] = parse_value(value)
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
        k: parse_value(v) if isinstance(v, str) and k != "policy" else v for k, v in entry.items()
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
            share = 100 * cb.total_time / wall if wall > 0 else 0.0
            print(f"done in {wall:.1f} s, of which {cb.total_time:.1f} s ({share:.0f}%) embedding")
            print(f"model:       {self.model_path}")
            print(f"checkpoints: {cb.csv_path} ({len(cb.history)} rows)")
            if cfg.figures:
                print(f"figures:     {self.run_dir / 'figures'}")
            if tb_dir:
                print(f"tensorboard: tensorboard --logdir {cfg.tensorboard_log}")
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


def prepare(config: TrainConfig) -> TrainingRun:
    """Validate the config and build envs, model and callbacks; raise on bad input.

    Raises
    ------
    ValueError, TypeError, ImportError
        Unknown algorithm or env (with close matches), bad values, an algorithm that cannot act
        in the env's action space — all before anything is trained or written.
    """
    import gymnasium as gym
    import yaml
    from stable_baselines3.common.callbacks import CheckpointCallback
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    from smembed import envs
    from smembed.agents.registry import algorithm_name, resolve_algorithm
    from smembed.embedding.callback import SensorimotorEmbeddingCallback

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
    config = replace(config, env=env_id)

    if config.num_threads:
        import torch

        # Tiny networks: a second thread only adds wake-up latency (10x slower on 2 busy cores).
        torch.set_num_threads(config.num_threads)
    eval_env = gym.make(env_id, **env_kwargs)
    is_lspi = algo == "lspi"
    if is_lspi:
        train_env: Any = gym.make(env_id, **env_kwargs)
    else:
        vec_cls = SubprocVecEnv if config.vec_env == "subproc" else DummyVecEnv
        # "envs:<id>" makes worker processes import (and so register) our envs themselves.
        make_id = f"envs:{env_id}" if env_id in envs.ENV_IDS else env_id
        train_env = make_vec_env(
            make_id, n_envs=n_envs, seed=config.seed, env_kwargs=env_kwargs, vec_env_cls=vec_cls
        )
    eval_freq = config.eval_freq or (1 if is_lspi else max(1, n_timesteps // (10 * n_envs)))
    try:
        model = algo_cls(
            policy,
            train_env,
            seed=config.seed,
            tensorboard_log=config.tensorboard_log,
            device=config.device,
            verbose=0,
            **hp,
        )
    except AssertionError as e:  # SB3 asserts the action space
        if "action space" not in str(e):
            raise
        raise ValueError(
            f"algo {config.algo!r} cannot act in {env_id}'s action space "
            f"{train_env.action_space}: {e}"
        ) from e
    embedding_cb = SensorimotorEmbeddingCallback(
        eval_env,
        eval_freq=eval_freq,
        n_eval_starts=config.n_eval_starts,
        distance=config.distance,
        max_steps=config.eval_max_steps,
        log_figures=config.figures,
        seed=config.seed,
        verbose=config.verbose,
    )
    # Only now, with everything valid, is the run folder made.
    run_dir = next_run_folder(config.log_folder, algo_label, env_id)
    embedding_cb.set_log_path(run_dir)
    saved = {
        **{k: v for k, v in asdict(config).items() if k not in ("hyperparams", "env_kwargs")},
        "algo": algo,
        "n_timesteps": n_timesteps,
        "eval_freq": eval_freq,
        "policy": policy,
        "n_envs": n_envs,
        "env_kwargs": env_kwargs,
        "hyperparams": hp,
    }
    with open(run_dir / "config.yml", "w") as f:
        yaml.safe_dump(_yaml_safe(saved), f, sort_keys=False)
    callbacks: list[Any] = [embedding_cb]
    if config.save_freq > 0:
        callbacks.append(
            CheckpointCallback(
                config.save_freq, str(run_dir / "checkpoints"), name_prefix=algo_label
            )
        )
    return TrainingRun(
        config=config,
        model=model,
        train_env=train_env,
        eval_env=eval_env,
        embedding_callback=embedding_cb,
        callbacks=callbacks,
        n_timesteps=n_timesteps,
        run_dir=run_dir,
        tb_log_name=f"{algo_label}_{env_id}_{run_dir.name.rsplit('_', 1)[1]}",
        algo_label=algo_label,
    )


def _default_policy(algo_cls: type[Any]) -> str:
    """``MlpPolicy`` where the algorithm has one, else its first policy alias."""
    aliases = list(getattr(algo_cls, "policy_aliases", {}))
    return "MlpPolicy" if "MlpPolicy" in aliases or not aliases else aliases[0]


def main(config: TrainConfig) -> dict[str, Any]:
    """Prepare and train (see :meth:`TrainingRun.train` for what is returned)."""
    return prepare(config).train()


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


# -- command line --------------------------------------------------------------------------------
def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the zoo's ``train.py`` flags (and ours)."""
    d = TrainConfig()
    a = parser.add_argument
    a(
        "--algo",
        default=d.algo,
        help="lspi, ppo, dqn, a2c, sac, td3, ddpg, sb3-contrib names, "
        "or package.module:ClassName (default: %(default)s)",
    )
    a("--env", default=d.env, help="gymnasium id (default: %(default)s)")
    a(
        "-n",
        "--n-timesteps",
        type=int,
        default=None,
        help="training budget (default: from the hyperparameter file)",
    )
    a("--seed", type=int, default=d.seed)
    a("--env-kwargs", nargs="+", metavar="KEY:VALUE", help="e.g. layout:'barrier' n_actions:8")
    a(
        "-params",
        "--hyperparams",
        nargs="+",
        metavar="KEY:VALUE",
        help="override hyperparameters, e.g. gamma:0.95 policy_kwargs:'dict(net_arch=[64])'",
    )
    a(
        "--eval-freq",
        type=int,
        default=None,
        help="callback calls between embedding checkpoints "
        "(default: every LSPI iteration; 10 per run otherwise)",
    )
    a("--n-eval-starts", type=int, default=None, help="evaluation starts (default: the env's)")
    a(
        "--distance",
        default=d.distance,
        help="trajectory distance: dtw (the paper's), erp-cut (the graded one), ... "
        "(default: %(default)s)",
    )
    a(
        "--eval-max-steps",
        type=int,
        default=None,
        help="step cap of the evaluation rollouts (default: the env's max_episode_steps)",
    )
    a(
        "-tb",
        "--tensorboard-log",
        default=d.tensorboard_log,
        help="TensorBoard folder ('' for none; default: %(default)s)",
    )
    a("-f", "--log-folder", default=d.log_folder, help="run folders go here (default: %(default)s)")
    a("--progress", action="store_true", help="show a progress bar")
    a("--device", default=d.device, help="torch device (default: %(default)s)")
    a("--save-freq", type=int, default=d.save_freq, help="checkpoint the model every N calls")
    a("--vec-env", choices=("dummy", "subproc"), default=d.vec_env)
    a("--no-figures", action="store_true", help="skip the figures (faster checkpoints)")
    a(
        "--num-threads",
        type=int,
        default=d.num_threads,
        help="torch threads; small networks "
        "run fastest on one (default: %(default)s; 0 leaves torch's choice)",
    )
    a("--verbose", type=int, default=d.verbose)


def config_from_args(args: argparse.Namespace) -> TrainConfig:
    """Turn parsed flags into a :class:`TrainConfig` (values parsed safely)."""
    return TrainConfig(
        algo=args.algo,
        env=args.env,
        n_timesteps=args.n_timesteps,
        seed=args.seed,
        env_kwargs=parse_key_values(args.env_kwargs, "--env-kwargs"),
        hyperparams=parse_key_values(args.hyperparams, "--hyperparams"),
        eval_freq=args.eval_freq,
        n_eval_starts=args.n_eval_starts,
        distance=args.distance,
        eval_max_steps=args.eval_max_steps,
        tensorboard_log=args.tensorboard_log or None,
        log_folder=args.log_folder,
        progress=args.progress,
        device=args.device,
        save_freq=args.save_freq,
        vec_env=args.vec_env,
        figures=not args.no_figures,
        num_threads=args.num_threads,
        verbose=args.verbose,
    )


def run(args: argparse.Namespace) -> int:
    """Run from parsed flags; bad input exits with its message, not a traceback."""
    try:
        prepared = prepare(config_from_args(args))
    except (ValueError, TypeError, ImportError) as e:
        raise SystemExit(f"smembed train: error: {e}") from e
    prepared.train()
    return 0
