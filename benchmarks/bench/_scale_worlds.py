"""The worlds ``smembed bench scale`` measures on, and their policies (:mod:`.scale` runs them).

The eye and accuracy cases' generated image (:func:`smooth_image`), the grid case's open layout
(:func:`open_layout`) and its oracle (:class:`ShortestPathPolicy`), and the worlds case's
held-out worlds (:data:`WORLDS`), made up here: no test asserts their accuracy and no
experiment runs on them; :func:`world_trajectories` rolls each one's policy out.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import numpy.typing as npt


def smooth_image(side: int, seed: int = 0) -> npt.NDArray[np.uint8]:
    """Make a ``side`` x ``side`` smooth grayscale image: a wide hill plus blurred noise."""
    import cv2

    rng = np.random.default_rng(seed)
    yy, xx = np.mgrid[0:side, 0:side].astype(np.float64)
    cx, cy = side * rng.uniform(0.4, 0.6, size=2)
    hill = np.exp(-((xx - cx) ** 2 + (yy - cy) ** 2) / (2 * (0.3 * side) ** 2))
    noise = cv2.GaussianBlur(rng.standard_normal((side, side)), (0, 0), 0.08 * side)
    img = hill + 0.5 * noise / np.abs(noise).max()
    img = (img - img.min()) / (img.max() - img.min())
    return np.rint(20 + 215 * img).astype(np.uint8)


def open_layout(side: int) -> list[str]:
    """Make an open ``side`` x ``side`` GridWorld layout with the goal in the top-left corner."""
    rows = ["." * side for _ in range(side)]
    rows[0] = "G" + rows[0][1:]
    return rows


class ShortestPathPolicy:
    """GridWorld oracle: the action whose next state is nearest the goal (reads env tables)."""

    def __init__(self, env: Any) -> None:
        base = env.unwrapped
        self.cost = base.distance_to_goal[base.next_state]

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[npt.NDArray[np.int64], None]:
        """Greedy actions for a batch of state indices."""
        obs = np.asarray(observation).reshape(-1).astype(np.int64)
        return np.argmin(self.cost[obs], axis=1), None


def _blank(rows: int, cols: int) -> list[list[str]]:
    return [["."] * cols for _ in range(rows)]


def _rows(grid: list[list[str]]) -> list[str]:
    return ["".join(row) for row in grid]


def rooms_layout(side: int = 44) -> list[str]:
    """Make four rooms (walls through the middle, one door in each), the goal near a corner."""
    g, m = _blank(side, side), side // 2
    for i in range(side):
        g[i][m] = g[m][i] = "#"
    for r, c in [(m // 2 - 1, m), (m + m // 2, m), (m, m // 3), (m, m + 2 * m // 3)]:
        g[r][c] = "."
    g[side - 4][side - 4] = "G"
    return _rows(g)


def serpent_layout(side: int = 58) -> list[str]:
    """Make ``0.62 side`` rows x ``side`` columns, walls from alternate sides: a winding path."""
    rows = max(6, round(0.62 * side))
    g = _blank(rows, side)
    gap = max(2, rows // 6)
    for k, c in enumerate(range(max(2, side // 6), side - 4, max(3, side // 6 + 1))):
        for r in range(rows - gap) if k % 2 == 0 else range(gap, rows):
            g[r][c] = "#"
    g[rows - 1][side - 1] = "G"
    return _rows(g)


def pillars_layout(side: int = 50) -> list[str]:
    """Make square blocks of 1-3 cells (40 at side 50) at seeded random places, goal off centre."""
    g = _blank(side, side)
    rng = np.random.default_rng(7)
    for _ in range(round(40 * (side / 50) ** 2)):
        r, c = rng.integers(2, max(3, side - 4), size=2)
        size = int(rng.integers(1, 4))
        for rr in range(r, min(r + size, side)):
            for cc in range(c, min(c + size, side)):
                g[rr][cc] = "#"
    g[side // 4][int(0.62 * side)] = "G"
    return _rows(g)


def bar_layout(side: int = 40) -> list[str]:
    """Make an open square crossed by one wall (open at both ends), the goal above it."""
    g = _blank(side, side)
    for c in range(2, side - 3):
        g[side // 2][c] = "#"
    g[1][side - 2] = "G"
    return _rows(g)


def corner_layout(side: int = 50) -> list[str]:
    """Make the issue's world: an open square, the goal in the top-left corner."""
    return open_layout(side)


def hills_image(side: int = 300) -> npt.NDArray[np.uint8]:
    """Make two Gaussian hills of different heights and a faint ripple, ``side`` x ``side``."""
    yy, xx = np.mgrid[0:side, 0:side].astype(np.float64)
    img = np.zeros((side, side))
    for cx, cy, width, height in [(0.35, 0.4, 0.25, 1.0), (0.7, 0.65, 0.18, 0.6)]:
        r2 = (xx - cx * side) ** 2 + (yy - cy * side) ** 2
        img += height * np.exp(-r2 / (2 * (width * side) ** 2))
    img += 0.05 * np.sin(xx / (side * 17 / 300)) * np.cos(yy / (side * 23 / 300))
    img = (img - img.min()) / (img.max() - img.min())
    return np.rint(10 + 230 * img).astype(np.uint8)


#: The worlds case's worlds: name -> (layout builder and its own side) or the image.
WORLDS: dict[str, tuple[Callable[[int], Any], int]] = {
    "open-corner-50": (corner_layout, 50),
    "four-rooms-44": (rooms_layout, 44),
    "serpent-36x58": (serpent_layout, 58),
    "pillars-50": (pillars_layout, 50),
    "bar-40": (bar_layout, 40),
    "eye-hills-300": (hills_image, 300),
}


def world_trajectories(name: str, side: int | None, n_eye: int, seed: int) -> Any:
    """Roll the world's policy out from its starts (every free cell; ``n_eye`` eye pixels).

    ``side`` shrinks a GridWorld world (for tests); the image keeps its size.
    """
    import gymnasium as gym

    from smembed import envs  # noqa: F401  (registers GridWorld-v0)
    from smembed.agents.scripted import GradientPolicy
    from smembed.embedding import rollout
    from smembed.embedding.protocol import draw_starts
    from smembed.envs.roving_eye import RovingEyeEnv

    build, own = WORLDS[name]
    size = own if side is None else min(side, own)
    if name.startswith("eye"):  # its size is the number of starts, n_eye
        eye = RovingEyeEnv(image=build(own))
        starts = draw_starts(eye, n_eye, seed)
        return rollout(GradientPolicy(eye), eye, starts, seed=seed)
    layout = build(size)
    cells = len(layout) * len(layout[0])
    env = gym.make("GridWorld-v0", layout=layout, max_episode_steps=4 * cells)
    starts = env.unwrapped.evaluation_starts()  # type: ignore[attr-defined]
    return rollout(ShortestPathPolicy(env), env, starts, seed=seed)
