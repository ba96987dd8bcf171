"""Scripted policies for RovingEye, with SB3's ``predict``.

Every policy takes a batch of observations and returns ``(actions, None)``, so that one batched
rollout code path evaluates them, SB3 models and LSPI alike. The paper's RovingEye policies
(Stober, Miikkulainen & Kuipers, ICDL 2011, section V.B) in order of increasing score:

- a random walk: :class:`embedding.RandomPolicy` (it is the embedding's random-walk baseline, and
  ``embedding`` may not import ``agents``).
- :class:`GradientPolicy`: the perceptual gradient policy that defines the goals; computed from the
  eye's pixels alone.
- :class:`EpsilonGradientPolicy`: the gradient policy with random actions at rate ``epsilon``; the
  paper keeps the best of several sampled trajectories per start (the rollout layer's job).
- :class:`HandCodedOraclePolicy`: near-optimal, reads the ground-truth pose (an oracle).
- :class:`BallisticPolicy`: one jump to the goal, learned by stochastic estimation from rewards
  only, generalised to new starts by nearest neighbours on the eye's pixels.

And for GridWorld, :class:`ShortestPathOraclePolicy`: a shortest path from every cell (an oracle,
the geometry suite's ceiling); for gymnasium-robotics' PointMaze, :class:`WaypointOraclePolicy`:
a shortest path through the maze's cells, PD-steered between cell centres (an oracle too; with a
seed, one of its tie-broken draws).
"""

from __future__ import annotations

import copy
import math
from typing import Any

import numpy as np
import numpy.typing as npt

from smembed._checks import Int, Real, check
from smembed.envs.grid_world import GridWorldEnv
from smembed.envs.roving_eye import RovingEyeEnv
from smembed.envs.saliency import DIRECTIONS, N_DIRECTIONS

State = tuple[npt.NDArray[Any], ...] | None


def _as_batch(observation: Any, shape: tuple[int, ...] | None) -> tuple[npt.NDArray[Any], bool]:
    """Observations as a batch, and whether a single (unbatched) observation was given."""
    obs = np.asarray(observation)
    if shape is not None and obs.shape == tuple(shape):
        return obs[None], True
    return obs, False


def _pose_batch(observation: Any, who: str, axes: str) -> tuple[npt.NDArray[np.float64], bool]:
    """Poses of an oracle's observation as a float batch (n, 2), and whether one was given."""
    poses, single = _as_batch(observation, (2,))
    if poses.ndim != 2 or poses.shape[1] != 2:
        raise ValueError(
            f"{who} observes {axes} poses: wrap the env with envs.PoseObservation; got "
            f"observations of shape {np.shape(observation)}."
        )
    return poses.astype(np.float64), single


def _roving_eye(env: Any, who: str) -> RovingEyeEnv:
    base = getattr(env, "unwrapped", env)
    if not isinstance(base, RovingEyeEnv):
        raise TypeError(f"{who} needs a RovingEye environment; got {type(base).__name__}.")
    return base


class GradientPolicy:
    """The perceptual gradient policy: move towards the strongest directional filter response.

    Computed from the eye's pixels alone: the 16 derivative-of-Gaussian filters of the env's scene
    fit inside the eye, so their responses at the eye's centre (the pose) need nothing else
    (:meth:`envs.RovingEyeEnv.gradient_directions`). It is the policy whose ascent defines the
    goals and regions of attraction.

    Parameters
    ----------
    env : gymnasium.Env
        A RovingEye environment (possibly wrapped); only its filters and action geometry are used.
        ``discrete16``: the action is the direction index. ``continuous``: a move of
        ``step_size`` pixels in that direction, ``DIRECTIONS[k] * step_size / max_displacement``
        (clipped to [-1, 1]).
    """

    def __init__(self, env: Any) -> None:
        base = _roving_eye(env, type(self).__name__)
        self.scene = base.scene
        self.action_type = base.action_type
        self.observation_shape = base.observation_space.shape
        scale = base.step_size / base.max_displacement
        self._unit_moves = np.clip(DIRECTIONS * scale, -1.0, 1.0).astype(np.float32)

    def _actions(self, directions: npt.NDArray[np.int64]) -> npt.NDArray[Any]:
        if self.action_type == "discrete16":
            return directions
        return self._unit_moves[directions]

    def predict(
        self,
        observation: Any,
        state: State = None,
        episode_start: npt.NDArray[np.bool_] | None = None,
        deterministic: bool = False,
    ) -> tuple[npt.NDArray[Any], State]:
        """Gradient actions for a batch of eyes.

        Parameters
        ----------
        observation : ndarray of uint8, shape (n, eye_size, eye_size, 1)
            Or one eye of shape (eye_size, eye_size, 1).
        state, episode_start, deterministic : ignored (the policy is deterministic)

        Returns
        -------
        actions : ndarray of shape (n,) (``discrete16``) or (n, 2) (``continuous``)
        state : None
        """
        obs, single = _as_batch(observation, self.observation_shape)
        actions = self._actions(self.scene.gradient_directions(obs))
        return (actions[0] if single else actions), None


