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
    assert set(BASELINES) == {"isomap", "sensor-mds", "random-walk"}
    with pytest.raises(ValueError, match=r"name must be one of \['isomap', 'random-walk'"):
        evaluate_baseline("are", open_env)
    with pytest.raises(ValueError, match="n_steps must be an int >= 1; got 0"):
        exploration_graph(open_env, n_steps=0)
