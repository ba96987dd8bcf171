"""One way to check a user's argument: ``check(name, value, must)``.

This module is the one layer below ``envs``: it imports nothing of ours (only numpy), so
``envs``, ``agents``, ``embedding`` and ``benchmarks`` may all use it without breaking the
dependency rule. Every message has the same shape, scikit-learn's::

    n_actions must be 4 or 8; got 5.

and the error carries the parts (:attr:`ParameterError.parameter`, ``.must``, ``.got``) so that a
command line can say the same about its own flag (``--n-eval-starts must be ...``) instead of the
library's parameter name.

The requirement is a small object that describes itself and tests a value: :class:`Int`,
:class:`Real`, :class:`OneOf`, :class:`Bool`. scikit-learn's ``validate_params`` does the same
job but is private API with its own constraint language; these four cover every check here.

Examples
--------
>>> check("cell_size", 24, Int(low=4))
24
>>> check("epsilon", 1.5, Real(0, 1))
Traceback (most recent call last):
...
smembed._checks.ParameterError: epsilon must be a number in [0, 1]; got 1.5.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["Bool", "Int", "OneOf", "ParameterError", "Real", "check"]


class ParameterError(ValueError, TypeError):
    """A bad argument, ``"<parameter> must be <must>; got <got>."``.

    Both a ``ValueError`` and a ``TypeError`` (as scikit-learn's ``InvalidParameterError``), so
    callers that catch either keep working whether the value had the wrong type or range.
    """

    parameter: str | None
    must: str | None
    hint: str = ""

    def __init__(self, parameter: str, must: str | None = None, got: Any = None) -> None:
        if must is None:  # a message only: gymnasium's make re-raises type(e)(text) from e
            self.parameter = self.must = self.got = None
            super().__init__(parameter)
            return
        self.parameter, self.must, self.got = parameter, must, got
        super().__init__(self.message())

    def with_hint(self, hint: str) -> ParameterError:
        """Append ``hint`` (a sentence such as `` Did you mean 'gamma'?``) to the message."""
        self.hint = hint
        self.args = (self.message(),)
        return self

    def message(self, name: str | None = None) -> str:
        """Return the message, with ``name`` (a flag, say) in place of the parameter's name."""
        if self.must is None:
            return str(self)
        return f"{name or self.parameter} must be {self.must}; got {self.got!r}.{self.hint}"


def _is_int(value: Any) -> bool:
    return isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))


def _is_real(value: Any) -> bool:
    return _is_int(value) or isinstance(value, (float, np.floating))


def _same_kind(choice: Any, value: Any) -> bool:
    if isinstance(choice, bool) or choice is None:
        return value is choice or (isinstance(value, np.bool_) and bool(value) is choice)
    if _is_int(choice):
        return _is_int(value)
    return isinstance(value, type(choice))


def _range(low: Any, high: Any, low_open: bool = False, high_open: bool = False) -> str:
    if high is None:
        return f"> {low}" if low_open else f">= {low}"
    if low is None:
        return f"< {high}" if high_open else f"<= {high}"
    return f"in {'(' if low_open else '['}{low}, {high}{')' if high_open else ']'}"


def _within(v: float, low: Any, high: Any, low_open: bool, high_open: bool) -> bool:
    lo_ok = low is None or (v > low if low_open else v >= low)
    hi_ok = high is None or (v < high if high_open else v <= high)
    return lo_ok and hi_ok


@dataclass(frozen=True)
class Int:
    """An int (not a bool) in ``[low, high]``; ``none=True`` also accepts None."""

    low: int | None = None
    high: int | None = None
    none: bool = False

    def __str__(self) -> str:
        bounds = "" if self.low is None and self.high is None else " " + _range(self.low, self.high)
        return f"an int{bounds}" + (" or None" if self.none else "")

    def accepts(self, value: Any) -> bool:
        """Whether ``value`` meets the requirement."""
        if value is None:
            return self.none
        return _is_int(value) and _within(int(value), self.low, self.high, False, False)

    def convert(self, value: Any) -> int | None:
        """``value`` as a Python int (None stays None)."""
        return None if value is None else int(value)


@dataclass(frozen=True)
class Real:
    """A finite real number (int or float, not a bool) in the given range."""

    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False
    none: bool = False

    def __str__(self) -> str:
        if self.low is None and self.high is None:
            text = "a finite number"
        elif self.low == 0 and self.low_open and self.high is None:
            text = "a positive finite number"
        else:
            text = "a number " + _range(self.low, self.high, self.low_open, self.high_open)
        return text + (" or None" if self.none else "")

    def accepts(self, value: Any) -> bool:
        """Whether ``value`` meets the requirement."""
        if value is None:
            return self.none
        if not _is_real(value) or not math.isfinite(float(value)):
            return False
        return _within(float(value), self.low, self.high, self.low_open, self.high_open)

    def convert(self, value: Any) -> float | None:
        """``value`` as a Python float (None stays None)."""
        return None if value is None else float(value)


@dataclass(frozen=True)
class OneOf:
    """One of the given values, of the same kind: ``4.0`` or ``True`` is not the int ``4``."""

    choices: Sequence[Any]

    def __str__(self) -> str:
        items = [repr(c) for c in self.choices]
        if len(items) == 2:
            return f"{items[0]} or {items[1]}"
        return f"one of {', '.join(items)}"

    def accepts(self, value: Any) -> bool:
        """Whether ``value`` meets the requirement."""
        return any(_same_kind(c, value) and c == value for c in self.choices)

    def convert(self, value: Any) -> Any:
        """``value`` as it is (a numpy scalar as the Python one)."""
        return value.item() if isinstance(value, np.generic) else value


@dataclass(frozen=True)
class Bool:
    """A bool (Python or numpy), not a number or a string."""

    def __str__(self) -> str:
        return "a bool"

    def accepts(self, value: Any) -> bool:
        """Whether ``value`` meets the requirement."""
        return isinstance(value, (bool, np.bool_))

    def convert(self, value: Any) -> bool:
        """``value`` as a Python bool."""
        return bool(value)


def check(name: str, value: Any, must: Int | Real | OneOf | Bool) -> Any:
    """Return ``value`` (as a Python scalar) if it meets ``must``, else raise.

    Parameters
    ----------
    name : str
        The parameter's name, as the user wrote it (``"n_eval_starts"``).
    value : object
        What the user passed.
    must : Int, Real, OneOf or Bool
        What it must be.

    Returns
    -------
    object
        ``value`` converted (``int``, ``float``, ``bool``; a choice as it is).

    Raises
    ------
    ParameterError
        ``"<name> must be <must>; got <value>."`` (a ``ValueError`` and a ``TypeError``).
    """
    if not must.accepts(value):
        raise ParameterError(name, str(must), value)
    return must.convert(value)