class EpsilonGradientPolicy(GradientPolicy):
    """The gradient policy, but a uniformly random action with probability ``epsilon``.

    The paper (section V.B) follows the gradient "but chose random actions with a probability of
    ?5 %" (a digit was lost; 0.15 is used here) and keeps the highest-scoring of several sampled
    trajectories per start: that selection is done by the rollout layer (``n_samples`` with the
    best aggregate), not by the policy.

    Parameters
    ----------
    env : gymnasium.Env
        A RovingEye environment (see :class:`GradientPolicy`).
    epsilon : float
        Probability of a random action, in [0, 1]. Default 0.15: with the default env a gradient
        path has about 10 moves, so most sampled trajectories differ from the gradient one and the
        best of ten can find a shorter path; at 0.05 most samples repeat the gradient path.
    seed : int, optional
        Seed of the policy's own generator.
    """

    def __init__(self, env: Any, epsilon: float = 0.15, seed: int | None = None) -> None:
        super().__init__(env)
        self.epsilon = float(check("epsilon", epsilon, Real(0, 1)))
        self._rng = np.random.default_rng(seed)

    def predict(
        self,
        observation: Any,
        state: State = None,
        episode_start: npt.NDArray[np.bool_] | None = None,
        deterministic: bool = False,
    ) -> tuple[npt.NDArray[Any], State]:
        """Epsilon-gradient actions; ``deterministic=True`` gives the plain gradient actions.

        Parameters
        ----------
        observation : ndarray of uint8, shape (n, eye_size, eye_size, 1)
        state, episode_start : ignored
        deterministic : bool
            As in SB3, the policy's mode: no random actions.

        Returns
        -------
        actions : ndarray of shape (n,) or (n, 2)
        state : None
        """
        obs, single = _as_batch(observation, self.observation_shape)
        directions = self.scene.gradient_directions(obs)
        actions = self._actions(directions)
        if not deterministic:
            explore = self._rng.random(len(obs)) < self.epsilon
            k = int(explore.sum())
            if self.action_type == "discrete16":
                actions[explore] = self._rng.integers(N_DIRECTIONS, size=k)
            else:
                actions[explore] = self._rng.uniform(-1.0, 1.0, size=(k, 2))
        return (actions[0] if single else actions), None


