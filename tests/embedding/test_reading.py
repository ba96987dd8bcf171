"""Reading a run at quality levels: the bracket search, interpolation and the callback."""

import math

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import smembed.envs  # noqa: F401
from smembed.embedding.reading import (
    KEEP_BYTES,
    Bracket,
    LevelReadingCallback,
    bracket,
    interpolate,
    search,
)


def test_bracket_is_the_first_at_or_above_and_the_one_before():
    q = {0: 0.1, 3: 0.5, 5: 0.92, 7: 0.85, 9: 1.0}
    assert bracket(q, 0.9) == Bracket(0.9, 1, 3, 5)
    assert bracket(q, 0.05) == Bracket(0.05, 1, None, 0)
    assert bracket(q, 1.01).censored
    # on every other snapshot (and the last), 3, 5 and 7 are off the grid
    assert bracket(q, 0.9, stride=2) == Bracket(0.9, 2, 0, 9)
    assert bracket({0: 0.0, 1: math.nan, 2: 0.95}, 0.9) == Bracket(0.9, 1, 1, 2)


def test_interpolate_is_linear_in_quality_and_exact_at_the_upper_end():
    assert interpolate(0.9, 0.8, 0.2, 1.0, 0.6) == pytest.approx(0.4)
    assert interpolate(0.9, 0.5, 0.1, 0.9, 0.7) == 0.7
    assert interpolate(0.9, 0.95, 0.3, 0.95, 0.5) == 0.5  # no spread: the upper end


def _tight(q, level, stride, n):
    """The bracket of the evaluated qualities joins adjacent grid snapshots."""
    b = bracket(q, level, stride, n - 1)
    if b.upper is None:
        return True
    low = -1 if b.lower is None else b.lower
    between = [i for i in range(low + 1, b.upper) if i % stride == 0 or i == n - 1]
    return not between and q[b.upper] >= level and (b.lower is None or q[b.lower] < level)


@settings(max_examples=200, deadline=None)
@given(
    steps=st.lists(st.floats(0, 0.2), min_size=2, max_size=120),
    levels=st.lists(st.floats(0.05, 1.2), min_size=1, max_size=3),
    coarse=st.integers(1, 15),
)
def test_search_finds_the_first_crossing_of_a_rising_quality(steps, levels, coarse):
    quality = np.minimum(np.cumsum(steps), 1.0)
    asked = []

    def quality_of(i):
        asked.append(i)
        return float(quality[i])

    n = len(quality)
    q = search(quality_of, n, levels, coarse)
    assert len(asked) == len(set(asked)) == len(q)  # each snapshot asked once
    full = dict(enumerate(quality.tolist()))
    for level in levels:
        for stride in (1, 2):
            assert bracket(q, level, stride, n - 1) == bracket(full, level, stride, n - 1)


@settings(max_examples=200, deadline=None)
@given(
    values=st.lists(st.floats(0, 1), min_size=2, max_size=120),
    levels=st.lists(st.floats(0.05, 1.0), min_size=1, max_size=3),
    coarse=st.integers(1, 15),
)
def test_search_leaves_every_bracket_tight_whatever_the_curve(values, levels, coarse):
    n = len(values)
    q = search(lambda i: values[i], n, levels, coarse)
    assert {*range(0, n, coarse), n - 1} <= q.keys()
    for level in levels:
        for stride in (1, 2):
            assert _tight(q, level, stride, n)


def test_search_evaluates_far_fewer_snapshots_than_it_keeps():
    quality = np.clip(np.linspace(-0.5, 1.3, 101), 0, 1)
    q = search(lambda i: float(quality[i]), 101, [0.8, 0.9, 1.0], coarse=10)
    assert len(q) < 30
    assert bracket(q, 0.9) == Bracket(0.9, 1, 77, 78)


def test_search_rejects_a_bad_grid():
    with pytest.raises(ValueError, match="coarse"):
        search(lambda i: 0.0, 10, [0.5], coarse=0)


@pytest.mark.slow
def test_the_callback_embeds_the_brackets_and_writes_every_evaluated_snapshot(tmp_path):
    from stable_baselines3 import PPO

    env = gym.make("GridWorld-v0", layout="open")
    model = PPO("MlpPolicy", env, n_steps=64, batch_size=64, n_epochs=4, seed=0, verbose=0)
    levels = {"below": 0.3, "competence": 0.6}
    cb = LevelReadingCallback(
        gym.make("GridWorld-v0", layout="open"), levels=levels, quality="optimality",
        n_snapshots=40, coarse=8, seed=0, log_path=tmp_path, log_figures=False,
    )  # fmt: skip
    model.learn(2560, callback=cb)
    n = len(cb.snapshots)
    # PPO changes its policy once per rollout (64 steps): a snapshot at each rollout's start,
    # at the timesteps the policy was trained on, and the final policy
    assert [s.timesteps for s in cb.snapshots] == list(range(0, 2561, 64))
    rows = cb.rows
    assert [r["checkpoint"] for r in rows] == sorted(cb.qualities)
    embedded = {r["checkpoint"] for r in rows if r["embedded"]}
    ends = {i for b in cb.brackets.values() for i in (b.lower, b.upper) if i is not None}
    assert embedded == {0, n - 1} | ends
    assert all(r.get("procrustes_error") is not None for r in rows if r["embedded"])
    assert all("procrustes_error" not in r for r in rows if not r["embedded"])
    # whoever reads the rows again finds the same brackets
    q = {r["checkpoint"]: r["optimality"] for r in rows}
    for (name, stride), b in cb.brackets.items():
        assert bracket(q, levels[name], stride, n - 1) == b
        assert _tight(q, levels[name], stride, n)
    assert [r["checkpoint"] for r in cb.history] == sorted(embedded)
    csv_rows = (tmp_path / "embedding.csv").read_text().splitlines()
    assert len(csv_rows) == 1 + len(embedded)
    # the model is left with its final policy
    final = cb.snapshots[-1].state
    assert all((model.policy.state_dict()[k] == v).all() for k, v in final.items())


