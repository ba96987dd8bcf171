"""The hyperparameter files (rl-baselines3-zoo's format) and the checks of their values.

:func:`load_hyperparams` reads an algorithm's entry for an env (parsed safely, never evaluated),
:func:`raw_hyperparams` the same entry as written (for the zoo's ``config.yml``);
:func:`_check_hyperparams` checks the values of the common SB3 hyperparameters and
:func:`_check_hyperparam_names` their names against the algorithm's arguments.
"""

from __future__ import annotations

import difflib
import inspect
from pathlib import Path
from typing import Any

from smembed._checks import Int, ParameterError, Real, check
from smembed.benchmarks.train.literal import parse_value
from smembed.benchmarks.train.zoo_keys import SCHEDULE_KEYS, ZOO_KEYS

#: ``benchmarks/hyperparams/``: rl-baselines3-zoo-format files, one per algorithm.
HYPERPARAMS_DIR = Path(__file__).parent.parent / "hyperparams"


def load_hyperparams(
    algo: str, env_id: str, directory: Path | None = None, conf_file: str | None = None
) -> dict[str, Any]:
    """Read the zoo-format entry for ``env_id`` (or ``default``) of ``<directory>/<algo>.yml``.

    ``directory`` is :data:`HYPERPARAMS_DIR` unless given (looked up at each call).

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
    algo: str, env_id: str, directory: Path | None = None, conf_file: str | None = None
) -> dict[str, Any]:
    """Return the entry :func:`load_hyperparams` reads, with its values as written."""
    return dict(_entry(algo, env_id, directory, conf_file)[1])


def _entry(
    algo: str, env_id: str, directory: Path | None, conf_file: str | None
) -> tuple[str, dict[str, Any]]:
    import yaml

    directory = HYPERPARAMS_DIR if directory is None else directory  # read when called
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