class HandCodedOraclePolicy:
    """Near-optimal hand-coded policy. An ORACLE: it reads the ground-truth pose and the goal.

    ``discrete16``: the move that brings the eye closest to the goal (greedy one-step lookahead,
    with the pose domain's clipping), which reaches ``goal_radius`` in about
    ``(d - goal_radius) / step_size`` moves. ``continuous``: straight towards the goal, as far as
    ``max_displacement`` allows (a ballistic environment lands on the goal in one jump).

    It observes poses, not eyes: wrap the env with :class:`envs.PoseObservation`, whose
    observation is ``info["pose"]``, so that it is evaluated through the same batched
    ``predict`` as every other policy. Its embeddings show what the geometry of an optimal
    policy gives, not what an agent can learn from perception.

    With ``jitter > 0`` the policy aims at a point drawn once (from ``seed``) uniformly in the
    disc of radius ``jitter * goal_radius`` around the goal instead of at the goal itself: every
    draw still ends inside the goal region from every start the plain oracle finishes from
    (greedy moves of ``step_size`` come within ``step_size / 2`` of their target, and the goal
    radius defaults to the step size), but draws approach it differently wherever two of the 16
    moves are nearly equally good. Its tie-breaks are those of a continuous world: the geometry
    suite's optimal-policy band on RovingEye is made of such draws (exact ties between moves
    almost never occur there, so random tie-breaks alone would give one policy).

    Parameters
    ----------
    env : gymnasium.Env
        A RovingEye environment (wrapped or not); its goal, moves and pose domain are read.
    jitter : float
        Radius of the aim point's disc as a share of ``goal_radius``, in [0, 1) (default 0:
        aim at the goal).
    seed : int or numpy.random.Generator, optional
        Where the aim point is drawn from (only used when ``jitter > 0``).
    """

    def __init__(
        self, env: Any, jitter: float = 0.0, seed: int | np.random.Generator | None = None
    ) -> None:
        base = _roving_eye(env, type(self).__name__)
        self.jitter = float(check("jitter", jitter, Real(0, 1, high_open=True)))
        self.action_type = base.action_type
        self.goal = base.goal.copy()
        if self.jitter > 0:
            rng = np.random.default_rng(seed)
            radius = self.jitter * base.goal_radius * math.sqrt(rng.random())
            angle = rng.uniform(0.0, 2.0 * math.pi)
            self.goal = self.goal + radius * np.array([math.cos(angle), math.sin(angle)])
        self.moves = base.motor_table
        self.max_displacement = base.max_displacement
        self.low, self.high = base.scene.pose_low, base.scene.pose_high

    def predict(
        self,
        observation: Any,
        state: State = None,
        episode_start: npt.NDArray[np.bool_] | None = None,
        deterministic: bool = False,
    ) -> tuple[npt.NDArray[Any], State]:
        """Oracle actions for a batch of poses.

        Parameters
        ----------
        observation : array-like of shape (n, 2) or (2,)
            Ground-truth ``(x, y)`` poses (the observation of :class:`envs.PoseObservation`).
        state, episode_start, deterministic : ignored (the policy is deterministic)

        Returns
        -------
        actions : ndarray of shape (n,) or (n, 2)
        state : None
        """
        poses, single = _pose_batch(observation, "HandCodedOraclePolicy", "(x, y)")
        if self.action_type == "discrete16":
            after = np.clip(poses[:, None, :] + self.moves[None], self.low, self.high)
            dist = np.hypot(*(after - self.goal).transpose(2, 0, 1))
            actions: npt.NDArray[Any] = np.argmin(dist, axis=1)
        else:
            actions = np.clip((self.goal - poses) / self.max_displacement, -1, 1)
            actions = actions.astype(np.float32)
        return (actions[0] if single else actions), None


class ShortestPathOraclePolicy:
    """A shortest path to the goal from every GridWorld cell. An ORACLE: it reads the true pose.

    From each cell it takes an action whose target cell is one step closer to the goal by
    breadth-first search (``env.distance_to_goal``), so every start reaches the goal in
    ``shortest_path_lengths`` steps (SPL 1). Where several moves are equally short it takes the
    first (in :class:`envs.Action` order) or, with a ``seed``, one drawn at random once per cell:
    each seed is another deterministic optimal policy, differing only in its tie-breaks (the
    geometry suite's optimal-policy band). Like :class:`HandCodedOraclePolicy` it observes
    ``(row, col)`` poses: wrap the env with :class:`envs.PoseObservation`.

    Parameters
    ----------
    env : gymnasium.Env
        A GridWorld environment (wrapped or not); its transition and distance tables are read.
    seed : int or numpy.random.Generator, optional
        None: the first shortest move (the v0 suite's oracle); otherwise random tie-breaks.
    """

    def __init__(self, env: Any, seed: int | np.random.Generator | None = None) -> None:
        base = getattr(env, "unwrapped", env)
        if not isinstance(base, GridWorldEnv):
            raise TypeError(
                f"{type(self).__name__} needs a GridWorld environment; got {type(base).__name__}."
            )
        self.env = base
        after = base.distance_to_goal[base.next_state]  # (n_states, n_actions)
        if seed is None:
            self.actions: npt.NDArray[np.int64] = np.argmin(after, axis=1)
        else:
            # a random score per (cell, move); the best-scoring of the shortest moves wins
            best = after == after.min(axis=1, keepdims=True)
            score = np.where(best, np.random.default_rng(seed).random(after.shape), -1.0)
            self.actions = np.argmax(score, axis=1)

    def predict(
        self,
        observation: Any,
        state: State = None,
        episode_start: npt.NDArray[np.bool_] | None = None,
        deterministic: bool = False,
    ) -> tuple[npt.NDArray[Any], State]:
        """Shortest-path actions for a batch of ``(row, col)`` poses.

        Parameters
        ----------
        observation : array-like of shape (n, 2) or (2,)
            Ground-truth poses (the observation of :class:`envs.PoseObservation`).
        state, episode_start, deterministic : ignored (the policy is deterministic)

        Returns
        -------
        actions : ndarray of int, shape (n,) (or a scalar for one pose)
        state : None
        """
        poses, single = _pose_batch(observation, "ShortestPathOraclePolicy", "(row, col)")
        states = [self.env.state_of(p) for p in poses]
        actions = self.actions[states]
        return (actions[0] if single else actions), None


