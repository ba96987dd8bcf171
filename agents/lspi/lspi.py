"""Least-squares policy iteration (LSPI) as a Stable-Baselines3 algorithm.

Lagoudakis & Parr, "Least-Squares Policy Iteration", JMLR 4:1107-1149, 2003
(https://jmlr.org/papers/v4/lagoudakis03a.html). The paper this suite reproduces (Stober,
Miikkulainen & Kuipers, ICDL 2011) improves its GridWorld policy with LSPI and plots the
embedding error against policy iteration; here every policy iteration is one SB3 callback step,
so checkpoints, TensorBoard curves and the embedding callback see each one.

The algorithm (sampling, the policy-iteration loop, SB3's plumbing) is here; its policy is in
:mod:`~smembed.agents.lspi.policies`, its samples in :mod:`~smembed.agents.lspi.buffers` and the
LSTDQ system in :mod:`~smembed.agents.lspi.lstdq`, as SB3 keeps ``dqn/dqn.py`` and
``dqn/policies.py`` apart.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any, ClassVar, TypeVar

import gymnasium as gym
import numpy as np
import numpy.typing as npt
import torch as th
from gymnasium import spaces
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.type_aliases import GymEnv, MaybeCallback
from stable_baselines3.common.vec_env import DummyVecEnv

from smembed._checks import Int, OneOf, Real, check
from smembed._timing import timed
from smembed.agents.features import BasisFunction, make_features
from smembed.agents.lspi.buffers import SampleBuffer, Samples
from smembed.agents.lspi.lstdq import Design, lstdq, next_actions, prepare
from smembed.agents.lspi.policies import LinearQPolicy, greedy_actions, tie_atol

__all__ = ["LSPI", "SAMPLING_MODES"]

SelfLSPI = TypeVar("SelfLSPI", bound="LSPI")

SAMPLING_MODES = ("auto", "uniform", "random-walk")


class LSPI(BaseAlgorithm):
    """Least-Squares Policy Iteration (Lagoudakis & Parr, JMLR 2003).

    LSPI alternates LSTDQ, which solves ``A w = b`` with ``A = ridge I + sum_i phi_i
    (phi_i - gamma phi'_i)^T`` and ``b = sum_i phi_i r_i`` over a batch of samples (``phi_i =
    phi(s_i, a_i)``, ``phi'_i = phi(s'_i, pi(s'_i))``, zero where the episode terminated), with
    greedy improvement ``pi(s) = argmax_a phi(s, a) . w``. Paper:
    https://jmlr.org/papers/v4/lagoudakis03a.html. ``A`` and ``b`` are built with sparse
    matrix products over the distinct transitions (identical samples merged with their counts;
    no per-sample Python loop) and solved with LAPACK when ``A`` is dense, else with a sparse
    LU. When no two features share a sample (tabular features), only the block of features
    that ``phi(s', pi(s'))`` uses (one per state) goes through the LU and the other weights
    follow by one division each: exact, and 4x smaller with 4 actions.

    Samples: ``learn(total_timesteps)`` collects ``total_timesteps`` transitions. With
    ``sampling="uniform"`` each starts from a uniformly drawn pose of
    ``env.unwrapped.evaluation_starts()`` (through ``reset(options={"start": pose})``) and takes
    a uniformly random action; with ``"random-walk"`` they are consecutive steps of
    random-action episodes (reset on termination or truncation). ``"auto"`` takes
    ``"uniform"`` when the environment offers ``evaluation_starts``. Samples are collected from
    the gymnasium environment below SB3's ``Monitor`` (they are not episodes).

    Each policy iteration is one SB3 step: ``num_timesteps`` advances by 1 per iteration (so
    TensorBoard's x axis is the policy iteration), the logger records ``train/iteration``,
    ``train/weight_change`` (``||w_new - w_old||_2``), ``train/relative_weight_change``,
    ``train/policy_changes`` (distinct sample next-states whose greedy action changed),
    ``train/n_samples``, ``time/collect_s`` (collecting the current batch), ``time/prepare_s``
    (merging it and building the parts of A that do not change) and ``time/lstdq_s`` (this
    iteration's LSTDQ solve and greedy step), then ``callback.on_step()``
    is called once (returning False stops learning) and the logs are dumped. A
    ``CheckpointCallback(save_freq=1)`` thus writes one file per iteration.

    Stopping: when no greedy action changes on the samples' next states, the next LSTDQ would
    return the same weights, so LSPI has reached its fixed point and stops. It also stops when
    the weights change by at most ``tol`` times their norm, or after ``max_iterations``. (An
    absolute weight-change threshold does not scale: with gamma 0.9 the values of cells 77
    steps from the goal are about 3e-4, far below a threshold such as 1e-2, so such a rule
    stops while far cells are still wrong.)

    Parameters
    ----------
    policy : str or type[LinearQPolicy]
        ``"LinearQPolicy"`` (the only policy; the argument is there because SB3 and
        rl-baselines3-zoo pass one).
    env : gymnasium.Env, DummyVecEnv of one env, or str
        The environment (``Discrete`` actions). ``None`` only when loading.
    gamma : float, default=0.9
        Discount factor, in [0, 1]. 0.9 is the discount of the paper author's GridWorld code.
    features : str or BasisFunction, default="tabular"
        ``"tabular"`` (:class:`agents.features.TabularFeatures`), ``"rbf"``
        (:class:`agents.features.RBFFeatures`) or a basis built for the env's spaces.
        Tabular features are the paper author's choice.
    features_kwargs : dict, optional
        Keyword arguments of the named basis (e.g. ``{"n_centers": 7}``).
    sampling : {"auto", "uniform", "random-walk"}, default="auto"
        How samples are collected (see above).
    resample_each_iteration : bool, default=False
        Collect a fresh batch before each iteration after the first, acting
        ``epsilon``-greedily with the current policy (uniform sampling keeps uniform starts).
        Then a policy that does not change no longer proves a fixed point, and the stopping
        rule compares greedy actions on the new batch.
    epsilon : float, default=0.1
        Exploration rate of re-collected batches, in [0, 1].
    max_iterations : int, default=100
        Most policy iterations per ``learn`` call. From zero weights, each iteration extends
        the region that reaches the goal: open 40x40 and 80x80 GridWorlds take 24 and 46
        iterations (``smembed bench lspi``, seed 0).
    tol : float, default=1e-10
        Relative weight-change tolerance (``||dw|| <= tol ||w||`` stops); 0 disables it.
    ridge : float, default=1e-3
        ``A`` starts as ``ridge * I`` (the paper author's code: 0.001 I); makes ``A``
        invertible when some feature is never sampled.
    tie_tol : float, optional
        Relative tolerance for tied action values (see :class:`LinearQPolicy`); default
        ``0.01 * (1 - gamma)``, a hundredth of the relative gap between a shortest move and a
        wasted one when the only reward is at the goal (1e-3 for gamma 0.9).
    policy_kwargs : dict, optional
        Extra keyword arguments of the policy.
    tensorboard_log : str, optional
        TensorBoard log directory.
    verbose : int, default=0
        0 silent, 1 logs each iteration's table to stdout.
    seed : int, optional
        Seeds the algorithm's ``numpy.random.Generator`` (samples, tie-breaking scores), the
        action space and the environment. Global random states are left alone.
    device : torch.device or str, default="cpu"
        Where the weight buffer lives; LSPI computes with numpy and scipy on the CPU.
    _init_setup_model : bool, default=True
        Build the basis and the policy now (SB3's ``load`` passes False).

    Attributes
    ----------
    basis : BasisFunction
        The features in use.
    samples : Samples or None
        The latest batch (not saved by ``save``).
    converged : bool
        Whether the last ``learn`` stopped at a fixed point (or on ``tol``).
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {"LinearQPolicy": LinearQPolicy}
    supported_action_spaces: ClassVar[tuple[type[spaces.Space[Any]], ...]] = (spaces.Discrete,)
    #: A batch algorithm: one callback call per policy iteration, one (not vectorised) env.
    #: ``smembed train`` reads this, not the name, so a user's batch algorithm says the same.
    batch_learning: ClassVar[bool] = True
    policy: LinearQPolicy

    def __init__(
        self,
        policy: str | type[LinearQPolicy],
        env: GymEnv | str | None,
        gamma: float = 0.9,
        features: str | BasisFunction = "tabular",
        features_kwargs: dict[str, Any] | None = None,
        sampling: str = "auto",
        resample_each_iteration: bool = False,
        epsilon: float = 0.1,
        max_iterations: int = 100,
        tol: float = 1e-10,
        ridge: float = 1e-3,
        tie_tol: float | None = None,
        policy_kwargs: dict[str, Any] | None = None,
        tensorboard_log: str | None = None,
        verbose: int = 0,
        seed: int | None = None,
        device: th.device | str = "cpu",
        _init_setup_model: bool = True,
    ) -> None:
        _check_hyperparameters(
            gamma=gamma,
            features=features,
            features_kwargs=features_kwargs,
            sampling=sampling,
            epsilon=epsilon,
            max_iterations=max_iterations,
            tol=tol,
            ridge=ridge,
            tie_tol=tie_tol,
        )
        super().__init__(
            policy=policy,
            env=env,
            learning_rate=0.0,
            policy_kwargs=policy_kwargs,
            tensorboard_log=tensorboard_log,
            verbose=verbose,
            device=device,
            support_multi_env=False,
            seed=seed,
            supported_action_spaces=None,
        )
        if self.env is not None and not isinstance(self.action_space, self.supported_action_spaces):
            raise TypeError(
                f"LSPI needs a Discrete action space; got {self.action_space}. For continuous "
                "actions use an SB3 algorithm such as SAC or PPO."
            )
        self.gamma = float(gamma)
        self.features = features
        self.features_kwargs = {} if features_kwargs is None else dict(features_kwargs)
        self.sampling = sampling
        self.resample_each_iteration = bool(resample_each_iteration)
        self.epsilon = float(epsilon)
        self.max_iterations = int(max_iterations)
        self.tol = float(tol)
        self.ridge = float(ridge)
        self.tie_tol = 0.01 * (1.0 - self.gamma) if tie_tol is None else float(tie_tol)
        self.basis: BasisFunction | None = None
        self.samples: Samples | None = None
        self.converged = False
        self._rng = np.random.default_rng(seed)
        self._tie_seed = int(self._rng.integers(2**63 - 1))
        self._design: Design | None = None
        if seed is not None and self.env is not None:
            self.action_space.seed(seed)
            self.env.seed(seed)
        if _init_setup_model:
            self._setup_model()

    # -- SB3 plumbing --------------------------------------------------------------------------
    def _get_policy_from_name(self, policy_name: str) -> type[BasePolicy]:
        if policy_name not in self.policy_aliases:
            raise ValueError(
                f"policy must be one of {sorted(self.policy_aliases)} or a LinearQPolicy "
                f"subclass; got {policy_name!r}."
            )
        return self.policy_aliases[policy_name]

    def _setup_model(self) -> None:
        if not (
            isinstance(self.policy_class, type) and issubclass(self.policy_class, LinearQPolicy)
        ):
            raise TypeError(f"policy must be LinearQPolicy or a subclass; got {self.policy_class}.")
        if self.basis is None:
            if isinstance(self.features, BasisFunction):
                self.basis = self.features
            else:
                self.basis = make_features(
                    self.features, self.observation_space, self.action_space, **self.features_kwargs
                )
        if self.basis.observation_space != self.observation_space or (
            self.basis.action_space != self.action_space
        ):
            raise ValueError(
                "features were built for other spaces: observation "
                f"{self.basis.observation_space}, action {self.basis.action_space}; the env has "
                f"{self.observation_space} and {self.action_space}."
            )
        self.policy = self.policy_class(
            self.observation_space,
            self.action_space,
            basis=self.basis,
            tie_tol=self.tie_tol,
            **self.policy_kwargs,
        )
        self.policy = self.policy.to(self.device)
        scores = np.random.default_rng(self._tie_seed).standard_normal(self.basis.n_features)
        self.policy.tie_scores.copy_(th.as_tensor(scores))

    def _excluded_save_params(self) -> list[str]:
        return [*super()._excluded_save_params(), "samples", "_design"]

    def set_random_seed(self, seed: int | None = None) -> None:
        """Reseed the algorithm's generator, the action space and the env (not global state)."""
        if seed is None:
            return
        self._rng = np.random.default_rng(seed)
        self.action_space.seed(seed)
        if self.env is not None:
            self.env.seed(seed)

    # -- samples -------------------------------------------------------------------------------
    def _sampling_env(self) -> gym.Env[Any, Any]:
        if not isinstance(self.env, DummyVecEnv):
            raise TypeError(
                "LSPI collects samples by resetting and stepping a single gymnasium env; pass a "
                f"gymnasium env (or a DummyVecEnv of one, without VecEnv wrappers); got "
                f"{type(self.env).__name__}."
            )
        env = self.env.envs[0]
        return env.env if isinstance(env, Monitor) else env

    def _sampling_mode(self, env: gym.Env[Any, Any]) -> str:
        has_starts = callable(getattr(env.unwrapped, "evaluation_starts", None))
        if self.sampling == "uniform" and not has_starts:
            raise ValueError(
                "sampling='uniform' needs env.unwrapped.evaluation_starts() and "
                f"reset(options={{'start': pose}}); {type(env.unwrapped).__name__} has no "
                "evaluation_starts. Use sampling='random-walk'."
            )
        if self.sampling == "auto":
            return "uniform" if has_starts else "random-walk"
        return self.sampling

    def collect_samples(self, n_samples: int, epsilon: float = 1.0) -> Samples:
        """Collect ``n_samples`` transitions from the env (see the class docstring).

        Parameters
        ----------
        n_samples : int
        epsilon : float, default=1.0
            Probability of a uniformly random action; otherwise the current greedy action.

        Returns
        -------
        Samples
        """
        assert self.basis is not None
        env = self._sampling_env()
        mode = self._sampling_mode(env)
        rng = self._rng
        # The draws come first, in this order, so that a seed gives the same samples in both modes.
        random_actions = rng.integers(self.basis.n_actions, size=n_samples).tolist()
        explore = (rng.random(n_samples) < epsilon).tolist() if epsilon < 1 else None
        reset_seed = int(rng.integers(2**31 - 1))
        act = self._actor(random_actions, explore)
        out = SampleBuffer(n_samples, self.basis.encode)
        if mode == "uniform":
            poses = np.asarray(env.unwrapped.evaluation_starts())  # type: ignore[attr-defined]
            starts = [poses[i] for i in rng.integers(len(poses), size=n_samples)]
            self._collect_from_starts(env, starts, reset_seed, act, out)
        else:
            self._collect_random_walk(env, n_samples, reset_seed, act, out)
        return out.samples()

    def _actor(
        self, random_actions: list[int], explore: list[bool] | None
    ) -> Callable[[int, Any], int]:
        """``act(i, obs)``: sample ``i``'s action index, random or greedy (epsilon-greedy)."""
        assert self.basis is not None
        encode, q_values, tie_tol = self.basis.encode, self.basis.q_values, self.tie_tol
        w, u = self.policy.w.copy(), self.policy.tie_scores.detach().cpu().numpy()
        atol = tie_atol(w)

        def act(i: int, obs: Any) -> int:
            if explore is None or explore[i]:
                return random_actions[i]
            x = encode(np.asarray(obs)[None])
            return int(greedy_actions(q_values(x, w), q_values(x, u), tie_tol, atol)[0])

        return act

    def _collect_from_starts(
        self,
        env: gym.Env[Any, Any],
        starts: list[npt.NDArray[Any]],
        reset_seed: int,
        act: Callable[[int, Any], int],
        out: SampleBuffer,
    ) -> None:
        """``sampling="uniform"``: one transition from each start pose (``reset(options=...)``)."""
        assert self.basis is not None
        offset, reset, step = self.basis._action_start, env.reset, env.step
        for i, pose in enumerate(starts):
            obs, _ = reset(seed=reset_seed if i == 0 else None, options={"start": pose})
            a = act(i, obs)
            next_obs, reward, term, _, _ = step(a + offset)
            out.add(i, obs, a, reward, next_obs, term)

    def _collect_random_walk(
        self,
        env: gym.Env[Any, Any],
        n_samples: int,
        reset_seed: int,
        act: Callable[[int, Any], int],
        out: SampleBuffer,
    ) -> None:
        """``sampling="random-walk"``: consecutive transitions of episodes, reset at their end."""
        assert self.basis is not None
        offset, reset, step = self.basis._action_start, env.reset, env.step
        obs, _ = reset(seed=reset_seed)
        for i in range(n_samples):
            a = act(i, obs)
            next_obs, reward, term, trunc, _ = step(a + offset)
            out.add(i, obs, a, reward, next_obs, term)
            obs = reset()[0] if (term or trunc) else next_obs

    # -- LSTDQ (agents/lspi/lstdq.py) ---------------------------------------------------------
    def _prepare(self, samples: Samples) -> Design:
        """Merge identical transitions and build the iteration-independent parts of A and b."""
        assert self.basis is not None
        return prepare(samples, self.basis, self.ridge, self.policy.tie_scores.cpu().numpy())

    def _next_actions(self, design: Design, w: npt.NDArray[np.float64]) -> npt.NDArray[np.int64]:
        assert self.basis is not None
        return next_actions(design, self.basis, w, self.tie_tol)

    def _lstdq(
        self, design: Design, next_actions: npt.NDArray[np.int64]
    ) -> npt.NDArray[np.float64]:
        """Weights of the Q-function of the policy that takes ``next_actions`` at next states."""
        assert self.basis is not None
        return lstdq(design, self.basis, self.gamma, next_actions)

    # -- learning ------------------------------------------------------------------------------
    def learn(
        self: SelfLSPI,
        total_timesteps: int,
        callback: MaybeCallback = None,
        log_interval: int = 1,
        tb_log_name: str = "LSPI",
        reset_num_timesteps: bool = True,
        progress_bar: bool = False,
    ) -> SelfLSPI:
        """Collect ``total_timesteps`` samples and run policy iteration on them.

        Parameters
        ----------
        total_timesteps : int
            Number of samples (transitions) per batch.
        callback : callback(s), optional
            Called once per policy iteration (``on_step``); returning False stops learning.
        log_interval : int, default=1
            Dump the logger every this many iterations (and at the end).
        tb_log_name : str, default="LSPI"
            TensorBoard run name.
        reset_num_timesteps : bool, default=True
            Restart ``num_timesteps`` (the iteration axis) at 0. The weights carry over.
        progress_bar : bool, default=False
            Show a progress bar over ``max_iterations`` (tqdm and rich).

        Returns
        -------
        LSPI
            ``self``.
        """
        check("total_timesteps", total_timesteps, Int(low=1))
        check("log_interval", log_interval, Int(low=1))
        n_samples = int(total_timesteps)
        # SB3's step axis is the policy iteration: the progress bar and schedules see
        # max_iterations "timesteps" (ProgressBarCallback reads the local total_timesteps).
        total_timesteps, callback = self._setup_learn(
            self.max_iterations, callback, reset_num_timesteps, tb_log_name, progress_bar
        )
        callback.on_training_start(locals(), globals())
        self.converged = False
        collect_s, prepare_s = self._collect(n_samples, callback, epsilon=1.0)
        actions = self._next_actions(self._current_design(), self.policy.w.copy())
        for iteration in range(1, self.max_iterations + 1):
            actions, lstdq_s = self._do_one_update(actions, collect_s, prepare_s)
            callback.update_locals(locals())  # callbacks read iteration and the *_s timings
            keep_going = callback.on_step()
            last = not keep_going or self.converged or iteration == self.max_iterations
            if iteration % log_interval == 0 or last:
                self.logger.dump(step=self.num_timesteps)
            if last:
                break
            if self.resample_each_iteration:
                collect_s, prepare_s = self._collect(n_samples, callback, epsilon=self.epsilon)
                actions = self._next_actions(self._current_design(), self.policy.w.copy())
        callback.on_training_end()
        return self

    def _do_one_update(
        self, actions: npt.NDArray[np.int64], collect_s: float, prepare_s: float
    ) -> tuple[npt.NDArray[np.int64], float]:
        """One policy iteration: LSTDQ for the policy ``actions``, then its greedy improvement.

        Sets the policy's weights, advances ``num_timesteps`` and ``converged``, records the
        iteration's scalars; returns the new greedy actions at the next states and the seconds
        LSTDQ and the greedy step took.
        """
        design = self._current_design()
        w, seconds = self.policy.w.copy(), dict[str, float]()
        with timed(seconds, "lstdq"):
            w_new = self._lstdq(design, actions)
            new_actions = self._next_actions(design, w_new)
        lstdq_s = seconds["lstdq"]
        policy_changes = int(np.count_nonzero(new_actions != actions))
        weight_change = float(np.linalg.norm(w_new - w))
        norm = float(np.linalg.norm(w_new))
        relative_change = weight_change / norm if norm > 0 else float(weight_change > 0)
        self.policy.set_weights(w_new)
        self._n_updates += 1
        self.num_timesteps += 1
        self.converged = policy_changes == 0 or relative_change <= self.tol
        self._record(weight_change, relative_change, policy_changes, collect_s, prepare_s, lstdq_s)
        return new_actions, lstdq_s

    def _current_design(self) -> Design:
        assert self._design is not None, "collect a batch first (_collect)"
        return self._design

    def _collect(
        self, n_samples: int, callback: BaseCallback, epsilon: float
    ) -> tuple[float, float]:
        """Collect a batch and prepare LSTDQ; return the seconds each took."""
        callback.on_rollout_start()
        seconds: dict[str, float] = {}
        with timed(seconds, "collect"):
            self.samples = self.collect_samples(n_samples, epsilon=epsilon)
        with timed(seconds, "prepare"):
            self._design = self._prepare(self.samples)
        callback.on_rollout_end()
        return seconds["collect"], seconds["prepare"]

    def _record(
        self,
        weight_change: float,
        relative_change: float,
        policy_changes: int,
        collect_s: float,
        prepare_s: float,
        lstdq_s: float,
    ) -> None:
        log = self.logger.record
        log("train/iteration", self._n_updates)
        log("train/weight_change", weight_change)
        log("train/relative_weight_change", relative_change)
        log("train/policy_changes", policy_changes)
        log("train/n_samples", 0 if self.samples is None else len(self.samples))
        log("time/collect_s", collect_s)
        log("time/prepare_s", prepare_s)
        log("time/lstdq_s", lstdq_s)
        log("time/time_elapsed", (time.time_ns() - self.start_time) / 1e9)
        log("time/total_timesteps", self.num_timesteps, exclude="tensorboard")


def _check_hyperparameters(**p: Any) -> None:
    """Raise ``ValueError``/``TypeError`` naming the first bad hyperparameter."""
    for name, must in (
        ("gamma", Real(0, 1)),
        ("epsilon", Real(0, 1)),
        ("tol", Real(low=0)),
        ("ridge", Real(low=0)),
        ("tie_tol", Real(0, 1, none=True)),
        ("max_iterations", Int(low=1)),
        ("sampling", OneOf(SAMPLING_MODES)),
    ):
        check(name, p[name], must)
    f = p["features"]
    if not isinstance(f, (str, BasisFunction)):
        raise TypeError(f"features must be a name or a BasisFunction; got {type(f).__name__}.")
    if isinstance(f, BasisFunction) and p["features_kwargs"]:
        raise ValueError("features_kwargs applies to a named basis; features is already built.")
