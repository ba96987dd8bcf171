"""The measures experiment's figure: the error against optimality at every checkpoint."""

from __future__ import annotations

from typing import Any

from smembed.embedding.figures import DPI


def _figure(scored: list[dict[str, Any]], graded: str) -> Any:
    from matplotlib.figure import Figure

    fig = Figure(figsize=(10, 4), dpi=DPI)
    fig.subplots_adjust(left=0.07, right=0.98, bottom=0.13, top=0.85, wspace=0.25)
    axes = fig.subplots(1, 2, sharey=True)
    for ax, name in zip(axes, ("dtw", graded), strict=True):
        for fails, color, label in ((True, "tab:red", "some start fails"),
                                    (False, "tab:blue", "every start arrives")):  # fmt: skip
            mine = [r for r in scored if (r["coverage"] < 1) == fails]
            ax.scatter([r["optimality"] for r in mine], [r[f"error:{name}"] for r in mine],
                       s=8, alpha=0.5, color=color, label=label)  # fmt: skip
        ax.set_xlabel("optimality (SPL)")
        ax.set_title(f"{name}{' (the paper)' if name == 'dtw' else ' (graded)'}", fontsize="medium")
        ax.set_xlim(-0.03, 1.03)
    axes[0].set_ylabel("Procrustes error")
    axes[0].set_ylim(0, 1.05)
    axes[0].legend(fontsize="small")
    fig.suptitle(
        "Every checkpoint of LSPI, DQN, PPO and A2C on every layout and seed", fontsize="medium"
    )
    return fig
