"""``smembed train``: train an agent and log its sensorimotor embedding at every checkpoint.

Flags follow rl-baselines3-zoo's ``train.py``. The run folder is the zoo's
(``<log-folder>/<algo>/<env>_<n>/``) and holds the final model, ``config.yml``,
``embedding.csv`` (one row per checkpoint) and ``figures/``; TensorBoard logs go under
``--tensorboard-log``.

Laid out as rl-baselines3-zoo splits ``train.py`` from ``exp_manager.py``, by what each part does:

- :mod:`~smembed.benchmarks.train.config`: :class:`TrainConfig`, one field per flag, with the
  flag's help in the field's metadata;
- :mod:`~smembed.benchmarks.train.cli`: the command line generated from :class:`TrainConfig`
  (:func:`add_arguments`, :func:`config_from_args`), the wording of errors by flag, and the entry
  points :func:`main` (scripts) and :func:`run` (the command line);
- :mod:`~smembed.benchmarks.train.hyperparams`: the hyperparameter files (:func:`load_hyperparams`)
  and the checks of their values and names;
- :mod:`~smembed.benchmarks.train.preparation`: :func:`prepare` and its steps (:func:`resolve`,
  the env and output checks, :func:`make_envs`, :func:`make_model`,
  :func:`make_embedding_callback`, :func:`write_config`); nothing is written before every check
  has passed;
- :mod:`~smembed.benchmarks.train.training`: :class:`TrainingRun`, which trains, saves and
  records the run's status (what a run guarantees: ``docs/reliability.md``);
- :mod:`~smembed.benchmarks.train.literal` (safe value parsing),
  :mod:`~smembed.benchmarks.train.zoo_keys` (the zoo's keys of an entry) and
  :mod:`~smembed.benchmarks.train.untrained` (measuring a policy that is not trained).

The signal-safe writes (:class:`StopOnSignal`, :func:`save_atomic`, :func:`write_status`) are
:mod:`smembed.benchmarks.common.io`'s, shared with the suite. Every name this package offered as
one module is importable from here.
"""

from smembed.benchmarks.common.io import STATUS_FILE, StopOnSignal, save_atomic, write_status
from smembed.benchmarks.train.cli import (
    add_arguments,
    config_from_args,
    describe_error,
    flag_of,
    main,
    run,
)
from smembed.benchmarks.train.config import TrainConfig
from smembed.benchmarks.train.hyperparams import (
    HYPERPARAMS_DIR,
    hp_source,
    load_hyperparams,
    raw_hyperparams,
)
from smembed.benchmarks.train.literal import parse_key_values, parse_value
from smembed.benchmarks.train.preparation import (
    Settings,
    check_device,
    check_env_id,
    check_outputs_and_device,
    check_writable,
    file_entry,
    make_embedding_callback,
    make_envs,
    make_model,
    next_run_folder,
    prepare,
    resolve,
    write_config,
)
from smembed.benchmarks.train.training import TrainingRun, zoo_params_dir

__all__ = [
    "HYPERPARAMS_DIR",
    "STATUS_FILE",
    "Settings",
    "StopOnSignal",
    "TrainConfig",
    "TrainingRun",
    "add_arguments",
    "check_device",
    "check_env_id",
    "check_outputs_and_device",
    "check_writable",
    "config_from_args",
    "describe_error",
    "file_entry",
    "flag_of",
    "hp_source",
    "load_hyperparams",
    "main",
    "make_embedding_callback",
    "make_envs",
    "make_model",
    "next_run_folder",
    "parse_key_values",
    "parse_value",
    "prepare",
    "raw_hyperparams",
    "resolve",
    "run",
    "save_atomic",
    "write_config",
    "write_status",
    "zoo_params_dir",
]
