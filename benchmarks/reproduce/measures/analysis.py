"""The measures experiment's analysis: the claim, the criterion, the judgement and the tables."""

from __future__ import annotations

from typing import Any

import numpy as np

from smembed.benchmarks.common.tables import markdown_table, mean_sd
from smembed.benchmarks.reproduce.config import Summary

CLAIM = (
    "Not in the paper: a trajectory distance whose Procrustes error falls steadily as the policy "
    "improves, also while some starts still fail, and does not alias run-length variants."
)
ALGOS = ("lspi", "dqn", "ppo", "a2c")
RHO_FAILING, RHO_ALL = -0.6, -0.8
CRITERION = (
    "Declared before any result was seen. Over the checkpoints of LSPI, DQN, PPO and A2C on "
    "every layout and seed: for each layout, Spearman's rho between optimality (SPL) and the "
    "candidate's Procrustes error over the pooled checkpoints (all algorithms and seeds) where "
    f"some start fails, and over all checkpoints; the candidate meets the criterion when the "
    f"mean over layouts is <= {RHO_FAILING} (some start fails) and <= {RHO_ALL} (all), and its "
    "mean error at the final checkpoints on the `open` layout is no higher than that of the "
    "paper's DTW on the same trajectories. Admissible: the candidates use the action sequences "
    "(motor vectors) and whether each reached the goal, nothing else."
)


def _rho(q: np.ndarray, e: np.ndarray) -> float | None:
    from scipy.stats import spearmanr

    if len(q) < 3 or np.ptp(q) == 0 or np.ptp(e) == 0:
        return None
    return float(spearmanr(q, e).statistic)


def judge(scored: list[dict[str, Any]], candidates: list[str]) -> list[dict[str, Any]]:
    """Compute the criterion's numbers per candidate (:data:`CRITERION`)."""
    layouts = list(dict.fromkeys(r["layout"] for r in scored))
    finals = _finals(scored)
    reference = "open" if "open" in layouts else layouts[0]
    out = []
    for name in candidates:
        col = f"error:{name}"
        per_fail: dict[str, float | None] = {}
        per_all: dict[str, float | None] = {}
        for layout in layouts:
            mine = [r for r in scored if r["layout"] == layout]
            failing = [r for r in mine if r["coverage"] < 1]
            per_fail[layout] = _rho(
                np.array([r["optimality"] for r in failing]), np.array([r[col] for r in failing])
            )
            per_all[layout] = _rho(
                np.array([r["optimality"] for r in mine]), np.array([r[col] for r in mine])
            )
        fail = [v for v in per_fail.values() if v is not None]
        all_ = [v for v in per_all.values() if v is not None]
        final = [r[col] for r in finals if r["layout"] == reference]
        out.append(
            {
                "candidate": name,
                "rho_failing": float(np.mean(fail)) if fail else None,
                "rho_all": float(np.mean(all_)) if all_ else None,
                **{f"rho_failing:{k}": v for k, v in per_fail.items()},
                **{f"rho_all:{k}": v for k, v in per_all.items()},
                "final_error_reference": float(np.mean(final)),
                "final_aliased_share": float(np.mean([r[f"aliased:{name}"] for r in finals])),
                "reference_layout": reference,
                "n_failing_checkpoints": sum(r["coverage"] < 1 for r in scored),
                "n_checkpoints": len(scored),
            }
        )
    dtw_final = next(r["final_error_reference"] for r in out if r["candidate"] == "dtw")
    for r in out:
        r["held"] = bool(
            r["rho_failing"] is not None
            and r["rho_all"] is not None
            and r["rho_failing"] <= RHO_FAILING
            and r["rho_all"] <= RHO_ALL
            and r["final_error_reference"] <= dtw_final + 1e-12
        )
    return out


def _finals(scored: list[dict[str, Any]]) -> list[dict[str, Any]]:
    last: dict[tuple[str, str, int], dict[str, Any]] = {}
    for r in scored:
        last[r["layout"], r["algo"], r["seed"]] = r  # rows are in checkpoint order
    return list(last.values())


def _summary(
    scored: list[dict[str, Any]],
    verdicts: list[dict[str, Any]],
    budget: dict[str, Any],
    graded: str,
) -> Summary:
    layouts = list(dict.fromkeys(r["layout"] for r in scored))
    return Summary(
        title="Measures: which trajectory distance grades policies (GridWorld-v0)",
        claim=CLAIM,
        verdict=_verdict(verdicts, graded),
        tables=[_candidates_table(verdicts, layouts, graded), _quality_table(scored)],
        figures=["measures.png"],
        notes=_notes(layouts, budget),
    )


