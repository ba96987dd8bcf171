import gymnasium as gym
import numpy as np
import pytest
from scipy.spatial.distance import pdist, squareform

from smembed import envs  # noqa: F401  (registers GridWorld-v0)
from smembed.embedding import (
    BASELINES,
    evaluate_baseline,
    evaluate_isomap,
    evaluate_sensor_mds,
    exploration_graph,
)


@pytest.fixture(scope="module")
def open_env():
    return gym.make("GridWorld-v0", layout="open")


def test_exploration_graph_of_the_open_grid(open_env):
    nodes, graph = exploration_graph(open_env, n_steps=5000, seed=0)
    assert nodes.shape == (100, 2)
    assert graph.shape == (100, 100)
    np.testing.assert_array_equal(graph.data, 1.0)  # unit moves
    src, dst = graph.nonzero()
    # Only neighbouring cells are joined, and no blocked move makes a self-loop.
    np.testing.assert_array_equal(np.abs(nodes[src] - nodes[dst]).sum(axis=1), 1.0)


def test_embodied_isomap_geodesics_are_grid_distances(open_env):
    r = evaluate_isomap(open_env, n_steps=5000, seed=0)
    assert r.method == "isomap" and r.success_rate is None
    np.testing.assert_allclose(r.distances, squareform(pdist(r.poses, "cityblock")))
    assert r.procrustes_error < 0.05
    r3 = evaluate_isomap(open_env, n_steps=5000, seed=0, n_components=3)
    assert r3.method == "isomap-3d" and r3.points.shape == (99, 3)
    assert r3.aligned_points.shape == (99, 3)


def test_barrier_geodesics_walk_around_the_wall():
    env = gym.make("GridWorld-v0", layout="barrier")
    starts = np.array([[3.0, 0.0], [5.0, 0.0], [0.0, 9.0], [9.0, 9.0]])
    r = evaluate_isomap(env, starts, n_steps=5000, seed=0, n_components=1)
    # (3, 0) to (5, 0): around the wall's open end at columns 8-9: 8 + 2 + 8.
    assert r.distances[0, 1] == 18.0


def test_unvisited_starts_are_left_out_and_named():
    env = gym.make("GridWorld-v0", layout="open")
    r = evaluate_isomap(env, n_steps=30, seed=0, n_components=1)
    assert r.n_points < 99
    assert any("never visited" in w for w in r.warnings)
    with pytest.raises(ValueError, match="at least 2 connected starts"):
        evaluate_isomap(env, np.array([[9.0, 9.0], [9.0, 8.0], [8.0, 9.0]]), n_steps=1, seed=0)


def test_sensor_mds_of_index_observations_sees_no_geometry(open_env):
    r = evaluate_sensor_mds(open_env)
    # One-hot observations: every pair of cells is sqrt(2) apart.
    off = ~np.eye(99, dtype=bool)
    np.testing.assert_allclose(r.distances[off], np.sqrt(2))
    assert r.procrustes_error > 0.7 and r.method == "sensor-mds"


def test_sensor_mds_of_image_observations():
    from tests.embedding.helpers import ImageObservation

    env = ImageObservation(gym.make("GridWorld-v0", layout="open"))
    r = evaluate_sensor_mds(env, n_components=3)
    assert r.points.shape == (99, 3)
    np.testing.assert_allclose(r.distances[0, 1], 255 * np.sqrt(2))


def test_random_walk_and_the_registry(open_env):
    r = evaluate_baseline("random-walk", open_env, seed=0, max_steps=20)
    assert r.method == "random-walk:dtw" and r.success_rate < 1
    assert set(BASELINES) == {"isomap", "sensor-mds", "random-walk", "are"}
    with pytest.raises(ValueError, match=r"name must be one of \['are', 'isomap', 'random-walk'"):
        evaluate_baseline("lle", open_env)
    with pytest.raises(ValueError, match="n_steps must be an int >= 1; got 0"):
        exploration_graph(open_env, n_steps=0)


# -- Action Respecting Embedding and residual variance ------------------------------------------
def test_are_unfolds_a_small_open_grid_and_refuses_large_graphs():
    from smembed.embedding.baselines import evaluate_are

    env = gym.make("GridWorld-v0", layout=["....", "....", "...G"])
    starts = env.unwrapped.evaluation_starts()
    report = evaluate_are(env, starts, seed=0, n_steps=2000)
    assert report.method == "are" and report.points.shape == (len(starts), 2)
    assert report.procrustes_error < 0.01  # actions as translations: the grid itself
    with pytest.raises(ValueError, match=r"max_nodes: ARE's SDP over the 12 poses .* is 5"):
        evaluate_are(env, starts, seed=0, n_steps=2000, max_nodes=5)
    with pytest.raises(ValueError, match=r"n_neighbors must be an int >= 1; got 0"):
        evaluate_are(env, starts, seed=0, n_neighbors=0)


def test_residual_variance_finds_the_dimension_of_euclidean_points():
    from scipy.spatial.distance import pdist, squareform

    from smembed.embedding.mds import residual_variance

    rng = np.random.default_rng(0)
    x = rng.normal(size=(40, 3)) * [5.0, 2.0, 1.0]  # 3-D points
    rv = residual_variance(squareform(pdist(x)), (1, 2, 3, 4))
    assert rv[0] > rv[1] > rv[2] and rv[2] == pytest.approx(0.0, abs=1e-12)
    assert rv[3] == pytest.approx(0.0, abs=1e-12)
    with pytest.raises(ValueError, match=r"dimensions must be ints in \[1, n - 1\] = \[1, 39\]"):
        residual_variance(squareform(pdist(x)), (0, 2))
