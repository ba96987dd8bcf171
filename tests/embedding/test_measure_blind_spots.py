"""What the measure does not see: policies that fail the task but keep the geometry.

``docs/measures.md`` quotes the numbers this prints::

    .venv/bin/python -m tests.embedding.test_measure_blind_spots

On GridWorld-v0's ``open`` layout (10 x 10, goal in the top-left corner, 99 starts), three
deterministic policies that walk shortest paths (ties to the lowest action, N E S W) to a target
cell and then step back and forth beside it (:class:`Homing`):

- ``optimal``: the target is the goal;
- ``beside the goal``: the cell right of the goal, never entering it (success 0);
- ``opposite corner``: the bottom-right corner (success 0).
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from smembed import envs  # noqa: F401  (registers GridWorld-v0)
from smembed.embedding import evaluate
from smembed.envs.layouts import bfs_distances

TARGETS = {"optimal": (0, 0), "beside the goal": (0, 1), "opposite corner": (9, 9)}


class Homing:
    """Shortest paths to ``target``, then back and forth beside it; never into the goal.

    Ties go to the lowest action (N, E, S, W). At the target it steps to its first neighbour and
    back, so the trajectory ends in a 2-cycle that the graded distance cuts after one round;
    a move into the goal (unless the goal is the target) is never taken.
    """

    def __init__(self, env, target):
        base = env.unwrapped
        nxt = base.next_state
        t = int(base.state_of(np.asarray(target)))
        here = np.arange(len(nxt))[:, None]
        graph = nxt if t == base.goal_state else np.where(nxt == base.goal_state, here, nxt)
        cost = bfs_distances(graph, t)[nxt].astype(np.float64)
        if t != base.goal_state:
            cost[nxt == base.goal_state] = np.inf
            cost[t, nxt[t] == t] = np.inf  # at the target: move (to come back), never stay
        self.cost = cost

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs = np.asarray(observation).reshape(-1).astype(np.int64)
        return np.argmin(self.cost[obs], axis=1), None


def measure() -> dict[str, dict[str, float]]:
    """The three policies' success, coverage, paper's error and graded error."""
    out = {}
    for name, target in TARGETS.items():
        env = gym.make("GridWorld-v0", layout="open")
        r = evaluate(Homing(env, target), env, seed=0)
        out[name] = {
            "success": float(r.success_rate),
            "coverage": float(r.coverage),
            "paper's error": float(r.procrustes_error),
            "graded error": float(r.graded_error),
        }
    return out


def test_failing_policies_keep_a_graded_error_as_low_as_the_optimal_one():
    m = measure()
    assert m["optimal"]["success"] == 1.0
    for name in ("beside the goal", "opposite corner"):
        assert m[name]["success"] == 0.0 and m[name]["coverage"] == 0.0
        # The blind spot: within 0.01 of the optimal policy's graded error, under 0.05.
        assert abs(m[name]["graded error"] - m["optimal"]["graded error"]) < 0.01
        assert m[name]["graded error"] < 0.05


if __name__ == "__main__":
    for policy, values in measure().items():
        print(f"{policy:16s} " + "  ".join(f"{k} {v:.3f}" for k, v in values.items()))
