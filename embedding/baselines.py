"""Baselines the paper compares sensorimotor embedding with, reported like :func:`evaluate`.

- ``"isomap"``: embodied Isomap (Philipona & O'Regan): a graph of the transitions observed under
  random exploration, nodes the distinct poses visited, edge weight the norm of the action's motor
  vector; geodesic distances (``scipy.sparse.csgraph.shortest_path`` on the undirected graph) and
  classical MDS. Use ``n_components=3`` for the paper's 3-D variant (the poses are then
  zero-padded for Procrustes).
- ``"sensor-mds"``: classical MDS of the Euclidean distances between the observations at the
  start poses (``gymnasium.spaces.utils.flatten``, so a ``Discrete`` index becomes one-hot).
- ``"random-walk"``: a uniform random policy through the ordinary :func:`evaluate` path.

Node identity in embodied Isomap is the ground-truth pose: the baseline is granted perfect
recognition of revisited states, which can only help it. It needs poses that repeat (a grid, a
pixel lattice reached from every start); where they do not, it raises ``ValueError``.
"""

from __future__ import annotations

import copy
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import numpy.typing as npt
import scipy.sparse
import scipy.sparse.csgraph
from gymnasium.spaces.utils import flatten
from scipy.spatial.distance import pdist, squareform

from smembed._timing import timed
from smembed.embedding.mds import N_SPECTRUM
from smembed.embedding.pipeline import EmbeddingReport, embed_distances, evaluate
from smembed.embedding.protocol import check_sensorimotor_env
from smembed.embedding.rollouts import RandomPolicy

__all__ = [
    "BASELINES",
    "evaluate_baseline",
    "evaluate_isomap",
    "evaluate_random_walk",
    "evaluate_sensor_mds",
    "exploration_graph",
    "start_observations",
]


def _default_starts(env: Any, starts: Any, n_starts: int | None, seed: int | None) -> Any:
    if starts is not None:
        return starts
    base = check_sensorimotor_env(env)
    rng = np.random.default_rng(seed) if seed is not None else None
    return base.evaluation_starts(n=n_starts, rng=rng)


def start_observations(
    env: Any, starts: npt.ArrayLike
) -> tuple[list[Any], npt.NDArray[np.float64]]:
    """Observation and reported pose at each start (one copy of ``env``, reset at each pose).

    Parameters
    ----------
    env : gymnasium.Env
    starts : array-like of shape (n, d_pose)

    Returns
    -------
    observations : list of n observations
    poses : ndarray of shape (n, d_pose)
        ``info["pose"]`` of each reset.
    """
    check_sensorimotor_env(env)
    s = np.asarray(starts, dtype=np.float64)
    if s.ndim != 2 or s.shape[0] == 0:
        raise ValueError(f"starts must be a non-empty array of shape (n, d_pose); got {s.shape}.")
    e = copy.deepcopy(env)
    obs, poses = [], []
    for pose in s:
        o, info = e.reset(options={"start": pose})
        if "pose" not in info:
            raise ValueError("env must put the ground-truth pose in info['pose'] after reset.")
        obs.append(o)
        poses.append(np.asarray(info["pose"], dtype=np.float64).reshape(-1))
    e.close()
    return obs, np.array(poses)


