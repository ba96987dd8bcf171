"""``smembed train``'s command line, generated from :class:`TrainConfig`, and its entry points.

:func:`add_arguments` makes one flag per field (the zoo's ``train.py`` names, and ours) and
:func:`config_from_args` turns the parsed flags back into a :class:`TrainConfig`;
:func:`flag_of` and :func:`describe_error` word an error by the flag the user set. :func:`main`
(a config in, the run's results out) is for scripts and tests, :func:`run` for the command line.
"""

from __future__ import annotations

import argparse
import sys
import typing
from dataclasses import Field, fields
from typing import Any

from smembed._checks import ParameterError
from smembed.benchmarks.common.errors import UsageError
from smembed.benchmarks.train.config import TrainConfig
from smembed.benchmarks.train.literal import parse_key_values
from smembed.benchmarks.train.preparation import prepare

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
    """One line: a :class:`ParameterError` in ``error``'s chain said about the user's flag.

    Too few evaluation starts when ``--n-eval-starts`` was not given are the env's doing (a
    layout of one or two free cells): the error names ``--env-kwargs`` (or ``--env``).
    """
    cause: BaseException | None = error
    while cause is not None:
        if isinstance(cause, ParameterError) and cause.parameter is not None:
            if cause.parameter == "n_eval_starts" and config and config.n_eval_starts is None:
                return _too_few_starts(cause, config)
            return cause.message(flag_of(cause.parameter, config))
        cause = cause.__cause__ or cause.__context__
    return str(error)


def _too_few_starts(cause: ParameterError, config: TrainConfig) -> str:
    """Word an env (as the flags make it) with fewer evaluation starts than a measure needs."""
    got = cause.got
    n = got[0] if isinstance(got, tuple) and got else got
    need = str(cause.must).replace("an int ", "").replace(" that the env can supply", "")
    if config.env_kwargs:
        flag = "--env-kwargs " + " ".join(config.env_kwargs)
        what = f"give {config.env} evaluation starts {need} (a 2-D embedding needs them)"
    else:
        flag = "--env"
        what = f"be an env with evaluation starts {need} (a 2-D embedding needs them)"
    return f"{flag} must {what}; got {n} starts (--n-eval-starts was not given)."


def main(config: TrainConfig) -> dict[str, Any]:
    """Prepare and train (see :meth:`TrainingRun.train` for what is returned)."""
    return prepare(config).train()


def run(args: argparse.Namespace) -> int:
    """Run from parsed flags: a bad setting is a :class:`UsageError` before anything is written.

    Returns the run's exit code: 0 completed, 1 failed (no checkpoint could be measured), 130 or
    143 stopped by SIGINT or SIGTERM.
    """
    import gymnasium

    from smembed.benchmarks.common.io import is_output_error

    config = None
    try:
        config = config_from_args(args)
        prepared = prepare(config)
    except OSError as e:
        if is_output_error(e):  # the run folder could not be written: exit 1, one line
            raise
        raise UsageError(describe_error(e, config)) from e
    except (ValueError, TypeError, ImportError, gymnasium.error.Error) as e:
        raise UsageError(describe_error(e, config)) from e
    result = prepared.train()
    if result["status"] == "failed":  # trained and saved, but something it owes is missing
        print(f"smembed: error: {result['reason']}", file=sys.stderr, flush=True)
    return int(result["exit_code"])
