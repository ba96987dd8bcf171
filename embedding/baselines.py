"""Baselines the paper compares sensorimotor embedding with, reported like :func:`evaluate`.

- ``"isomap"``: embodied Isomap (Philipona & O'Regan): a graph of the transitions observed under
  random exploration, nodes the distinct poses visited, edge weight the norm of the action's motor
  vector; geodesic distances (``scipy.sparse.csgraph.shortest_path`` on the undirected graph) and
  classical MDS. Use ``n_components=3`` for the paper's 3-D variant (the poses are then
  zero-padded for Procrustes).
- ``"sensor-mds"``: classical MDS of the Euclidean distances between the observations at the
  start poses (``gymnasium.spaces.utils.flatten``, so a ``Discrete`` index becomes one-hot).
- ``"random-walk"``: a uniform random policy through the ordinary :func:`evaluate` path.
- ``"are"``: Action Respecting Embedding (Bowling, Ghodsi & Wilkinson, ICML 2005) on the same
  exploration graph as embodied Isomap: maximum-variance unfolding (maximise ``trace(K)`` over
  centred PSD Gram matrices ``K``) with each pose's ``n_neighbors`` nearest poses (graph
  geodesics) kept no farther apart than that geodesic, and the action-respecting constraints:
  for two neighbouring poses ``i, j`` and an action ``a`` observed from both (``i -> i'``,
  ``j -> j'``), ``|phi(i') - phi(j')| = |phi(i) - phi(j)|``, so each action acts as a
  distance-preserving map. Solved with cvxpy (SCS); an SDP in ``n_nodes**2 / 2`` unknowns, so
  it refuses more than ``max_nodes`` poses with an error instead of running for hours. The
  start poses' rows of ``K`` give the points (classical MDS of the distances ``K`` implies).

Node identity in embodied Isomap is the ground-truth pose: the baseline is granted perfect
recognition of revisited states, which can only help it. It needs poses that repeat (a grid, a
pixel lattice reached from every start); where they do not, it raises ``ValueError``.
Nothing here hand-writes a solver: graphs and shortest paths are scipy's, the SDP is cvxpy's.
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

from smembed._checks import Int, check
from smembed._timing import timed
from smembed.embedding.mds import N_SPECTRUM
from smembed.embedding.pipeline import EmbeddingReport, embed_distances, evaluate
from smembed.embedding.protocol import check_sensorimotor_env, draw_starts, motor_of
from smembed.embedding.rollouts import RandomPolicy

__all__ = [
    "BASELINES",
    "evaluate_are",
    "evaluate_baseline",
    "evaluate_isomap",
    "evaluate_random_walk",
    "evaluate_sensor_mds",
    "exploration_graph",
    "start_observations",
]


def _default_starts(env: Any, starts: Any, n_starts: int | None, seed: int | None) -> Any:
    return draw_starts(env, n_starts, seed) if starts is None else starts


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
    check("n_steps", n_steps, Int(low=1))
    before, after, acts = _random_walk(env, int(n_steps), np.random.default_rng(seed))
    weights = np.linalg.norm(motor_of(base, np.stack(acts), before, after), axis=1)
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


def _random_walk(
    env: Any, n_steps: int, rng: np.random.Generator
) -> tuple[list[npt.NDArray[np.float64]], list[npt.NDArray[np.float64]], list[npt.NDArray[Any]]]:
    """Poses before and after, and actions, of ``n_steps`` random steps of a copy of ``env``."""
    e = copy.deepcopy(env)
    space = copy.deepcopy(env.action_space)
    space.seed(int(rng.integers(2**63 - 1)))
    _, info = e.reset(seed=int(rng.integers(2**63 - 1)))
    pose = np.asarray(info["pose"], dtype=np.float64).reshape(-1)
    before, after, acts = [], [], []
    for _ in range(n_steps):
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
    return before, after, acts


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
    starts = _default_starts(env, starts, n_starts, seed)
    with timed(timings, "exploration"):
        _, graph, start_nodes, poses, warnings = _graph_starts(env, starts, n_steps, seed)
    t0 = time.perf_counter()
    geodesic = scipy.sparse.csgraph.shortest_path(
        graph, method="D", directed=False, indices=start_nodes
    )[:, start_nodes]
    timings["distances"] = time.perf_counter() - t0
    report = _embed_graph(geodesic, poses, "isomap", n_components, n_spectrum, timings, warnings)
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
    """:func:`evaluate` of a :class:`~embedding.RandomPolicy` (``method="random-walk"``).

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