def exploration_graph(
    env: Any, *, n_steps: int = 10_000, seed: int | None = None
) -> tuple[npt.NDArray[np.float64], scipy.sparse.csr_matrix]:
    """Transitions seen under random exploration, as a weighted graph over the poses visited.

    One copy of ``env`` takes ``n_steps`` uniformly random actions, resetting (to the env's own
    random start) whenever an episode ends. A step from pose ``p`` to a different pose ``q``
    with action ``a`` adds the edge ``p - q`` of weight ``||motor_vectors(a)||``; repeated edges
    keep their smallest weight, moves that leave the pose unchanged (blocked moves) add nothing.

    Parameters
    ----------
    env : gymnasium.Env
        Offers the sensorimotor protocol.
    n_steps : int, default=10000
        Exploration budget.
    seed : int, optional
        Seeds the resets and the actions.

    Returns
    -------
    nodes : ndarray of shape (n_nodes, d_pose)
        The distinct poses visited (sorted lexicographically).
    graph : scipy.sparse.csr_matrix of shape (n_nodes, n_nodes)
        Edge weights (as directed entries ``graph[p, q]``; treat as undirected).
    """
    base = check_sensorimotor_env(env)
    if not isinstance(n_steps, (int, np.integer)) or isinstance(n_steps, bool) or n_steps < 1:
        raise ValueError(f"n_steps must be an int >= 1; got {n_steps!r}.")
    rng = np.random.default_rng(seed)
    e = copy.deepcopy(env)
    space = copy.deepcopy(env.action_space)
    space.seed(int(rng.integers(2**63 - 1)))
    _, info = e.reset(seed=int(rng.integers(2**63 - 1)))
    pose = np.asarray(info["pose"], dtype=np.float64).reshape(-1)
    before, after, acts = [], [], []
    for _ in range(int(n_steps)):
        a = space.sample()
        _, _, terminated, truncated, info = e.step(a)
        nxt = np.asarray(info["pose"], dtype=np.float64).reshape(-1)
        before.append(pose)
        after.append(nxt)
        acts.append(np.asarray(a))
        pose = nxt
        if terminated or truncated:
            _, info = e.reset()
            pose = np.asarray(info["pose"], dtype=np.float64).reshape(-1)
    e.close()
    weights = np.linalg.norm(
        np.asarray(base.motor_vectors(np.stack(acts)), dtype=np.float64).reshape(len(acts), -1),
        axis=1,
    )
    nodes, inverse = np.unique(np.vstack([before, after]), axis=0, return_inverse=True)
    inverse = inverse.reshape(-1)
    src, dst = inverse[: len(before)], inverse[len(before) :]
    keep = src != dst
    src, dst, weights = src[keep], dst[keep], weights[keep]
    m = nodes.shape[0]
    order = np.lexsort((weights, dst, src))  # per (src, dst): smallest weight first
    key = src[order] * m + dst[order]
    first = np.ones(key.size, dtype=bool)
    first[1:] = key[1:] != key[:-1]
    idx = order[first]
    graph = scipy.sparse.csr_matrix((weights[idx], (src[idx], dst[idx])), shape=(m, m))
    return nodes, graph


def evaluate_isomap(
    env: Any,
    starts: npt.ArrayLike | None = None,
    *,
    n_components: int = 2,
    n_steps: int = 10_000,
    seed: int | None = None,
    n_starts: int | None = None,
    n_spectrum: int = N_SPECTRUM,
) -> EmbeddingReport:
    """Embodied Isomap of the start poses (module docstring).

    Starts that exploration never visited, or that lie outside the largest connected group of
    starts, are left out of the embedding and named in the warnings.

    Parameters
    ----------
    env : gymnasium.Env
    starts : array-like of shape (n, d_pose), optional
        Default ``evaluation_starts(n=n_starts)``.
    n_components : int, default=2
        2 or 3 in the paper.
    n_steps : int, default=10000
        Random-exploration budget (:func:`exploration_graph`).
    seed : int, optional
    n_starts : int, optional
    n_spectrum : int, default=10

    Returns
    -------
    EmbeddingReport
        ``method="isomap"`` (or ``"isomap-3d"``); ``points`` and ``poses`` cover the kept starts.
    """
    t_start = time.perf_counter()
    timings: dict[str, float] = {}
    warnings: list[str] = []
    starts = _default_starts(env, starts, n_starts, seed)
    _, poses = start_observations(env, starts)
    with timed(timings, "exploration"):
        nodes, graph = exploration_graph(env, n_steps=n_steps, seed=seed)
    t0 = time.perf_counter()  # distances: from here to the geodesics (the checks in between)
    lookup = {tuple(p): i for i, p in enumerate(nodes)}
    node_of = np.array([lookup.get(tuple(p), -1) for p in poses])
    if np.any(node_of < 0):
        warnings.append(
            f"{int(np.sum(node_of < 0))} of {len(poses)} starts were never visited by the "
            f"exploration ({n_steps} steps) and are left out."
        )
    seen = np.flatnonzero(node_of >= 0)
    _, labels = scipy.sparse.csgraph.connected_components(graph, directed=False)
    if seen.size:
        groups, counts = np.unique(labels[node_of[seen]], return_counts=True)
        largest = groups[np.argmax(counts)]
        in_group = labels[node_of[seen]] == largest
        if not in_group.all():
            warnings.append(
                f"{int(np.sum(~in_group))} visited starts are not connected to the largest group "
                "of starts in the exploration graph and are left out."
            )
        seen = seen[in_group]
    if seen.size < 2:
        raise ValueError(
            f"embodied Isomap needs at least 2 connected starts; got {seen.size} of "
            f"{len(poses)} ({int(np.sum(node_of < 0))} never visited). Increase n_steps; nodes "
            "are exact poses, so on an env whose poses rarely repeat (continuous or sub-pixel "
            "moves) the exploration graph does not join the starts at all."
        )
    geodesic = scipy.sparse.csgraph.shortest_path(
        graph, method="D", directed=False, indices=node_of[seen]
    )[:, node_of[seen]]
    timings["distances"] = time.perf_counter() - t0
    report = embed_distances(
        geodesic,
        poses[seen],
        method="isomap" if n_components == 2 else f"isomap-{n_components}d",
        n_components=n_components,
        n_spectrum=n_spectrum,
        timings=timings,
        warnings=warnings,
    )
    timings["total"] = time.perf_counter() - t_start
    return report