class BallisticPolicy:
    """One jump to the goal, learned by stochastic estimation from rewards only.

    The paper's learned ballistic policy (after Stober, Fishgold & Kuipers 2009). :meth:`fit`
    runs, for each training start, a cross-entropy search over jumps: sample ``n_samples`` jumps
    from a Gaussian (mean 0, standard deviation ``init_std`` in action units), score each by the
    reward of a one-jump episode from that start (``reset(options={"start": s})`` then ``step``;
    nothing else is read: no pose, no goal, no ``info``), refit the Gaussian to the best
    ``elite_fraction`` and repeat ``n_iterations`` times; the best jump found is kept. To act from
    a new eye, :meth:`predict` interpolates the learned jumps of the training eyes nearest in pixel
    space (``sklearn.neighbors.KNeighborsRegressor``, distance-weighted, so a training eye gets its
    own jump back).

    Parameters
    ----------
    env : gymnasium.Env
        A ballistic RovingEye environment (``RovingEyeBallistic-v0``, or ``action_type=
        "continuous", ballistic=True``). It is copied; the copy is what :meth:`fit` steps.
    n_samples : int
        Jumps sampled per start and iteration (64). Jumps past the border all land on it, so the
        reward is flat there; with 32 samples the search sometimes settles on such a plateau.
    n_iterations : int
        Cross-entropy iterations (8): the spread shrinks about threefold per iteration, from half
        the action range to jumps that land within a pixel of the goal (6 iterations leave the
        odd start a few pixels off).
    elite_fraction : float
        Fraction of the samples the Gaussian is refitted to (0.2).
    init_std : float
        Initial standard deviation per action coordinate (0.5 of the [-1, 1] range).
    n_neighbors : int
        Neighbours for new eyes (5).
    seed : int, optional
        Seed of the policy's own generator.

    Attributes
    ----------
    starts_ : ndarray of shape (n, 2)
        Training starts.
    jumps_ : ndarray of float32, shape (n, 2)
        Best jump found for each (an action in [-1, 1]^2).
    rewards_ : ndarray of shape (n,)
        Its reward.
    n_episodes_ : int
        One-jump episodes run by :meth:`fit`.
    """

    def __init__(
        self,
        env: Any,
        n_samples: int = 64,
        n_iterations: int = 8,
        elite_fraction: float = 0.2,
        init_std: float = 0.5,
        n_neighbors: int = 5,
        seed: int | None = None,
    ) -> None:
        base = _roving_eye(env, type(self).__name__)
        if not base.ballistic:
            raise ValueError(
                "BallisticPolicy needs a ballistic environment (one jump per episode): "
                "gym.make('RovingEyeBallistic-v0') or action_type='continuous', ballistic=True; "
                f"got action_type={base.action_type!r}, ballistic=False."
            )
        for name, v, lo in (
            ("n_samples", n_samples, 2),
            ("n_iterations", n_iterations, 1),
            ("n_neighbors", n_neighbors, 1),
        ):
            check(name, v, Int(low=lo))
        check("elite_fraction", elite_fraction, Real(0, 1, low_open=True))
        check("init_std", init_std, Real(0, low_open=True))
        self.env = copy.deepcopy(env)
        self.observation_shape = base.observation_space.shape
        self.n_samples = int(n_samples)
        self.n_iterations = int(n_iterations)
        self.elite_fraction = float(elite_fraction)
        self.init_std = float(init_std)
        self.n_neighbors = int(n_neighbors)
        self._rng = np.random.default_rng(seed)
        self._knn: Any = None

    def _episode_reward(self, start: npt.NDArray[np.float64], jump: npt.NDArray[Any]) -> float:
        self.env.reset(options={"start": start})
        _, reward, _, _, _ = self.env.step(jump)
        return float(reward)

    def fit(self, starts: npt.ArrayLike) -> BallisticPolicy:
        """Learn a jump for every training start, then the eye-to-jump regression.

        Parameters
        ----------
        starts : array-like of shape (n, 2)
            Training start poses (``(x, y)``), used only to reset the environment.

        Returns
        -------
        self
        """
        from sklearn.neighbors import KNeighborsRegressor

        s = np.asarray(starts, dtype=np.float64)
        if s.ndim != 2 or s.shape[1] != 2 or len(s) == 0:
            raise ValueError(f"starts must have shape (n, 2) with n >= 1; got {s.shape}.")
        n_elite = max(1, math.ceil(self.elite_fraction * self.n_samples))
        eyes, jumps, rewards = [], [], []
        for start in s:
            eye, _ = self.env.reset(options={"start": start})
            eyes.append(np.asarray(eye, dtype=np.float32).reshape(-1))
            mean, std = np.zeros(2), np.full(2, self.init_std)
            best_jump, best_reward = np.zeros(2, dtype=np.float32), -np.inf
            for _ in range(self.n_iterations):
                cand = np.clip(self._rng.normal(mean, std, (self.n_samples, 2)), -1, 1)
                cand = cand.astype(np.float32)
                r = np.array([self._episode_reward(start, a) for a in cand])
                elite = cand[np.argsort(-r, kind="stable")[:n_elite]]
                if r.max() > best_reward:
                    best_reward, best_jump = float(r.max()), cand[int(np.argmax(r))]
                mean, std = elite.mean(axis=0), elite.std(axis=0) + 1e-4
            jumps.append(best_jump)
            rewards.append(best_reward)
        self.starts_ = s.copy()
        self.jumps_ = np.array(jumps, dtype=np.float32)
        self.rewards_ = np.array(rewards)
        self.n_episodes_ = len(s) * self.n_iterations * self.n_samples
        k = min(self.n_neighbors, len(s))
        self._knn = KNeighborsRegressor(n_neighbors=k, weights="distance").fit(
            np.stack(eyes), self.jumps_
        )
        return self

    def predict(
        self,
        observation: Any,
        state: State = None,
        episode_start: npt.NDArray[np.bool_] | None = None,
        deterministic: bool = False,
    ) -> tuple[npt.NDArray[Any], State]:
        """Jumps for a batch of eyes, interpolated from the nearest training eyes.

        Parameters
        ----------
        observation : ndarray of uint8, shape (n, eye_size, eye_size, 1)
        state, episode_start, deterministic : ignored (the policy is deterministic)

        Returns
        -------
        actions : ndarray of float32, shape (n, 2)
        state : None
        """
        if self._knn is None:
            from sklearn.exceptions import NotFittedError

            raise NotFittedError("This BallisticPolicy is not fitted yet; call fit(starts) first.")
        obs, single = _as_batch(observation, self.observation_shape)
        x = obs.reshape(len(obs), -1).astype(np.float32)
        actions = np.clip(self._knn.predict(x), -1, 1).astype(np.float32)
        return (actions[0] if single else actions), None