def _graph_starts(
    env: Any, starts: npt.ArrayLike, n_steps: int, seed: int | None
) -> tuple[npt.NDArray[np.float64], Any, npt.NDArray[np.int64], npt.NDArray[np.float64], list[str]]:
    """Exploration graph, its connected start nodes and their poses (as embodied Isomap)."""
    warnings: list[str] = []
    _, poses = start_observations(env, starts)
    nodes, graph = exploration_graph(env, n_steps=n_steps, seed=seed)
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
            f"embodied Isomap and ARE need at least 2 connected starts; got {seen.size} of "
            f"{len(poses)} ({int(np.sum(node_of < 0))} never visited). Increase n_steps; nodes "
            "are exact poses, so on an env whose poses rarely repeat (continuous or sub-pixel "
            "moves) the exploration graph does not join the starts at all."
        )
    return nodes, graph, node_of[seen], poses[seen], warnings


def _transitions(
    env: Any, nodes: npt.NDArray[np.float64], n_steps: int, seed: int | None
) -> dict[Any, dict[int, int]]:
    """Map each action to ``{node: node it moved to}``, from :func:`exploration_graph`'s walk."""
    rng = np.random.default_rng(seed)
    e = copy.deepcopy(env)
    space = copy.deepcopy(env.action_space)
    space.seed(int(rng.integers(2**63 - 1)))
    _, info = e.reset(seed=int(rng.integers(2**63 - 1)))
    lookup = {tuple(p): i for i, p in enumerate(nodes)}
    here = lookup[tuple(np.asarray(info["pose"], dtype=np.float64).reshape(-1))]
    moves: dict[Any, dict[int, int]] = {}
    for _ in range(int(n_steps)):
        a = space.sample()
        _, _, terminated, truncated, info = e.step(a)
        there = lookup[tuple(np.asarray(info["pose"], dtype=np.float64).reshape(-1))]
        if there != here:
            moves.setdefault(np.asarray(a).tobytes(), {})[here] = there
        here = there
        if terminated or truncated:
            _, info = e.reset()
            here = lookup[tuple(np.asarray(info["pose"], dtype=np.float64).reshape(-1))]
    e.close()
    return moves


#: SCS's tolerances for ARE: 1e-3 (SCS's default 1e-5 takes minutes for 90 poses; the points
#: move by far less than a cell) and an iteration cap, so that it stops rather than hangs.
SCS_OPTIONS = {"eps_abs": 1e-3, "eps_rel": 1e-3, "max_iters": 20_000}


