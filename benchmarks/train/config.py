"""What ``smembed train`` runs: :class:`TrainConfig`, whose fields are the command's flags.

One source of flags (CleanRL's pattern): each field carries its flag's help text, short alias and
argparse extras in its metadata (:func:`_flag`), and :mod:`~smembed.benchmarks.train.cli`
generates the command line from the fields, so a new setting is one field here, nothing else.
:func:`_check_config` checks the types that argparse does not when a script builds the config.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from smembed._checks import Int, OneOf, check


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
    distance: str | None = _flag(
        None,
        "trajectory distance of the embedding (default: the measurement's, dtw, the paper's; "
        "erp-cut is the graded one, docs/measures.md)",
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

    @classmethod
    def quiet(cls, log_folder: str | None = None, **fields: Any) -> TrainConfig:
        """Return the configuration of a training that another command runs and reads itself.

        "Quiet training", the one way the reproductions and the suite train: no TensorBoard,
        no figures, nothing printed (``verbose=0``), the run folder in ``log_folder`` (a
        temporary folder the caller makes and removes; None: the default, for a caller that
        builds the envs and the model without :func:`prepare`, which makes no folder, as the
        suite's trial); ``fields`` set the rest (and may override these).

        Examples
        --------
        >>> import tempfile
        >>> with tempfile.TemporaryDirectory() as tmp:
        ...     TrainConfig.quiet(tmp, algo="ppo", n_timesteps=512).tensorboard_log is None
        True
        """
        quiet: dict[str, Any] = {"tensorboard_log": None, "figures": False, "verbose": 0}
        if log_folder is not None:
            quiet["log_folder"] = log_folder
        return cls(**{**quiet, **fields})


#: Types of the flags that argparse does not check when a script builds TrainConfig itself.
_CONFIG_RULES: dict[str, Any] = {
    "n_timesteps": Int(low=1, none=True),
    "seed": Int(low=0),
    "eval_freq": Int(low=1, none=True),
    "n_eval_starts": Int(low=1, none=True),
    "save_freq": Int(),
    "vec_env": OneOf(("dummy", "subproc")),
    "num_threads": Int(low=0),
    "verbose": Int(low=0),
}


def _check_config(config: TrainConfig) -> None:
    for name, must in _CONFIG_RULES.items():
        check(name, getattr(config, name), must)
