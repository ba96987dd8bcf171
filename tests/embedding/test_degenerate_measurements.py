"""A policy that measures badly gives a flagged row; a broken measurement raises (issue 13)."""

import csv
import warnings

import gymnasium as gym
import numpy as np
import pytest
import scipy.sparse.linalg
from stable_baselines3.common.logger import configure

from smembed import envs  # noqa: F401  (registers the ids)
from smembed._checks import ParameterError
from smembed.embedding import mds
from smembed.embedding.callback import SensorimotorEmbeddingCallback
from tests.embedding.helpers import ConstantPolicy, GreedyPolicy

#: 13 x 13 open room: 168 starts, more than mds.DENSE_MAX_N, so the Lanczos path runs.
BIG_ROOM = ["." * 13] * 12 + ["." * 12 + "G"]


def test_classical_mds_of_all_zero_distances_at_n_150():
    assert 150 > mds.DENSE_MAX_N  # the eigsh path, where ARPACK raised ArpackError
    out = mds.classical_mds(np.zeros((150, 150)))
    assert out.shape == (150, 2) and np.all(out == 0)


def test_eigsh_failure_falls_back_to_dense_eigh_with_a_warning(monkeypatch):
    x = np.random.default_rng(0).standard_normal((150, 3))
    d = np.linalg.norm(x[:, None] - x[None], axis=2)
    expected = mds.classical_mds(d, solver="eigh")

    def fail(*args, **kwargs):
        raise scipy.sparse.linalg.ArpackError(-9)

    monkeypatch.setattr(scipy.sparse.linalg, "eigsh", fail)
    with pytest.warns(UserWarning, match="eigsh failed"):
        got = mds.classical_mds(d, solver="eigsh")
    np.testing.assert_allclose(got, expected, atol=1e-9)


class _Model:
    """Just enough of an SB3 model for the callback: a policy, an env and a logger."""

    def __init__(self, policy, env):
        self.policy_fn, self.env, self.num_timesteps = policy, env, 0
        self.logger = configure(None, [])

    def predict(self, *args, **kwargs):
        return self.policy_fn.predict(*args, **kwargs)

    def get_env(self):
        return self.env


def _callback(tmp_path, policy=None, **kwargs):
    env = gym.make("GridWorld-v0", layout=BIG_ROOM)
    cb = SensorimotorEmbeddingCallback(
        env, n_eval_starts=150, log_path=tmp_path, log_figures=False, seed=0, **kwargs
    )
    cb.init_callback(_Model(policy or ConstantPolicy(0), env))
    return cb


def _rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def test_constant_policy_at_n_150_is_a_flagged_row(tmp_path):
    cb = _callback(tmp_path)
    report = cb.checkpoint()
    assert report is not None and report.n_points == 150
    (row,) = _rows(cb.csv_path)
    assert float(row["procrustes_error"]) == 1.0 and "all trajectories identical" in row["warnings"]
    assert cb.n_failed == 0


def test_nan_from_a_user_distance_is_a_flagged_row_not_a_crash(tmp_path):
    def nan_distance(sequences):
        return np.full((len(sequences), len(sequences)), np.nan)

    env = gym.make("GridWorld-v0", layout=BIG_ROOM)
    cb = _callback(tmp_path, GreedyPolicy(env), distance=nan_distance)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert cb.checkpoint() is None
    (row,) = _rows(cb.csv_path)
    assert "embedding failed" in row["warnings"] and "finite" in row["warnings"]
    assert cb.n_failed == 1


def test_a_broken_setting_at_a_checkpoint_raises(tmp_path):
    cb = _callback(tmp_path)
    cb.eval_kwargs["aggregate"] = "max"
    with pytest.raises(ParameterError, match="aggregate must be"):
        cb.checkpoint()


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"distance": "foo"}, "distance must be one of"),
        ({"n_eval_starts": 2}, r"n_eval_starts must be an int >= 3 or None; got 2"),
        ({"n_eval_starts": 10_000}, r"n_eval_starts must be an int in \[1, 168\]; got 10000"),
    ],
)
def test_settings_that_cannot_measure_are_errors_at_construction(kwargs, match):
    env = gym.make("GridWorld-v0", layout=BIG_ROOM)
    with pytest.raises(ValueError, match=match):
        SensorimotorEmbeddingCallback(env, **kwargs)