def are_gram(
    geodesic: npt.NDArray[np.float64],
    moves: dict[Any, dict[int, int]],
    *,
    n_neighbors: int = 7,
    solver: str = "SCS",
    **solver_options: Any,
) -> npt.NDArray[np.float64]:
    """Solve ARE's semidefinite program (module docstring) for the Gram matrix ``K``.

    Parameters
    ----------
    geodesic : ndarray of shape (n, n)
        Graph distances between all nodes (finite: one connected graph).
    moves : dict
        Per action, ``{node: node reached}`` as observed.
    n_neighbors : int, default=7
        Neighbours per node by geodesic (the first author's Isomap uses 7).
    solver : str, default="SCS"
        A cvxpy solver name with SDP support (``"SCS"``; interior-point solvers such as
        Clarabel fail on the many dependent action equalities).
    **solver_options
        Passed to ``Problem.solve`` (SCS: over :data:`SCS_OPTIONS`).

    Returns
    -------
    ndarray of shape (n, n)
        The centred PSD Gram matrix of maximum trace.
    """
    try:
        import cvxpy as cp
    except ImportError as e:  # pragma: no cover - cvxpy is in the test extra
        raise ImportError(
            "Action Respecting Embedding needs cvxpy: pip install 'sensorimotor-embedding[are]'."
        ) from e
    n = len(geodesic)
    k = cp.Variable((n, n), PSD=True)
    diag = cp.reshape(cp.diag(k), (n, 1), order="C")
    ones = np.ones((1, n))
    squared = cp.vec(diag @ ones + (diag @ ones).T - 2 * k, order="C")  # |phi_i - phi_j|^2

    order = np.argsort(geodesic, axis=1, kind="stable")[:, 1 : n_neighbors + 1]
    pairs = np.array(sorted({(min(i, j), max(i, j)) for i in range(n) for j in order[i]}))
    pi, pj = pairs[:, 0], pairs[:, 1]
    constraints = [cp.sum(k) == 0, squared[pi * n + pj] <= geodesic[pi, pj] ** 2]
    same = _respected_pairs(moves, pi, pj, n)
    if same.size:
        constraints.append(squared[same[:, 0]] == squared[same[:, 1]])
    problem = cp.Problem(cp.Maximize(cp.trace(k)), constraints)
    options = dict(SCS_OPTIONS) if solver == "SCS" else {}
    options.update(solver_options)
    problem.solve(solver=solver, **options)
    if k.value is None or problem.status not in ("optimal", "optimal_inaccurate"):
        raise RuntimeError(f"ARE's semidefinite program did not solve: status {problem.status}.")
    gram = np.asarray(k.value, dtype=np.float64)
    return (gram + gram.T) / 2


