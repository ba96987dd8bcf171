"""Bridges: policies between two snapshots, searched for one at a level (embedding.bridges)."""

import math

import gymnasium as gym
import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st
from stable_baselines3.common.running_mean_std import RunningMeanStd

import smembed.envs  # noqa: F401
from smembed.embedding.bridges import blend, blend_normalization, bridge_search, narrow
from smembed.embedding.reading import BRIDGE_COLUMNS, LevelReadingCallback


def test_blend_is_the_straight_segment_and_keeps_integer_buffers():
    lo = {"w": torch.zeros(3), "n": torch.tensor(4)}
    hi = {"w": torch.tensor([2.0, 4.0, 6.0]), "n": torch.tensor(9)}
    assert torch.equal(blend(lo, hi, 0.0)["w"], lo["w"])
    assert torch.equal(blend(lo, hi, 1.0)["w"], hi["w"])
    assert torch.allclose(blend(lo, hi, 0.25)["w"], torch.tensor([0.5, 1.0, 1.5]))
    assert blend(lo, hi, 0.25)["n"].item() == 9  # not a float: the upper end's
    assert torch.equal(lo["w"], torch.zeros(3))  # the snapshots are left as they were


def test_blend_normalization_blends_means_and_variances():
    a, b = RunningMeanStd(shape=(2,)), RunningMeanStd(shape=(2,))
    a.mean, a.var, b.mean, b.var = np.zeros(2), np.ones(2), np.full(2, 4.0), np.full(2, 3.0)
    obs, ret = blend_normalization((a, None), (b, None), 0.5)
    assert np.allclose(obs.mean, 2.0) and np.allclose(obs.var, 2.0) and ret is None
    assert np.allclose(a.mean, 0.0)  # a copy
    assert blend_normalization(None, (b, None), 0.5)[0].mean.tolist() == [4.0, 4.0]


@settings(max_examples=60, deadline=None)
@given(
    q_lo=st.floats(0.0, 0.79),
    q_hi=st.floats(0.83, 1.0),
    power=st.floats(0.3, 3.0),
)
def test_the_search_reaches_the_tolerance_on_a_continuous_quality(q_lo, q_hi, power):
    level, tol, steps = 0.8, 0.01, 8
    calls = []

    def quality_of(alpha):
        calls.append(alpha)
        return q_lo + (q_hi - q_lo) * alpha**power

    found = bridge_search(quality_of, q_lo, q_hi, level, tol, steps)
    assert 0 < len(calls) <= steps and len(set(calls)) == len(calls)
    assert all(0 < a < 1 for a in found)
    a_lo, a_hi = narrow(level, q_lo, q_hi, found.items())
    q_above = found.get(a_hi, q_hi)
    assert level <= q_above <= level + tol
    assert a_lo < a_hi


def test_the_search_narrows_a_jump_it_cannot_cross_within_the_tolerance():
    """A greedy policy's quality may jump past the level at one alpha: the bracket shrinks."""
    jump = 0.3

    def quality_of(alpha):
        return 0.7 if alpha < jump else 0.95

    found = bridge_search(quality_of, 0.7, 0.95, 0.8, 0.01, 6)
    a_lo, a_hi = narrow(0.8, 0.7, 0.95, found.items())
    assert a_lo < jump <= a_hi and a_hi - a_lo < 0.1


def test_no_search_where_the_upper_end_is_already_within_the_tolerance():
    def never(alpha):
        raise AssertionError("no rollout is needed")

    assert bridge_search(never, 0.5, 0.805, 0.8, 0.01, 4) == {}
    assert bridge_search(never, 0.5, 0.95, 0.8, 0.01, 0) == {}


def test_a_failed_evaluation_counts_as_below_the_level():
    found = bridge_search(lambda a: math.nan if a < 0.5 else 0.805, 0.5, 0.95, 0.8, 0.01, 6)
    a_lo, a_hi = narrow(0.8, 0.5, 0.95, found.items())
    assert found[a_hi] == 0.805 and (a_lo == 0.0 or math.isnan(found[a_lo]))


