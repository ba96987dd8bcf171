"""rl-baselines3-zoo's keys of a hyperparameter entry that are not the algorithm's arguments.

``normalize``, ``env_wrapper``, ``frame_stack``, ``callback`` and ``lin_`` schedules, resolved the
zoo's way (classes imported by name, never evaluated).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

#: Keys of a zoo hyperparameter entry that are not arguments of the algorithm.
ZOO_KEYS = ("normalize", "env_wrapper", "frame_stack", "callback")


#: Hyperparameters that may be a ``lin_<initial value>`` schedule (the zoo's).
SCHEDULE_KEYS = ("learning_rate", "clip_range", "clip_range_vf")


@dataclass(frozen=True)
class ZooKeys:
    """rl-baselines3-zoo's env and callback keys, resolved (classes imported, never evaluated)."""

    normalize: dict[str, Any] | None = None
    """``VecNormalize`` keyword arguments, or None for no normalisation."""
    env_wrappers: tuple[tuple[type[Any], dict[str, Any]], ...] = ()
    frame_stack: int | None = None
    callbacks: tuple[tuple[type[Any], dict[str, Any]], ...] = ()

    def wrap(self, env: Any) -> Any:
        """Apply the ``env_wrapper`` classes to a gymnasium env, in order."""
        for cls, kwargs in self.env_wrappers:
            env = cls(env, **kwargs)
        return env


def _import_class(path: Any, key: str) -> type[Any]:
    import importlib

    module, _, name = str(path).rpartition(".")
    if not isinstance(path, str) or not module:
        raise ValueError(f"{key} must name a class as 'package.module.Class'; got {path!r}.")
    try:
        return getattr(importlib.import_module(module), name)
    except (ImportError, AttributeError) as e:
        raise ValueError(f"{key}: cannot import {path!r} ({e}).") from e


def _classes(value: Any, key: str) -> tuple[tuple[type[Any], dict[str, Any]], ...]:
    """Resolve the zoo's ``'a.B'``, ``['a.B', {'c.D': {kw: 1}}]`` or ``{'a.B': {...}}`` forms."""
    items = value if isinstance(value, list) else [value]
    out = []
    for item in items:
        if isinstance(item, dict) and len(item) == 1:
            ((path, kwargs),) = item.items()
            if not isinstance(kwargs, (dict, type(None))):
                raise ValueError(f"{key} {path}: arguments must be a mapping; got {kwargs!r}.")
            out.append((_import_class(path, key), dict(kwargs or {})))
        else:
            out.append((_import_class(item, key), {}))
    return tuple(out)


def _schedules(hp: dict[str, Any]) -> None:
    from stable_baselines3.common.utils import LinearSchedule

    for key in SCHEDULE_KEYS:
        value = hp.get(key)
        if isinstance(value, str):
            kind, _, initial = value.partition("_")
            try:
                start = float(initial) if kind == "lin" else None
            except ValueError:
                start = None
            if start is None:
                raise ValueError(f"{key} must be a number or 'lin_<number>'; got {value!r}.")
            hp[key] = LinearSchedule(start, 0.0, 1.0)  # the zoo's: initial * progress_remaining


def _normalize_kwargs(normalize: Any, hp: dict[str, Any]) -> dict[str, Any] | None:
    if normalize is None or normalize is False:
        return None
    if normalize is True:
        kwargs: dict[str, Any] = {}
    elif isinstance(normalize, dict):
        kwargs = dict(normalize)
    else:
        raise ValueError(
            f"normalize must be true, false or a dict of VecNormalize arguments; got {normalize!r}."
        )
    if "gamma" in hp:
        kwargs.setdefault("gamma", hp["gamma"])  # as the zoo does
    return kwargs


def resolve_zoo_keys(hp: dict[str, Any], *, batch: bool, algo: str) -> ZooKeys:
    """Take the zoo's keys out of ``hp`` and resolve them; ``lin_`` schedules in place.

    Raises
    ------
    ValueError
        A value of the wrong form, a class that cannot be imported, or ``normalize`` /
        ``frame_stack`` with a batch algorithm (one plain env): naming the key.
    """
    _schedules(hp)
    given = {k: hp.pop(k) for k in ZOO_KEYS if k in hp}
    for key in ("normalize", "frame_stack"):
        if batch and given.get(key):
            raise ValueError(
                f"{key} is not supported with {algo}: a batch algorithm trains on one plain env, "
                "without VecEnv wrappers."
            )
    stack = given.get("frame_stack")
    if stack is not None and (isinstance(stack, bool) or not isinstance(stack, int) or stack < 1):
        raise ValueError(f"frame_stack must be an int >= 1; got {stack!r}.")
    return ZooKeys(
        normalize=_normalize_kwargs(given.get("normalize"), hp),
        env_wrappers=_classes(given["env_wrapper"], "env_wrapper")
        if given.get("env_wrapper")
        else (),
        frame_stack=stack,
        callbacks=_classes(given["callback"], "callback") if given.get("callback") else (),
    )
