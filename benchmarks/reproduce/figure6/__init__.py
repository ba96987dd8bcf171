"""``figure6``: ground truth, gradient and ballistic embeddings of the same points (Figure 6).

Seed 0's evaluation starts (random points of the largest region of attraction, those of
``table1``), each embedding aligned on the truth by Procrustes and every point linked to its true
pose. Both ballistic variants are drawn: fit on other starts of the region (new eyes get
interpolated jumps; the one the verdict uses) and fit on these starts (the paper's, presumably:
its error is 0 by construction, so it is drawn, labelled and left out of the verdict).
``--image`` runs it on another image.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from smembed.benchmarks.common.tables import markdown_table, mean_sd, write_csv
from smembed.benchmarks.reproduce import _eye
from smembed.benchmarks.reproduce._eye import EyeWork
from smembed.benchmarks.reproduce.config import ReproduceConfig, Summary

CLAIM = (
    "The ballistic embedding approximates the ground-truth arrangement of the points better "
    "than the gradient embedding."
)
PANELS = (_eye.GRADIENT, _eye.BALLISTIC_OTHER, _eye.BALLISTIC_FIT)
TAKES_IMAGE = True
SHARED_WORK = EyeWork


def _label(method: str) -> str:
    return f"{method}, by construction" if method in _eye.BY_CONSTRUCTION else method


def run(config: ReproduceConfig, out: Path, work: EyeWork | None = None) -> Summary:
    """Embed seed 0's starts (and measure every seed); write the figure, points and table."""
    from matplotlib.figure import Figure

    from smembed.embedding.figures import DPI, save_figure

    work = EyeWork(config) if work is None else work
    errors: dict[str, list[float]] = {m: [] for m in PANELS}
    shown = {}
    for seed in config.progress_bar(range(config.seeds), desc="figure6"):
        reports = work.method_reports(seed)
        for m in PANELS:
            errors[m].append(float(reports[m].procrustes_error))
        if seed == 0:
            shown = {m: reports[m] for m in PANELS}
    poses = shown[_eye.GRADIENT].poses
    for m in PANELS:  # every panel embeds the same starts, in the same order
        np.testing.assert_array_equal(shown[m].poses, poses)
    eye, _ = work.make_envs()
    goal = eye.unwrapped.goal
    colors = _eye.pose_colors(poses)

    fig = Figure(figsize=(13, 3.9), dpi=DPI)
    fig.subplots_adjust(left=0.05, right=0.99, bottom=0.14, top=0.86, wspace=0.3)
    axes = fig.subplots(1, 1 + len(PANELS))
    _eye.draw_embedding(
        axes[0], poses, None, goal, title=f"ground truth ({len(poses)} starts)", colors=colors
    )
    for ax, m in zip(axes[1:], PANELS, strict=True):
        r = shown[m]
        _eye.draw_embedding(
            ax,
            poses,
            r.aligned_points,
            goal,
            colors=colors,
            title=f"{_label(m)}\nProcrustes error {r.procrustes_error:.3f}",
        )
    axes[1].legend(loc="lower left", fontsize="x-small", framealpha=0.8)
    fig.suptitle(
        f"RovingEye-v0 on {work.world}, seed 0: embeddings aligned on the true poses "
        "(star: the goal)",
        fontsize="medium",
    )
    save_figure(fig, out / "figure6.png", palette=True)

    rows = []
    for i, (x, y) in enumerate(poses):
        for m in ("ground truth", *PANELS):
            r = None if m == "ground truth" else shown[m]
            rows.append(
                {
                    "method": m,
                    "seed": 0,
                    "point": i,
                    "true_x": float(x),
                    "true_y": float(y),
                    "aligned_x": float(x if r is None else r.aligned_points[i, 0]),
                    "aligned_y": float(y if r is None else r.aligned_points[i, 1]),
                    "embedding_0": None if r is None else float(r.points[i, 0]),
                    "embedding_1": None if r is None else float(r.points[i, 1]),
                }
            )
    write_csv(out / "figure6_points.csv", rows)
    write_csv(
        out / "figure6_errors.csv",
        [
            {"method": m, "seed": s, "procrustes_error": e}
            for m in PANELS
            for s, e in enumerate(errors[m])
        ],
    )

    mean = {m: float(np.mean(errors[m])) for m in PANELS}
    other = _eye.BALLISTIC_OTHER
    wins = int(np.sum(np.array(errors[other]) < np.array(errors[_eye.GRADIENT])))
    held = mean[other] < mean[_eye.GRADIENT]
    verdict = (
        f"{'Held' if held else 'Did not hold'}: the ballistic policy fit on other starts "
        f"{'beats' if held else 'does not beat'} gradient ({mean[other]:.3f} against "
        f"{mean[_eye.GRADIENT]:.3f}, lower in {wins}/{config.seeds} seeds). Fit on these starts "
        f"({mean[_eye.BALLISTIC_FIT]:.3f}) is left out as true by construction."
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
            f"Points: seed 0's {len(poses)} evaluation starts (`table1`'s); colour = position "
            "about their centre, the same in every panel; grey segments join each aligned point "
            "to its true pose.",
            "*By construction*: the jump learned on a start is goal - start, whose Procrustes "
            "error against the starts is 0 whatever the policy knows.",
            "`figure6_points.csv`: true pose, aligned point and raw embedding per point and "
            "panel; `figure6_errors.csv`: the error per seed.",
        ],
    )