def _fmt(x: float | None) -> str:
    return "-" if x is None else f"{x:+.2f}"


def _candidates_table(verdicts: list[dict[str, Any]], layouts: list[str], graded: str) -> str:
    """Tabulate each candidate's rank correlations, final error and whether it met the criterion."""
    g = next(v for v in verdicts if v["candidate"] == graded)
    fmt = _fmt
    return markdown_table(
        ["candidate", "rho, some start fails (mean over layouts)", "rho, all checkpoints",
         *(f"rho fails / all: {x}" for x in layouts),
         f"final error ({g['reference_layout']})", "final aliased share", "criterion"],
        [
            [v["candidate"] + (" (paper)" if v["candidate"] == "dtw" else "")
             + (" **graded**" if v["candidate"] == graded else ""),
             fmt(v["rho_failing"]), fmt(v["rho_all"]),
             *(f"{fmt(v[f'rho_failing:{x}'])} / {fmt(v[f'rho_all:{x}'])}" for x in layouts),
             v["final_error_reference"], v["final_aliased_share"],
             "met" if v["held"] else "not met"]
            for v in sorted(verdicts, key=lambda v: (v["rho_failing"] or 0.0))
        ],
    )  # fmt: skip


def _verdict(verdicts: list[dict[str, Any]], graded: str) -> str:
    """Say which candidates met the criterion, then the shipped graded distance against DTW."""
    met = [v["candidate"] for v in verdicts if v["held"]]
    by_name = {v["candidate"]: v for v in verdicts}
    g, d = by_name[graded], by_name["dtw"]
    fmt = _fmt
    if met:
        head = (
            f"the criterion was met by {len(met)} of {len(verdicts)} candidates ({', '.join(met)})"
        )
    else:
        best = min(verdicts, key=lambda v: v["rho_failing"] or 0.0)
        head = (
            f"no candidate met the criterion; the closest on the failing checkpoints is "
            f"{best['candidate']} (rho {fmt(best['rho_failing'])} where some start fails, "
            f"{fmt(best['rho_all'])} over all)"
        )
    return (
        f"{head}. The shipped graded distance `{graded}` has rho {fmt(g['rho_failing'])} where "
        f"some start fails and {fmt(g['rho_all'])} over all checkpoints (the paper's DTW: "
        f"{fmt(d['rho_failing'])} and {fmt(d['rho_all'])}), final error on "
        f"{g['reference_layout']} {g['final_error_reference']:.3f} against DTW's "
        f"{d['final_error_reference']:.3f}, and aliases {g['final_aliased_share']:.3f} of the "
        f"final pairs against DTW's {d['final_aliased_share']:.3f}."
    )


def _quality_table(scored: list[dict[str, Any]]) -> str:
    """Tabulate each algorithm's checkpoints and final quality."""
    finals = _finals(scored)
    return markdown_table(
        ["algorithm", "checkpoints", "where some start fails", "final optimality",
         "final coverage"],
        [
            [a.upper(), sum(r["algo"] == a for r in scored),
             sum(r["algo"] == a and r["coverage"] < 1 for r in scored),
             mean_sd([r["optimality"] for r in finals if r["algo"] == a]),
             mean_sd([r["coverage"] for r in finals if r["algo"] == a])]
            for a in ALGOS
        ],
    )  # fmt: skip


def _notes(layouts: list[str], budget: dict[str, Any]) -> list[str]:
    """Say the criterion, the layouts and budgets, and what the candidates are."""
    return [
        f"Criterion: {CRITERION}",
        f"Layouts: {', '.join(layouts)}; {budget['n_starts']} starts per layout (drawn once, "
        "the same for every algorithm, seed and candidate); trajectories capped at the env's "
        "100 steps. LSPI: `lspi.yml` with "
        f"{budget['lspi_samples']} samples, a checkpoint per policy iteration. DQN, PPO, A2C: "
        f"their `GridWorld-v0` entries with {budget['n_timesteps']} timesteps (cut to fit the "
        f"budget), {budget['n_checkpoints']} evenly spaced checkpoints plus the first and the "
        "final policy. Checkpoints are collected once and cached (`cache/`); every candidate "
        "is scored on the same trajectories.",
        "Candidates: every entry of `embedding.distances.DISTANCES`; `-cut` cuts a trajectory "
        "that did not reach the goal after its first full cycle (a deterministic policy that "
        "has not arrived repeats a cycle until the cap). `docs/measures.md` defines each one.",
    ]
