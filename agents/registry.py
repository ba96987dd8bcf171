"""Name -> algorithm class, for LSPI, Stable-Baselines3, sb3-contrib and plug-ins.

SB3's algorithms are not subclassed or copied: the registry maps names to ``"module:Class"``
strings and imports a class only when asked for it. A user plugs in a new algorithm by passing
``"package.module:ClassName"`` (any class with SB3's interface: ``__init__(policy, env, ...)``,
``learn(total_timesteps, callback=...)``, ``predict``, ``save``).
"""

from __future__ import annotations

import difflib
import importlib
import os
import sys
from types import ModuleType
from typing import Any

#: Known algorithms. sb3-contrib's are listed too; they resolve only when it is installed.
ALGOS: dict[str, str] = {
    "lspi": "smembed.agents.lspi:LSPI",
    "a2c": "stable_baselines3:A2C",
    "ddpg": "stable_baselines3:DDPG",
    "dqn": "stable_baselines3:DQN",
    "ppo": "stable_baselines3:PPO",
    "sac": "stable_baselines3:SAC",
    "td3": "stable_baselines3:TD3",
    "ars": "sb3_contrib:ARS",
    "crossq": "sb3_contrib:CrossQ",
    "qrdqn": "sb3_contrib:QRDQN",
    "tqc": "sb3_contrib:TQC",
    "trpo": "sb3_contrib:TRPO",
    "ppo_mask": "sb3_contrib:MaskablePPO",
    "ppo_lstm": "sb3_contrib:RecurrentPPO",
}


def resolve_algorithm(name: str) -> type[Any]:
    """Return the algorithm class for a registry name or a ``"module:Class"`` path.

    Parameters
    ----------
    name : str
        A key of :data:`ALGOS` (case-insensitive) or ``"package.module:ClassName"``.

    Raises
    ------
    ValueError
        Unknown name (with the closest known names) or a malformed path.
    ImportError
        The module cannot be imported (for sb3-contrib names: says what to install).
    """
    if not isinstance(name, str) or not name:
        raise ValueError(f"algo must be a non-empty string; got {name!r}.")
    key = name.lower()
    if key in ALGOS:
        target = ALGOS[key]
    elif ":" in name:
        target = name
    else:
        close = difflib.get_close_matches(key, ALGOS, n=3, cutoff=0.5)
        hint = f" Did you mean {' or '.join(map(repr, close))}?" if close else ""
        raise ValueError(
            f"algo must be one of {sorted(ALGOS)} or 'package.module:ClassName'; "
            f"got {name!r}.{hint}"
        )
    module_name, _, class_name = target.partition(":")
    if not module_name or not class_name:
        raise ValueError(f"algo path must look like 'package.module:ClassName'; got {name!r}.")
    try:
        module = import_from_cwd(module_name)
    except ImportError as e:
        if module_name == "sb3_contrib":
            raise ImportError(
                f"algo {name!r} comes from sb3-contrib: pip install sb3-contrib"
            ) from e
        raise ImportError(f"cannot import module {module_name!r} for algo {name!r}: {e}") from e
    try:
        cls = getattr(module, class_name)
    except AttributeError as e:
        raise ValueError(
            f"module {module_name!r} has no class {class_name!r} (algo {name!r})."
        ) from e
    missing = [m for m in ("learn", "predict", "save") if not callable(getattr(cls, m, None))]
    if not isinstance(cls, type) or missing:
        raise ValueError(
            f"algo {name!r} must be a class with SB3's interface; it lacks {', '.join(missing)}."
        )
    return cls


def import_from_cwd(module_name: str) -> ModuleType:
    """Import a module, finding it in the current folder as ``python -m`` would.

    A console script (``smembed``) has its own folder on ``sys.path``, not the current one, so
    a user's ``mymodule.py`` beside them would not be found; when the plain import does not find
    the module, the current folder is put first on ``sys.path`` (where ``python -m`` puts it)
    and the import is tried again.
    """
    try:
        return importlib.import_module(module_name)
    except ModuleNotFoundError as e:
        top = module_name.split(".")[0]
        cwd = os.getcwd()
        if e.name not in (top, module_name) or cwd in sys.path:
            raise
        sys.path.insert(0, cwd)
        return importlib.import_module(module_name)


def algorithm_name(cls: type[Any]) -> str:
    """Return the registry name of a class, or its ``module:Class`` path."""
    owner = cls.__module__
    for key, target in ALGOS.items():
        module, _, klass = target.partition(":")
        if klass == cls.__name__ and (owner == module or owner.startswith(module + ".")):
            return key
    return f"{owner}:{cls.__qualname__}"
