"""Table I's analysis: the claim, the method groups, the verdict, the table and the notes."""

from __future__ import annotations

from typing import Any

from smembed.benchmarks.common.tables import markdown_table, mean_sd, spearman
from smembed.benchmarks.reproduce import _eye
from smembed.benchmarks.reproduce._eye import EyeWork
from smembed.benchmarks.reproduce.config import ReproduceConfig, Summary

CLAIM = (
    "As the mean trajectory score rises, the Procrustes error falls; MDS on sensor distances has "
    "the highest error and the ballistic embedding the lowest."
)
#: Method sets of the rank correlations (``table1_spearman.csv``); the verdict judges the
#: ordering within ``MULTI_STEP`` and ``ONE_JUMP`` only (:func:`_verdict` says why).
MIXED, MULTI_STEP, ONE_JUMP = "the paper's scored methods", "multi-step (16 moves)", "one jump"


def _group(name: str) -> str:
    if name in _eye.BY_CONSTRUCTION:
        return "by construction"
    return "paper" if name in _eye.PAPER_METHODS else "extra"


def _order(signs: list[float]) -> str:
    """Say whether the ordering held, from one sign per action type (-1.0: it held there)."""
    if not signs:
        return "undefined"
    if all(v == -1.0 for v in signs):
        return "held"
    if any(v < 0 for v in signs):
        return "held only partly"
    return "did not hold"


def _verdict(agg: list[dict[str, Any]], rows: list[dict[str, Any]], n_seeds: int) -> str:
    """Judge the claim from comparisons whose outcome was not fixed in advance.

    The ordering is judged within each action type only (:func:`_within_action_type`): a jump
    scores its final reward (about 0.96) and a 16-move trajectory ``0.9^(moves - 1)`` times it
    (0.3-0.6), so across the two the one-jump method ranks first on score whatever its error,
    and a rank correlation that mixes them (the paper's four scored methods) is reported but
    is no evidence. Never ``BY_CONSTRUCTION`` rows.
    """
    by = {a["method"]: a for a in agg}
    paper = [by[m] for m in _eye.PAPER_METHODS]
    errors = {a["method"]: a["procrustes_error_mean"] for a in paper}
    worst, best = max(errors, key=errors.__getitem__), min(errors, key=errors.__getitem__)
    sets = {w["set"]: w for w in _within_action_type(agg)}
    multi, jump, mixed = sets[MULTI_STEP], sets[ONE_JUMP], sets[MIXED]
    signs = []
    if multi["spearman"] is not None:
        signs.append(multi["spearman"])
        multi_text = f"{MULTI_STEP}: Spearman {multi['spearman']:.2f} over {multi['n_methods']}"
    else:
        multi_text = f"{MULTI_STEP}: undefined over {multi['n_methods']}"
    pair = [by[m] for m in jump["methods"].split("; ") if m]
    if len(pair) == 2:
        hi, lo = sorted(pair, key=lambda a: a["mean_score_mean"], reverse=True)
        agrees = hi["procrustes_error_mean"] < lo["procrustes_error_mean"]
        signs.append(-1.0 if agrees else 1.0)
        jump_text = (
            f"{ONE_JUMP}: {hi['method']} scores higher than {lo['method']} "
            f"({hi['mean_score_mean']:.3f} vs {lo['mean_score_mean']:.3f}) and has the "
            f"{'lower' if agrees else 'higher'} error ({hi['procrustes_error_mean']:.3f} vs "
            f"{lo['procrustes_error_mean']:.3f})"
        )
    else:
        jump_text = f"{ONE_JUMP}: {len(pair)} methods, no comparison"
    order = _order(signs)
    ball = _eye.BALLISTIC_OTHER
    parts = [
        f"Ordering within each action type {order} ({multi_text}; {jump_text})",
        f"sensor MDS {'has' if worst == _eye.SENSOR_MDS else 'does not have'} the highest mean "
        f"error ({errors[_eye.SENSOR_MDS]:.3f}; highest in "
        f"{_per_seed_extreme(rows, _eye.SENSOR_MDS, max)}/{n_seeds} seeds)",
        f"the ballistic policy fit on other starts {'has' if best == ball else 'does not have'} "
        f"the lowest ({errors[ball]:.3f}; lowest in {_per_seed_extreme(rows, ball, min)}/"
        f"{n_seeds} seeds; lowest: {best})",
    ]
    rho = mixed["spearman"]
    mixed_text = "undefined" if rho is None else f"{rho:.2f}"
    return (
        "; ".join(parts) + f". Not evidence: the Spearman over {mixed['set']} ({mixed_text} over "
        f"{mixed['n_methods']}) mixes the two score scales (a jump scores its final reward, "
        "about 0.96; a 16-move trajectory 0.9^(moves - 1) times it, 0.3-0.6), so the one-jump "
        "method ranks first on score whatever its error. Left out as true by construction: "
        f"{', '.join(_eye.BY_CONSTRUCTION)}."
    )