def _respected_pairs(
    moves: dict[Any, dict[int, int]], pi: npt.NDArray[np.int64], pj: npt.NDArray[np.int64], n: int
) -> npt.NDArray[np.int64]:
    """Pairs of flat pair indices ``(i' * n + j', i * n + j)`` whose distances must be equal.

    An action that takes neighbours ``i`` and ``j`` to ``i'`` and ``j'`` (distinct) respects
    their distance; rows are distinct and never pair an index with itself.
    """
    before, after = [], []
    for table in moves.values():
        to = np.full(n, -1)
        to[list(table)] = list(table.values())
        both = (to[pi] >= 0) & (to[pj] >= 0) & (to[pi] != to[pj])
        before.append(pi[both] * n + pj[both])
        after.append(to[pi[both]] * n + to[pj[both]])
    if not before:
        return np.zeros((0, 2), dtype=np.int64)
    a0, a1 = np.concatenate(after), np.concatenate(before)
    a0 = np.minimum(a0 // n, a0 % n) * n + np.maximum(a0 // n, a0 % n)  # i < j
    same = np.unique(np.stack([a0, a1], axis=1), axis=0)
    out: npt.NDArray[np.int64] = same[same[:, 0] != same[:, 1]]
    return out


#: More poses than this make ARE's SDP run for more than about a minute with SCS on 2 cores
#: (91 poses: 38 s on a busy 2-core machine).
ARE_MAX_NODES = 120


def evaluate_are(
    env: Any,
    starts: npt.ArrayLike | None = None,
    *,
    n_components: int = 2,
    n_steps: int = 10_000,
    n_neighbors: int = 7,
    max_nodes: int = ARE_MAX_NODES,
    solver: str = "SCS",
    seed: int | None = None,
    n_starts: int | None = None,
    n_spectrum: int = N_SPECTRUM,
) -> EmbeddingReport:
    """Embed the start poses by Action Respecting Embedding (module docstring).

    Parameters
    ----------
    env : gymnasium.Env
    starts : array-like of shape (n, d_pose), optional
        Default ``evaluation_starts(n=n_starts)``.
    n_components : int, default=2
    n_steps : int, default=10000
        Random-exploration budget (:func:`exploration_graph`).
    n_neighbors : int, default=7
    max_nodes : int, default=ARE_MAX_NODES
        Refuse graphs with more poses (the SDP grows with their square).
    solver : str, default="SCS"
    seed : int, optional
    n_starts : int, optional
    n_spectrum : int, default=10

    Returns
    -------
    EmbeddingReport
        ``method="are"`` (or ``"are-3d"``); ``distances`` are those of the Gram matrix.
    """
    if not isinstance(n_neighbors, (int, np.integer)) or n_neighbors < 1:
        raise ValueError(f"n_neighbors must be an int >= 1; got {n_neighbors!r}.")
    t_start = time.perf_counter()
    starts = _default_starts(env, starts, n_starts, seed)
    nodes, graph, start_nodes, poses, warnings = _graph_starts(env, starts, n_steps, seed)
    keep = _component_of(graph, start_nodes[0], max_nodes)
    t0 = time.perf_counter()
    index = {int(v): i for i, v in enumerate(keep)}
    geodesic, moves = _sdp_inputs(env, (nodes, graph), index, n_steps, seed)
    gram = are_gram(geodesic, moves, n_neighbors=int(n_neighbors), solver=solver)
    rows = np.array([index[int(v)] for v in start_nodes])
    d = _gram_distances(gram[np.ix_(rows, rows)])
    timings = {"distances": time.perf_counter() - t0}
    report = _embed_graph(d, poses, "are", n_components, n_spectrum, timings, warnings)
    timings["total"] = time.perf_counter() - t_start
    return report


def _embed_graph(
    d: npt.NDArray[np.float64],
    poses: npt.NDArray[np.float64],
    name: str,
    n_components: int,
    n_spectrum: int,
    timings: dict[str, float],
    warnings: list[str],
) -> EmbeddingReport:
    """Classical MDS of a graph baseline's distances (Isomap, ARE): ``name``, or ``name-<k>d``."""
    return embed_distances(
        d,
        poses,
        method=name if n_components == 2 else f"{name}-{n_components}d",
        n_components=n_components,
        n_spectrum=n_spectrum,
        timings=timings,
        warnings=warnings,
    )


def _component_of(
    graph: scipy.sparse.csr_matrix, node: int, max_nodes: int
) -> npt.NDArray[np.int64]:
    """Nodes of ``node``'s connected component; ``ValueError`` if more than ``max_nodes``."""
    _, labels = scipy.sparse.csgraph.connected_components(graph, directed=False)
    keep: npt.NDArray[np.int64] = np.flatnonzero(labels == labels[node])
    if keep.size > max_nodes:
        raise ValueError(
            f"max_nodes: ARE's SDP over the {keep.size} poses the exploration reached would run "
            f"for more than about a minute; max_nodes is {max_nodes}. Use a smaller world or "
            "fewer exploration steps (n_steps), or raise max_nodes."
        )
    return keep


def _sdp_inputs(
    env: Any,
    explored: tuple[npt.NDArray[np.float64], scipy.sparse.csr_matrix],
    index: dict[int, int],
    n_steps: int,
    seed: int | None,
) -> tuple[npt.NDArray[np.float64], dict[Any, dict[int, int]]]:
    """Geodesic distances and observed moves among the nodes of ``index`` (node -> row)."""
    nodes, graph = explored
    keep = np.fromiter(index, dtype=np.int64, count=len(index))
    geodesic = scipy.sparse.csgraph.shortest_path(graph, method="D", directed=False, indices=keep)
    moves = {
        a: {index[i]: index[j] for i, j in table.items() if i in index and j in index}
        for a, table in _transitions(env, nodes, n_steps, seed).items()
    }
    return geodesic[:, keep], moves


def _gram_distances(g: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    """Euclidean distances of the points whose Gram matrix is ``g`` (clipped at 0)."""
    diag = np.diag(g)
    d = np.sqrt(np.maximum(diag[:, None] + diag[None, :] - 2 * g, 0.0))
    np.fill_diagonal(d, 0.0)
    return d


#: Baseline name -> function ``(env, starts=None, **kwargs) -> EmbeddingReport``.
BASELINES: dict[str, Callable[..., EmbeddingReport]] = {
    "isomap": evaluate_isomap,
    "sensor-mds": evaluate_sensor_mds,
    "random-walk": evaluate_random_walk,
    "are": evaluate_are,
}


def evaluate_baseline(
    name: str, env: Any, starts: npt.ArrayLike | None = None, **kwargs: Any
) -> EmbeddingReport:
    """Run the baseline ``name`` (a key of :data:`BASELINES`) on ``env``.

    Parameters
    ----------
    name : {"isomap", "sensor-mds", "random-walk", "are"}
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
