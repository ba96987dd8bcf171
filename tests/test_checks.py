"""``smembed._checks``: one message shape, the requirement, and the value that broke it."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from smembed._checks import Bool, Int, OneOf, ParameterError, Real, check


@pytest.mark.parametrize(
    ("value", "must", "message"),
    [
        (3, Int(low=4), "cell_size must be an int >= 4; got 3."),
        (True, Int(low=1), "cell_size must be an int >= 1; got True."),
        (2.0, Int(low=1), "cell_size must be an int >= 1; got 2.0."),
        (100, Int(1, 99), "cell_size must be an int in [1, 99]; got 100."),
        ("x", Int(low=1, none=True), "cell_size must be an int >= 1 or None; got 'x'."),
        (0.0, Real(0, low_open=True), "cell_size must be a positive finite number; got 0.0."),
        (float("nan"), Real(0, 1), "cell_size must be a number in [0, 1]; got nan."),
        (float("inf"), Real(), "cell_size must be a finite number; got inf."),
        (4.0, OneOf((4, 8)), "cell_size must be 4 or 8; got 4.0."),
        (True, OneOf((1, 2, 3)), "cell_size must be one of 1, 2, 3; got True."),
        ("a", OneOf(("b", "c", None)), "cell_size must be one of 'b', 'c', None; got 'a'."),
        (1, Bool(), "cell_size must be a bool; got 1."),
    ],
)
def test_message_names_parameter_requirement_and_value(value, must, message):
    with pytest.raises(ParameterError) as info:
        check("cell_size", value, must)
    assert str(info.value) == message
    assert isinstance(info.value, ValueError) and isinstance(info.value, TypeError)
    assert info.value.message("--cell-size").startswith("--cell-size must be")


@pytest.mark.parametrize(
    ("value", "must", "expected"),
    [
        (np.int64(5), Int(1, 5), 5),
        (None, Int(none=True), None),
        (np.float32(0.5), Real(0, 1), 0.5),
        (1, Real(0, 1), 1.0),
        (np.bool_(True), Bool(), True),
        (np.int32(8), OneOf((4, 8)), 8),
    ],
)
def test_accepted_values_come_back_as_python_scalars(value, must, expected):
    out = check("x", value, must)
    assert out == expected and type(out) is type(expected)


@given(st.integers(-1000, 1000), st.integers(-1000, 1000), st.integers(-1000, 1000))
def test_int_range_is_inclusive(v, a, b):
    low, high = min(a, b), max(a, b)
    assert Int(low, high).accepts(v) == (low <= v <= high)


@given(st.floats(allow_nan=True, allow_infinity=True))
def test_open_interval_excludes_its_ends_and_non_finite(v):
    assert Real(0, 1, low_open=True, high_open=True).accepts(v) == (0 < v < 1)