#: The four moves between maze cells, ``(d_row, d_col)``: right, down, left, up.
_STEPS = ((0, 1), (1, 0), (0, -1), (-1, 0))


def _maze_env_of(env: Any) -> Any:
    """gymnasium-robotics' maze env (it holds ``maze`` and ``point_env``) of a wrapped env."""
    e, seen = env, 0
    while e is not None and seen < 64:
        maze = vars(e).get("maze") if hasattr(e, "__dict__") else None
        if maze is not None and hasattr(maze, "maze_map"):
            return e
        nxt = getattr(e, "env", None)
        if nxt is None:
            u = getattr(e, "unwrapped", None)
            nxt = u if u is not e else None
        e, seen = nxt, seen + 1
    raise TypeError(
        "WaypointOraclePolicy needs a gymnasium-robotics maze env (PointMaze, or "
        f"SensorimotorPointMaze-*); got {type(getattr(env, 'unwrapped', env)).__name__}."
    )


class WaypointOraclePolicy:
    """Shortest path through a PointMaze's cells, PD-steered. An ORACLE: it reads the true state.

    From the ball's cell it takes a shortest path through the maze's free cells (4-connected;
    ``scipy.sparse.csgraph.shortest_path`` over the cell graph) to the goal's cell, and steers
    towards the aim point of the next cell on it (its centre), or, in the goal's cell, to the
    goal itself, with a PD controller:
    ``force = clip(kp * (target - position) - kd * velocity, -1, 1)``. Two neighbouring free
    cells make a rectangle, so the segment from anywhere in a cell to an aim point of a
    neighbouring cell stays in the two cells, and the ball keeps off the walls' corners.

    With a ``seed``, the policy is one draw of equally competent waypoint policies that differ
    in their tie-breaks (the geometry suite's optimal-policy band on the mazes): where more
    than one neighbour of a cell is a step closer to the goal's cell, it goes to one drawn at
    random (once per cell; without a seed, scipy's predecessor), and with
    ``jitter > 0`` each cell's aim point is its centre moved by a fixed random offset, uniform
    in the square of half side ``jitter * (scaling / 2 - radius)`` (``radius``: the ball's,
    MuJoCo's ``particle_geom``), so that an aim point stays at least the ball's radius from
    every wall. A continuous maze has few exact ties between cells (the UMaze none), so the
    aim points are what makes most draws differ, as the aim point does for
    :class:`HandCodedOraclePolicy`.

    It observes what the env's goal-conditioned observation holds: the ball's true position and
    velocity (``observation``) and the goal (``desired_goal``), and it reads the maze's map from
    the env. Its embeddings show what the geometry of a competent controller gives; they are the
    competent reference of the PointMaze experiments, not something an agent learned.

    Parameters
    ----------
    env : gymnasium.Env
        A gymnasium-robotics PointMaze (``SensorimotorPointMaze-UMaze-v3``, or
        ``PointMaze_UMaze-v3`` itself; its goal may move, the oracle follows
        ``desired_goal``).
    kp : float, default=10.0
        Proportional gain (per metre; the command saturates beyond 0.1 m from the target).
    kd : float, default=1.0
        Derivative gain (per m/s): with the ball's mass (4.2 kg) and the actuator's gear (100),
        about critical damping near a target.
    jitter : float, default=0.0
        Half side of the aim points' squares as a share of the most that keeps the ball clear
        of the walls, in [0, 1] (0: every cell's centre).
    seed : int or numpy.random.Generator, optional
        Where the tie-breaks and aim points are drawn from. None (with ``jitter=0``): scipy's
        predecessor and the cells' centres, the competent reference.

    Attributes
    ----------
    distances : ndarray of shape (n_cells, n_cells)
        Steps between two cells (flat indices, row-major) on a shortest path (inf: no path).
    next_cell : ndarray of int, shape (n_cells, n_cells)
        ``next_cell[goal, cell]``: the cell after ``cell`` on a shortest path to ``goal``
        (``cell`` itself at the goal, -1 where no path leads).
    aims : ndarray of shape (n_cells, 2)
        The aim point ``(x, y)`` of each cell.
    """

    def __init__(
        self,
        env: Any,
        kp: float = 10.0,
        kd: float = 1.0,
        jitter: float = 0.0,
        seed: int | np.random.Generator | None = None,
    ) -> None:
        import scipy.sparse
        import scipy.sparse.csgraph

        self.kp = float(check("kp", kp, Real(0, low_open=True)))
        self.kd = float(check("kd", kd, Real(0)))
        self.jitter = float(check("jitter", jitter, Real(0, 1)))
        maze_env = _maze_env_of(env)
        maze = maze_env.maze
        free = np.asarray(maze.maze_map, dtype=object) != 1
        self.shape = free.shape
        self.scaling = float(maze.maze_size_scaling)
        self.x_center, self.y_center = float(maze.x_map_center), float(maze.y_map_center)
        rows, cols = free.shape
        n = rows * cols
        index = np.arange(n).reshape(rows, cols)
        # neighbours[cell, k]: the free cell one step right, down, left, up of cell (-1: none)
        padded = np.pad(np.where(free, index, -1), 1, constant_values=-1)
        neighbours = np.stack(
            [padded[1 + dr : 1 + dr + rows, 1 + dc : 1 + dc + cols].ravel() for dr, dc in _STEPS],
            axis=1,
        )
        neighbours[~free.ravel()] = -1
        a, b = np.nonzero(neighbours[:, :2] >= 0)  # each edge once: to the right and down
        graph = scipy.sparse.csr_matrix((np.ones(len(a)), (a, neighbours[a, b])), shape=(n, n))
        self.distances, pred = scipy.sparse.csgraph.shortest_path(
            graph, directed=False, unweighted=True, return_predecessors=True
        )
        self.next_cell: npt.NDArray[np.int64] = pred.astype(np.int64)
        self.next_cell[np.arange(n), np.arange(n)] = np.arange(n)
        r, c = np.divmod(np.arange(n), cols)
        self.aims = np.column_stack(
            [(c + 0.5) * self.scaling - self.x_center, self.y_center - (r + 0.5) * self.scaling]
        )
        if seed is None and self.jitter == 0:
            return
        rng = np.random.default_rng(seed)
        if seed is not None:
            # closer[goal, cell, k]: neighbour k of cell is a step nearer goal; of those, the
            # best of a random score per (cell, k) wins, so each tie is broken uniformly
            d = self.distances
            after = np.where(neighbours >= 0, d[:, neighbours], np.inf)  # (goal, cell, k)
            closer = (after == d[:, :, None] - 1) & np.isfinite(after)
            score = np.where(closer, rng.random((n, len(_STEPS)))[None], -1.0)
            chosen = neighbours[np.arange(n), np.argmax(score, axis=2)]  # (goal, cell)
            self.next_cell = np.where(closer.any(axis=2), chosen, self.next_cell)
        if self.jitter > 0:
            model = maze_env.point_env.model
            radius = float(model.geom_size[model.geom("particle_geom").id, 0])
            half = self.jitter * (self.scaling / 2 - radius)
            self.aims = self.aims + rng.uniform(-half, half, size=(n, 2))

    def cells(self, xy: npt.NDArray[np.float64]) -> npt.NDArray[np.int64]:
        """Flat cell index of each position (gymnasium-robotics' ``cell_xy_to_rowcol``)."""
        r = np.floor((self.y_center - xy[:, 1]) / self.scaling).astype(np.int64)
        c = np.floor((xy[:, 0] + self.x_center) / self.scaling).astype(np.int64)
        r = np.clip(r, 0, self.shape[0] - 1)
        c = np.clip(c, 0, self.shape[1] - 1)
        return r * self.shape[1] + c

    def predict(
        self,
        observation: Any,
        state: State = None,
        episode_start: npt.NDArray[np.bool_] | None = None,
        deterministic: bool = False,
    ) -> tuple[npt.NDArray[np.float32], State]:
        """Return the forces for a batch of goal-conditioned observations.

        Parameters
        ----------
        observation : dict
            ``observation`` of shape (n, 4) (or (4,)): position and velocity;
            ``desired_goal`` of shape (n, 2) (or (2,)).
        state, episode_start, deterministic : ignored (the policy is deterministic)

        Returns
        -------
        actions : ndarray of float32, shape (n, 2) (or (2,) for one observation)
        state : None
        """
        if not isinstance(observation, dict) or not {"observation", "desired_goal"} <= set(
            observation
        ):
            raise ValueError(
                "WaypointOraclePolicy observes PointMaze's dict observation (keys observation, "
                f"desired_goal); got {type(observation).__name__}."
            )
        state_obs = np.asarray(observation["observation"], dtype=np.float64)
        single = state_obs.ndim == 1
        s = np.atleast_2d(state_obs)
        goal = np.atleast_2d(np.asarray(observation["desired_goal"], dtype=np.float64))
        pos, vel = s[:, :2], s[:, 2:4]
        here, there = self.cells(pos), self.cells(goal)
        step = self.next_cell[there, here]
        target = np.where(
            ((step == there) & (here == there))[:, None] | (step < 0)[:, None],
            goal,
            self.aims[np.maximum(step, 0)],
        )
        actions = np.clip(self.kp * (target - pos) - self.kd * vel, -1.0, 1.0).astype(np.float32)
        return (actions[0] if single else actions), None