def test_narrow_is_the_first_crossing_on_the_segment():
    # as on the snapshots: the first point at or above the level and the one before it
    found = [(0.2, 0.75), (0.4, 0.79), (0.5, 0.82), (0.7, 0.78), (0.8, 0.85)]
    assert narrow(0.8, 0.7, 0.9, found) == (0.4, 0.5)
    # a tiny alpha that already acts like the upper end is where the segment crosses
    assert narrow(0.8, 0.7, 0.9, [(0.001, 0.9), (0.01, 0.9)]) == (0.0, 0.001)
    assert narrow(0.8, 0.7, 0.9, []) == (0.0, 1.0)
    assert narrow(0.8, 0.7, 0.9, [(0.3, math.nan), (0.6, 0.79)]) == (0.6, 1.0)


@pytest.mark.slow
def test_the_callback_reads_wide_brackets_between_bridges():
    from stable_baselines3 import DQN

    layout = "open"
    env = gym.make("GridWorld-v0", layout=layout)
    settings = {"learning_starts": 1000, "train_freq": 4, "target_update_interval": 100,
                "exploration_fraction": 0.3, "learning_rate": 1e-3, "gamma": 0.95}  # fmt: skip
    model = DQN("MlpPolicy", env, seed=1, verbose=0, **settings)
    levels = {"below": 0.8, "competence": 0.9}
    cb = LevelReadingCallback(
        gym.make("GridWorld-v0", layout=layout), levels=levels, quality="optimality",
        n_snapshots=50, coarse=10, seed=0, log_figures=False, bridge_steps=4,
    )  # fmt: skip
    model.learn(10000, callback=cb)
    bridged = [r for r in cb.rows if "bridge_alpha" in r]
    assert bridged, "the run has a bracket wider than the tolerance"
    for r in bridged:
        lo, hi, alpha = (r[c] for c in BRIDGE_COLUMNS)
        assert r["checkpoint"] == lo and 0 < alpha < 1
        assert cb.snapshots[lo].timesteps <= r["timesteps"] <= cb.snapshots[hi].timesteps
    for (name, stride), (low, high) in cb.reads.items():
        b = cb.brackets[(name, stride)]

        def quality(point):
            return cb.bridges[point] if isinstance(point, tuple) else cb.qualities[point]

        # the read's two points bracket the level, on the snapshots' bracket's segment
        assert quality(high) >= levels[name] and (low is None or quality(low) < levels[name])
        for point in (low, high):
            if isinstance(point, tuple):
                assert point[:2] == (b.lower, b.upper)
        for point in (low, high):
            if isinstance(point, tuple):  # embedded: the report reads it
                (row,) = [r for r in bridged if tuple(r[c] for c in BRIDGE_COLUMNS) == point]
                assert row["embedded"] == 1 and row.get("graded_error") is not None
    embedded = {tuple(r[c] for c in BRIDGE_COLUMNS) for r in bridged if r["embedded"]}
    ends = {p for pair in cb.reads.values() for p in pair if isinstance(p, tuple)}
    assert ends and embedded == ends
    # the history (the writers' checkpoints) holds snapshots only; the model its final policy
    assert all("bridge_alpha" not in r for r in cb.history)
    final = cb.snapshots[-1].state
    assert all((model.policy.state_dict()[k] == v).all() for k, v in final.items())


def test_bridge_settings_are_checked():
    with pytest.raises(ValueError, match="bridge_steps"):
        LevelReadingCallback(gym.make("GridWorld-v0"), levels={"c": 0.9}, bridge_steps=-1)
    with pytest.raises(ValueError, match="bridge_tolerance"):
        LevelReadingCallback(gym.make("GridWorld-v0"), levels={"c": 0.9}, bridge_tolerance=2.0)
