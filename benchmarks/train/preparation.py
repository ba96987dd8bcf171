"""Turn a :class:`TrainConfig` into a :class:`TrainingRun`: check everything, then build it.

:func:`prepare` does the work in steps that each do one thing: :func:`resolve` checks the
configuration and fills in the hyperparameter file (nothing is built or written),
:func:`check_outputs_and_device`, :func:`make_envs` (which checks the env kwargs by making the
env), :func:`make_model`, :func:`make_embedding_callback`, then the run folder
(:func:`next_run_folder`) and :func:`write_config`. Nothing is written before every check has
passed.
"""

from __future__ import annotations

import contextlib
import difflib
import signal
import tempfile
from collections.abc import Iterator
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

from smembed._checks import ParameterError
from smembed.benchmarks.common.io import _yaml_safe, write_text_atomic
from smembed.benchmarks.train.config import TrainConfig, _check_config
from smembed.benchmarks.train.hyperparams import (
    _check_hyperparam_names,
    _check_hyperparams,
    hp_source,
    load_hyperparams,
    raw_hyperparams,
)
from smembed.benchmarks.train.training import TrainingRun, record_stop, zoo_params_dir
from smembed.benchmarks.train.zoo_keys import ZooKeys, resolve_zoo_keys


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
    from smembed.embedding.callback import checkpoint_every

    _check_config(config)
    measurement = _measurement(config)
    algo_cls = resolve_algorithm(config.algo)
    algo = algorithm_name(algo_cls)
    algo_label = _label(algo_cls)
    env_id = check_env_id(config.env)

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
    eval_freq = config.eval_freq or (1 if batch else checkpoint_every(n_timesteps, n_envs))
    zoo = resolve_zoo_keys(hp, batch=batch, algo=algo_label)
    _check_hyperparam_names(algo_cls, hp)
    saved_hp.update(n_timesteps=n_timesteps, policy=policy, n_envs=n_envs, env_kwargs=env_kwargs)
    return Settings(
        config=replace(config, env=env_id, distance=measurement.distance),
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


def _label(algo_cls: type[Any]) -> str:
    """Return the folder, TensorBoard and hyperparameter-file name of an algorithm class."""
    from smembed.agents.registry import algorithm_name

    algo = algorithm_name(algo_cls)
    return algo if ":" not in algo else algo_cls.__name__.lower()


def file_entry(algo: str, env: str) -> tuple[str, dict[str, Any]]:
    """Return the hyperparameter file's entry :func:`resolve` merges for ``algo`` on ``env``.

    As ``(name, entry)``: ``name`` the file and env (``ppo.yml[GridWorld-v0]``), ``entry`` its
    values as written (the file's ``default`` entry where the env has none, as
    :func:`load_hyperparams` falls back). Raises as :func:`resolve` does for an unknown
    algorithm or env.
    """
    from smembed.agents.registry import resolve_algorithm

    label = _label(resolve_algorithm(algo))
    env_id = check_env_id(env)
    return f"{hp_source(label, None)}[{env_id}]", raw_hyperparams(label, env_id)


#: The fields of :class:`TrainConfig` that are settings of the measurement: field -> setting.
_MEASUREMENT_FIELDS = {"distance": "distance", "eval_max_steps": "max_steps"}


def _measurement(config: TrainConfig) -> Any:
    """Default and check the measurement's fields with the measurement's own checks.

    Returns the :class:`embedding.settings.MeasurementSettings` (which the callback and
    :func:`embedding.evaluate` check with too). An error names the field, which the command line
    words as its flag (``--eval-max-steps``, not the setting's ``max_steps``).
    """
    from smembed.embedding.settings import MeasurementSettings

    given = {
        setting: getattr(config, name)
        for name, setting in _MEASUREMENT_FIELDS.items()
        if getattr(config, name) is not None  # None: the measurement's default
    }
    try:
        return MeasurementSettings(**given)
    except ParameterError as e:
        name = {s: f for f, s in _MEASUREMENT_FIELDS.items()}.get(e.parameter or "", e.parameter)
        raise ParameterError(str(name), e.must, e.got) from None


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
    # each file whole or absent (a full disk leaves no 0-byte file; the error names it)
    write_text_atomic(run_dir / "config.yml", yaml.safe_dump(_yaml_safe(saved), sort_keys=False))
    # rl-baselines3-zoo's layout, so that `python -m rl_zoo3.enjoy` loads the run with its kwargs.
    zoo_dir = zoo_params_dir(run_dir, s.config.env)
    zoo_dir.mkdir(exist_ok=True)
    write_text_atomic(zoo_dir / "config.yml", yaml.safe_dump(_yaml_safe(s.saved_hyperparams)))
    zoo_args = {
        **{k: v for k, v in asdict(s.config).items() if k != "hyperparams"},
        "algo": s.algo_label,
        "env_kwargs": s.env_kwargs,
        "hyperparams": s.config.hyperparams or None,
        "n_timesteps": s.n_timesteps,
    }
    write_text_atomic(
        zoo_dir / "args.yml", yaml.safe_dump(_yaml_safe(dict(sorted(zoo_args.items()))))
    )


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
    try:
        embedding_cb.set_log_path(run_dir)
        write_config(s, run_dir)
    except BaseException as e:  # a full disk, a signal: the folder says what happened
        record_stop(run_dir, e, before="training started")
        raise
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
