"""What the GridWorld experiments (``figure1``, ``figure2``, ``beyond-grid``) share.

Layouts, optimal LSPI policies, evaluation starts, seed-wise curves and the panels that draw a
GridWorld embedding over its walls.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from smembed.envs.layouts import LAYOUTS

__all__ = [
    "LAYOUTS_COMPARED",
    "TieBreakPolicy",
    "band",
    "carry_forward",
    "draw_embedding",
    "evaluation_starts",
    "layout_rows",
    "make_env",
    "percentile_in",
    "resolve_layout",
    "tie_distribution",
    "tie_policies",
    "ties_experiment",
    "train_lspi",
]


def _move_goal(name: str, goal: tuple[int, int]) -> tuple[str, ...]:
    rows = [list(r.replace("G", ".")) for r in LAYOUTS[name]]
    rows[goal[0]][goal[1]] = "G"
    return tuple("".join(r) for r in rows)


#: Every layout ``figure2`` reports, in order (named ones from :data:`envs.layouts.LAYOUTS` and
#: two goal placements on the ``barrier`` wall). These are all the layouts that were tried;
#: none was dropped or changed after its result was seen.
LAYOUTS_COMPARED: dict[str, str | tuple[str, ...]] = {
    "open": "open",
    "open-center": "open-center",
    "barrier": "barrier",
    # The same wall, goal in the bottom-left corner: starts above the wall walk around it.
    "barrier-goal-below": _move_goal("barrier", (9, 0)),
    # The same wall, goal just above its west end: cells right below the goal (2 rows away in
    # the world) are 18 steps away along any path.
    "barrier-goal-beside": _move_goal("barrier", (3, 0)),
    "four-rooms": "four-rooms",
    "u-maze": "u-maze",
    # Corridors joined at one end: unique shortest paths, and DTW aliases half of the pairs.
    "corridors": "corridors",
}


def resolve_layout(spec: str | Path) -> tuple[str, tuple[str, ...]]:
    """Resolve the ``--layout`` of a grid experiment: a layout name or a file of rows.

    Parameters
    ----------
    spec : str or Path
        A name of :data:`LAYOUTS_COMPARED` (or :data:`envs.layouts.LAYOUTS`), or the path of a text
        file with one row per line (``#`` wall, ``.`` free, ``G`` goal; blank lines ignored).

    Returns
    -------
    name, rows
        The name (a file's stem) and the validated rows.

    Raises
    ------
    ValueError
        Neither a known name nor a file (naming the flag and the valid names), or a file whose
        rows are not a valid layout.
    """
    from smembed.envs.grid_world import MOVES
    from smembed.envs.layouts import parse_layout

    text = str(spec)
    if text in LAYOUTS_COMPARED:
        name, rows = text, layout_rows(LAYOUTS_COMPARED[text])
    elif text in LAYOUTS:
        name, rows = text, LAYOUTS[text]
    elif Path(text).is_file():
        name = Path(text).stem
        rows = tuple(line.strip() for line in Path(text).read_text().splitlines() if line.strip())
    else:
        valid = sorted(set(LAYOUTS_COMPARED) | set(LAYOUTS))
        raise ValueError(
            f"--layout must be one of {valid} or the path of a file of rows; got {text!r}."
        )
    try:
        parse_layout(list(rows), MOVES[:4])
    except ValueError as e:
        raise ValueError(f"--layout {text!r}: {e}") from e
    return name, rows


def layout_rows(layout: str | Sequence[str]) -> tuple[str, ...]:
    """Return the rows of a layout given by name or as rows."""
    return LAYOUTS[layout] if isinstance(layout, str) else tuple(layout)


def make_env(layout: str | Sequence[str] = "open") -> Any:
    """``gym.make("GridWorld-v0", layout=layout)`` (100-step cap, 4 actions, index observations)."""
    import gymnasium as gym

    from smembed import envs  # noqa: F401  (registers GridWorld-v0)

    return gym.make("GridWorld-v0", layout=list(layout_rows(layout)))


def evaluation_starts(env: Any, n: int | None, seed: int) -> npt.NDArray[np.float64]:
    """All free non-goal cells (``n=None``, or ``n`` at least their number) or ``n`` of them.

    The ``n`` are drawn with ``seed`` by :func:`~smembed.embedding.protocol.draw_starts`, as the
    callback draws them.
    """
    from smembed.embedding.protocol import draw_starts

    every = draw_starts(env)  # GridWorld's default: every free non-goal cell, nothing drawn
    return every if n is None or n >= len(every) else draw_starts(env, n, seed)


def train_lspi(env: Any, seed: int, n_samples: int | None = None) -> Any:
    """LSPI with ``benchmarks/hyperparams/lspi.yml``'s GridWorld entry, trained to its fixed point.

    Parameters
    ----------
    env : gymnasium.Env
        A GridWorld (any layout).
    seed : int
    n_samples : int, optional
        Samples (uniform random states and actions); default the file's ``n_timesteps``.

    Returns
    -------
    LSPI
        Check ``converged``: LSPI stops at a fixed point or after ``max_iterations``.
    """
    from smembed.agents import LSPI
    from smembed.benchmarks.train import load_hyperparams

    hp = load_hyperparams("lspi", "GridWorld-v0")
    n = int(n_samples or hp.pop("n_timesteps"))
    hp.pop("n_timesteps", None)
    policy = hp.pop("policy")
    return LSPI(policy, env, seed=seed, **hp).learn(n)


def carry_forward(
    histories: Sequence[Sequence[float]],
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.bool_]]:
    """Stack per-seed curves of different lengths, repeating each one's last value.

    LSPI stops at its fixed point, where the policy no longer changes: its last value is what
    every later iteration would measure.

    Returns
    -------
    values : ndarray of shape (n_seeds, max_length)
    measured : ndarray of bool, shape (n_seeds, max_length)
        False where a value was carried forward.
    """
    length = max(len(h) for h in histories)
    values = np.empty((len(histories), length))
    measured = np.zeros((len(histories), length), dtype=bool)
    for i, h in enumerate(histories):
        values[i, : len(h)] = h
        values[i, len(h) :] = h[-1]
        measured[i, : len(h)] = True
    return values, measured


def band(ax: Any, x: npt.ArrayLike, values: npt.ArrayLike, *, color: str, label: str) -> None:
    """Mean over seeds (rows of ``values``) as a line and mean ± 1 sd as a shaded band."""
    v = np.asarray(values, dtype=float)
    mean = v.mean(axis=0)
    sd = v.std(axis=0, ddof=1) if v.shape[0] > 1 else np.zeros_like(mean)
    ax.plot(x, mean, color=color, marker="o", ms=3, label=label)
    ax.fill_between(x, mean - sd, mean + sd, color=color, alpha=0.2, linewidth=0)


def draw_embedding(
    ax: Any,
    layout: str | Sequence[str],
    poses: npt.ArrayLike,
    aligned: npt.ArrayLike,
    *,
    title: str,
) -> None:
    """One panel: walls, goal, true poses, aligned embedding and a segment from each to its pose.

    The picture is the grid as rendered (column to the right, row downward); ``aligned`` are the
    points after Procrustes in the poses' frame (only their first two coordinates are drawn).
    """
    from smembed.embedding.figures import draw_embedding as draw_points

    rows = layout_rows(layout)
    grid = np.array([list(r) for r in rows])
    walls = np.argwhere(grid == "#")
    goal = np.argwhere(grid == "G")[0]
    q = np.asarray(aligned, dtype=float)[:, :2]
    for r, c in walls:
        ax.add_patch(_square(r, c))
    draw_points(ax, poses, q, columns=(1, 0), sizes=(5, 7), labels=("true pose", "embedding"))
    ax.scatter([goal[1]], [goal[0]], s=60, marker="*", c="tab:green", label="goal", zorder=5)
    n_rows, n_cols = grid.shape
    lo = min(-0.5, float(q[:, 1].min()) - 0.5), min(-0.5, float(q[:, 0].min()) - 0.5)
    hi = (
        max(n_cols - 0.5, float(q[:, 1].max()) + 0.5),
        max(n_rows - 0.5, float(q[:, 0].max()) + 0.5),
    )
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(hi[1], lo[1])  # row 0 on top, as rendered
    ax.set_aspect("equal")
    ax.set_title(title, fontsize="small")
    ax.tick_params(labelsize="x-small")


def _square(r: int, c: int) -> Any:
    from matplotlib.patches import Rectangle

    return Rectangle((c - 0.5, r - 0.5), 1, 1, color="0.3", zorder=1)


class TieBreakPolicy:
    """An optimal GridWorld policy that breaks ties between equally short moves at random.

    An ORACLE: it reads the env's shortest-path distances (ground truth). In every state it
    takes one of the moves that bring it one step closer to the goal, chosen once per state with
    ``rng``, so each draw is a deterministic optimal policy (SPL 1) and different draws differ
    only in how ties are broken. Observations are state indices (``obs_type="index"``).
    """

    def __init__(self, env: Any, rng: np.random.Generator) -> None:
        base = env.unwrapped
        closer = base.distance_to_goal[base.next_state] == base.distance_to_goal[:, None] - 1
        # A random score per (state, action); the best-scoring closer move wins.
        self.table = np.argmax(np.where(closer, rng.random(closer.shape), -1.0), axis=1)

    def predict(
        self, observation: Any, state: Any = None, episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[npt.NDArray[np.int64], None]:  # fmt: skip
        """Return the policy's move in each observed state."""
        return self.table[np.asarray(observation).reshape(-1).astype(np.int64)], None


def tie_distribution(
    layout: str | Sequence[str], starts: npt.ArrayLike | None, n_policies: int, seed: int
) -> list[dict[str, Any]]:
    """Error (paper's DTW) and graded error of ``n_policies`` random tie-break optimal policies.

    Returns
    -------
    list of dict
        One per policy: ``policy``, ``procrustes_error``, ``graded_error``, ``aliased_share``,
        ``optimality`` (1 by construction of the policy).
    """
    from smembed.embedding import evaluate

    env = make_env(layout)
    rng = np.random.default_rng(seed)
    rows = []
    for k in range(n_policies):
        report = evaluate(TieBreakPolicy(env, rng), env, starts)
        rows.append(
            {
                "policy": k,
                "procrustes_error": report.procrustes_error,
                "graded_error": report.graded_error,
                "aliased_share": report.aliased_share,
                "optimality": report.optimality,
            }
        )
    return rows


#: Optimal policies drawn per layout and seed by ``smembed reproduce ties`` (:func:`tie_policies`).
TIE_POLICIES_PER_SEED = 4


def tie_policies(quick: bool) -> int:
    """Optimal policies per layout and seed of the ties experiment (2 with ``--quick``)."""
    return 2 if quick else TIE_POLICIES_PER_SEED


def ties_experiment(
    layout: str | Sequence[str], seeds: int, quick: bool, starts: npt.ArrayLike | None = None
) -> list[dict[str, Any]]:
    """Measure on one layout what ``smembed reproduce ties --seeds <seeds>`` measures there.

    :func:`tie_policies` policies for each seed ``0 .. seeds - 1`` (:func:`tie_distribution`),
    each row with its ``seed``; every free non-goal cell a start unless ``starts`` is given.
    Figures 1 and 2 place their numbers in these rows, so they cite the very distribution
    ``results/ties`` holds.
    """
    return [
        {"seed": seed, **r}
        for seed in range(seeds)
        for r in tie_distribution(layout, starts, tie_policies(quick), seed)
    ]


def percentile_in(value: float, distribution: Sequence[float]) -> str:
    """Where ``value`` sits in ``distribution``: the shares (in %) below it and equal to it."""
    d = np.asarray(distribution, dtype=float)
    below = float(100.0 * np.mean(d < value - 1e-9))
    equal = float(100.0 * np.mean(np.abs(d - value) <= 1e-9))
    return f"{below:.0f} % of them lower" + (f", {equal:.0f} % equal" if equal else "")