def _read_ppo(keep_bytes, monkeypatch):
    """Read a short PPO run on the open grid; return the callback and the rollouts it made."""
    from stable_baselines3 import PPO

    from smembed.embedding import quality, reading

    calls = []
    for module in (quality, reading):  # the embedding's rollouts, and the search's
        real = module.rollout
        monkeypatch.setattr(
            module, "rollout", lambda *a, _r=real, **k: calls.append(1) or _r(*a, **k)
        )
    env = gym.make("GridWorld-v0", layout="open")
    model = PPO("MlpPolicy", env, n_steps=64, batch_size=64, n_epochs=4, seed=0, verbose=0)
    cb = LevelReadingCallback(
        gym.make("GridWorld-v0", layout="open"), levels={"below": 0.3, "competence": 0.6},
        quality="optimality", n_snapshots=40, coarse=8, seed=0, log_figures=False,
        keep_bytes=keep_bytes,
    )  # fmt: skip
    model.learn(2560, callback=cb)
    return cb, len(calls)


@pytest.mark.slow
def test_a_searched_snapshot_is_embedded_from_the_searchs_rollouts(monkeypatch):
    """The same rows as rolling it out again, with one rollout fewer per such snapshot."""
    again, n_again = _read_ppo(0, monkeypatch)  # nothing kept: every embedding rolls out
    reused, n_reused = _read_ppo(KEEP_BYTES, monkeypatch)
    searched = set(reused.qualities) - {r["checkpoint"] for r in reused.rows if not r["embedded"]}
    embedded = {r["checkpoint"] for r in reused.rows if r["embedded"]}
    assert embedded and searched == embedded  # every embedded snapshot was searched here
    assert n_again - n_reused == len(embedded)
    timing = {"eval_time", "timings"}
    for a, b in zip(again.rows, reused.rows, strict=True):
        assert {k: v for k, v in a.items() if k not in timing and not k.startswith("time_")} == {
            k: v for k, v in b.items() if k not in timing and not k.startswith("time_")
        }
    assert not reused._kept  # nothing is held after the read


def test_given_trajectories_must_be_the_rollouts_asked_for():
    from smembed.embedding import PoseEchoPolicy, evaluate, rollout

    env = gym.make("GridWorld-v0", layout="open")
    policy = PoseEchoPolicy(env.observation_space, env.action_space, seed=0)  # deterministic
    starts = np.array([[0, 0], [0, 3], [4, 4], [7, 2]])
    trajs = rollout(policy, env, starts, seed=0, max_steps=20)
    report = evaluate(policy, env, starts, seed=0, max_steps=20, trajectories=trajs)
    fresh = evaluate(policy, env, starts, seed=0, max_steps=20)
    assert report.timings["rollout"] == 0.0 and report.trajectories is trajs
    assert report.procrustes_error == pytest.approx(fresh.procrustes_error)
    with pytest.raises(ValueError, match=r"trajectories must start from the 3 starts given; got 4"):
        evaluate(policy, env, starts[:3], seed=0, trajectories=trajs)
    with pytest.raises(ValueError, match=r"trajectories must have n_samples \(2\)"):
        evaluate(policy, env, starts, seed=0, n_samples=2, trajectories=trajs)


@pytest.mark.slow
def test_lspi_reads_every_iteration_as_a_snapshot():
    from smembed.agents import LSPI

    env = gym.make("GridWorld-v0", layout="open")
    model = LSPI("LinearQPolicy", env, seed=0)
    cb = LevelReadingCallback(
        gym.make("GridWorld-v0", layout="open"), levels={"competence": 0.9},
        quality="optimality", seed=0, log_figures=False,
    )  # fmt: skip
    model.learn(2000, callback=cb)
    steps = [s.timesteps for s in cb.snapshots]
    assert steps == list(range(len(steps)))  # one per policy iteration, as LSPI counts them
    b = cb.brackets[("competence", 1)]
    assert b.upper is not None and cb.qualities[b.upper] >= 0.9


def test_levels_must_be_numbers():
    with pytest.raises(ValueError, match="levels"):
        LevelReadingCallback(gym.make("GridWorld-v0"), levels={"competence": "high"})