def evaluate_sensor_mds(
    env: Any,
    starts: npt.ArrayLike | None = None,
    *,
    n_components: int = 2,
    seed: int | None = None,
    n_starts: int | None = None,
    n_spectrum: int = N_SPECTRUM,
) -> EmbeddingReport:
    """Classical MDS of the Euclidean distances between the observations at the starts.

    Parameters
    ----------
    env : gymnasium.Env
        Observations are flattened with ``gymnasium.spaces.utils.flatten(env.observation_space,
        obs)`` (``Box``: raveled; ``Discrete``: one-hot).
    starts, n_components, seed, n_starts, n_spectrum
        As in :func:`evaluate`.

    Returns
    -------
    EmbeddingReport
        ``method="sensor-mds"``.
    """
    t_start = time.perf_counter()
    timings: dict[str, float] = {}
    starts = _default_starts(env, starts, n_starts, seed)
    with timed(timings, "observations"):
        obs, poses = start_observations(env, starts)
    with timed(timings, "distances"):
        x = np.stack([np.asarray(flatten(env.observation_space, o), np.float64) for o in obs])
        d = squareform(pdist(x))
    report = embed_distances(
        d,
        poses,
        method="sensor-mds",
        n_components=n_components,
        n_spectrum=n_spectrum,
        timings=timings,
    )
    timings["total"] = time.perf_counter() - t_start
    return report


def evaluate_random_walk(
    env: Any, starts: npt.ArrayLike | None = None, *, seed: int | None = None, **kwargs: Any
) -> EmbeddingReport:
    """:func:`evaluate` of a :class:`~embedding.rollouts.RandomPolicy` (``method="random-walk"``).

    Parameters
    ----------
    env : gymnasium.Env
    starts : array-like of shape (n, d_pose), optional
    seed : int, optional
        Seeds the policy and the rollouts.
    **kwargs
        Passed to :func:`evaluate` (``distance``, ``n_components``, ``n_samples``, ...).

    Returns
    -------
    EmbeddingReport
    """
    policy = RandomPolicy(env.action_space, seed=seed)
    report = evaluate(policy, env, starts, seed=seed, deterministic=False, **kwargs)
    report.method = f"random-walk:{report.method.split(':', 1)[1]}"
    return report


#: Baseline name -> function ``(env, starts=None, **kwargs) -> EmbeddingReport``.
BASELINES: dict[str, Callable[..., EmbeddingReport]] = {
    "isomap": evaluate_isomap,
    "sensor-mds": evaluate_sensor_mds,
    "random-walk": evaluate_random_walk,
}


def evaluate_baseline(
    name: str, env: Any, starts: npt.ArrayLike | None = None, **kwargs: Any
) -> EmbeddingReport:
    """Run the baseline ``name`` (a key of :data:`BASELINES`) on ``env``.

    Parameters
    ----------
    name : {"isomap", "sensor-mds", "random-walk"}
    env : gymnasium.Env
    starts : array-like of shape (n, d_pose), optional
    **kwargs
        Passed to the baseline's function.

    Returns
    -------
    EmbeddingReport
    """
    if name not in BASELINES:
        raise ValueError(f"name must be one of {sorted(BASELINES)}; got {name!r}.")
    return BASELINES[name](env, starts, **kwargs)
