"""Safe, strict parsing of command-line and hyperparameter values: literals, no ``eval``."""

from __future__ import annotations

import ast
import re
from typing import Any

#: Activation functions the hyperparameter values may name (``nn.ReLU``): no ``eval``.
_SAFE_NAMES = ("ReLU", "Tanh", "ELU", "LeakyReLU", "GELU", "SiLU", "Sigmoid")


#: Classes of ours the values may name bare (``features_extractor_class=PooledEyeExtractor``).
_SAFE_CLASSES = {"PooledEyeExtractor": "smembed.agents.extractors"}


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