def _within_action_type(agg: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Rank correlations between mean score and mean error over sets of methods.

    Scores of one-jump and multi-step methods are on different scales (one jump pays the final
    reward undiscounted), so the extra methods are ranked within their action type.
    """
    scored = [
        a
        for a in agg
        if a["mean_score_mean"] is not None and a["method"] not in _eye.BY_CONSTRUCTION
    ]
    sets = {
        MIXED: [a for a in scored if a["method"] in _eye.PAPER_METHODS],
        MULTI_STEP: [a for a in scored if a["env"] == "RovingEye-v0"],
        ONE_JUMP: [a for a in scored if a["env"] == "RovingEyeBallistic-v0"],
        "all scored methods": scored,
    }
    out = []
    for name, members in sets.items():
        rho, n = spearman(
            [a["mean_score_mean"] for a in members], [a["procrustes_error_mean"] for a in members]
        )
        out.append(
            {
                "set": name,
                "n_methods": n,
                "spearman": rho,
                "methods": "; ".join(a["method"] for a in members),
            }
        )
    return out


def _per_seed_extreme(rows: list[dict[str, Any]], method: str, pick: Any) -> int:
    count = 0
    for seed in sorted({r["seed"] for r in rows}):
        mine = {
            r["method"]: r["procrustes_error"]
            for r in rows
            if r["seed"] == seed and r["method"] in _eye.PAPER_METHODS
        }
        if pick(mine, key=mine.__getitem__) == method:
            count += 1
    return count


def _table(agg: list[dict[str, Any]], rows: list[dict[str, Any]]) -> str:
    """Return Table I's markdown: per method of ``agg``, mean ± sd over the seeds' ``rows``."""

    def ms(method: str, key: str) -> str:
        return mean_sd([r[key] for r in rows if r["method"] == method])

    return markdown_table(
        [
            "method",
            "env",
            "mean score",
            "Procrustes error",
            "error, starts that reached the goal",
            "reached the goal",
        ],
        [
            [
                a["method"] + (" — *by construction*" if a["group"] == "by construction" else ""),
                a["env"],
                ms(a["method"], "mean_score"),
                ms(a["method"], "procrustes_error"),
                ms(a["method"], "error_reached"),
                ms(a["method"], "success_rate"),
            ]
            for a in agg
        ],
    )


def _summary(
    config: ReproduceConfig,
    work: EyeWork,
    agg: list[dict[str, Any]],
    rows: list[dict[str, Any]],
    figure: str,
) -> Summary:
    """Return Table I's summary: the table, the verdict and the notes on how it was measured."""
    table = _table(agg, rows)
    b = work.budget
    budgets = {r["method"]: r["timesteps"] for r in rows if r["group"] == "SB3"}
    trained = ", ".join(f"{m}: {t:,} timesteps" for m, t in budgets.items())
    notes = [
        f"Image: {work.world}. {b.n_starts} evaluation starts per seed, drawn with the seed "
        + (
            "uniformly in the largest region of attraction"
            if work.eval_starts == "region"
            else "among the largest region's pixels from which the gradient policy reaches the "
            "goal (`--eval-starts gradient-reachable`, a selection that favours it)"
        )
        + " (`evaluation_starts(n, rng)`), the same for every method; mean ± sd over seeds; "
        "'reached the goal' is each method's success over them.",
        f"*By construction* ({', '.join(_eye.BY_CONSTRUCTION)}): the jump learned on a start is "
        "goal - start, whose Procrustes error against the starts is 0 whatever the policy knows; "
        "the row is shown and left out of every ordering, rank correlation and verdict. The "
        "ballistic rows that count must generalise: fit on other starts, and PPO (ballistic).",
        f"Epsilon-gradient: epsilon 0.15, the best of {b.epsilon_samples} samples per start. "
        "Ballistic: `BallisticPolicy` (cross-entropy search over jumps, rewards only); "
        "'fit on these starts' learns a jump for each evaluation start (presumably the paper's "
        "protocol), 'fit on other starts' learns on as many other starts of the region and "
        "interpolates the jumps of the 5 nearest training eyes (pixel space).",
        f"SB3 agents: `smembed train` with `benchmarks/hyperparams/ppo.yml` ({trained}), "
        "measured at the end of training, deterministic actions; training took "
        f"{sum(r['seconds'] for r in rows if r['group'] == 'SB3'):.0f} s of this run.",
        "'error, starts that reached the goal' re-embeds the same DTW distances without the "
        "starts whose trajectory did not reach the goal (a diagnostic, not the paper's measure): "
        "a single failed 100-step trajectory among 100 starts can dominate classical MDS.",
        "Scores of one-jump methods are the final reward (one action); success there means "
        "landing within goal_radius (5 px).",
        "Rank correlations are over the methods' mean score and mean error (`table1_spearman.csv`"
        "). The ordering is judged within each action type only: across them the score scales "
        "differ (final reward for a jump, discounted for 16 moves), so the mixed correlations "
        "(the paper's scored methods, all scored methods) are listed there but are no evidence.",
        "`table1.csv`: one row per method (mean and sd over seeds); `table1_seeds.csv`: one row "
        "per method and seed.",
    ]
    return Summary(
        title=f"Table I: RovingEye-v0 on {work.world}, score and Procrustes error per method",
        claim=CLAIM,
        verdict=_verdict(agg, rows, config.seeds),
        tables=[table],
        figures=[figure],
        notes=notes,
    )
