"""Figure 6's analysis: the claim, the panels compared, the verdict and the table."""

from __future__ import annotations

import numpy as np

from smembed.benchmarks.common.tables import markdown_table, mean_sd
from smembed.benchmarks.reproduce import _eye
from smembed.benchmarks.reproduce._eye import EyeWork
from smembed.benchmarks.reproduce.config import ReproduceConfig, Summary, held_phrase

CLAIM = (
    "The ballistic embedding approximates the ground-truth arrangement of the points better "
    "than the gradient embedding."
)
PANELS = (_eye.GRADIENT, _eye.BALLISTIC_OTHER, _eye.BALLISTIC_FIT)


def _label(method: str) -> str:
    return f"{method}, by construction" if method in _eye.BY_CONSTRUCTION else method


def _summary(
    work: EyeWork, errors: dict[str, list[float]], n_points: int, config: ReproduceConfig
) -> Summary:
    mean = {m: float(np.mean(errors[m])) for m in PANELS}
    other = _eye.BALLISTIC_OTHER
    wins = int(np.sum(np.array(errors[other]) < np.array(errors[_eye.GRADIENT])))
    held = mean[other] < mean[_eye.GRADIENT]
    verdict = (
        f"{held_phrase(int(held), 1, every='Held', none='Did not hold')}: the ballistic policy "
        f"fit on other starts {'beats' if held else 'does not beat'} gradient ({mean[other]:.3f} "
        f"against {mean[_eye.GRADIENT]:.3f}, lower in {wins}/{config.seeds} seeds). Fit on these "
        f"starts ({mean[_eye.BALLISTIC_FIT]:.3f}) is left out as true by construction."
    )
    table = markdown_table(
        ["embedding", "Procrustes error (seed 0, drawn)", "mean ± sd over seeds"],
        [[_label(m), float(errors[m][0]), mean_sd(errors[m])] for m in PANELS],
    )
    return Summary(
        title=f"Figure 6: ground truth, gradient and ballistic embeddings, RovingEye-v0 on "
        f"{work.world}",
        claim=CLAIM,
        verdict=verdict,
        tables=[table],
        figures=["figure6.png"],
        notes=[
            f"Points: seed 0's {n_points} evaluation starts (`table1`'s); colour = position "
            "about their centre, the same in every panel; grey segments join each aligned point "
            "to its true pose.",
            "*By construction*: the jump learned on a start is goal - start, whose Procrustes "
            "error against the starts is 0 whatever the policy knows.",
            "`figure6_points.csv`: true pose, aligned point and raw embedding per point and "
            "panel; `figure6_errors.csv`: the error per seed.",
        ],
    )
