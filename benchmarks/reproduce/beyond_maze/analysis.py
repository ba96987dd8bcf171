"""beyond-maze's analysis: the claim, the verdicts declared before any run, the tables, notes."""

from __future__ import annotations

from typing import Any

import numpy as np

from smembed.benchmarks.common.tables import markdown_table, mean_sd
from smembed.benchmarks.reproduce._maze import Maze
from smembed.benchmarks.reproduce.config import ReproduceConfig, Summary

CLAIM = (
    "Not in the paper, but its idea beyond its own worlds: on a continuous-control maze, the "
    "force sequences of a competent controller, compared by DTW, recover the maze's geometry, "
    "and the map bends around the walls as Figure 2's barrier does."
)
ALGOS = ("sac", "td3", "ppo")
#: ``--quick``'s budget (timesteps) for every learner; a full run takes the hyperparameter
#: file's ``n_timesteps`` for the env id.
QUICK_BUDGET = 300
#: ``--quick`` only: learning starts within the tiny budget, PPO's rollout fits it.
QUICK_HYPERPARAMS: dict[str, dict[str, Any]] = {
    "sac": {"learning_starts": 100},
    "td3": {"learning_starts": 100},
    "ppo": {"n_steps": 64, "batch_size": 64},
}
#: Checkpoints of a learner's training (besides the start and the end), fewer than the
#: library's :data:`~smembed.embedding.callback.N_CHECKPOINTS`: a maze checkpoint measures
#: hundreds of long continuous-control rollouts.
LEARNER_CHECKPOINTS = 2
#: Declared before any run: the oracle recovers the maze when 1 - E_oracle / E_random reaches it.
RECOVERS_SCALE = 0.5
#: The day the verdicts against the null models were declared, before any run with them.
DECLARED = "2026-12-23"
#: Pose echoes (:class:`~smembed.embedding.nulls.PoseEchoPolicy`) per seed, draw ``d`` seeded
#: ``1000 * seed + d`` (``results/null-models/``'s seeds).
ECHO_DRAWS = 3
#: The declared verdicts, as the summary states them (the package docstring): the name, then
#: the criterion, in a sentence after the outcomes (the README shows the first sentence).
VERDICT_TEXT = {
    "recovers vs nulls": (
        "Recovers the maze better than any null model",
        "in every seed, the oracle and every learner competent at its end (success >= "
        "{competence:g}) are below the strongest null (each learner's untrained policy and "
        "{echoes} pose echoes, on the same starts)",
    ),
    "recovers vs random": (
        "better than the random walk",
        "the oracle is below the random walk in every seed and 1 - E/E_random >= {scale:g} "
        "(declared before)",
    ),
    "walls vs nulls": (
        "Follows the walls better than any null model",
        "in every seed, the oracle's map is closer to the geodesic layout than to the true "
        "positions, and closer to it than every null model's",
    ),
}
#: Said where a null model is at or below the oracle (no "recovers the maze" drawn there).
CANNOT_CREDIT = (
    "A null model embeds the maze at least as well as the oracle ({where}): "
    "on this world the measure cannot credit knowledge of the maze, and no 'recovers the maze' "
    "is drawn from it."
)
#: A learner's success rate at which it counts as competent (the suite's threshold).
COMPETENCE = 0.9
REFERENCES = ("oracle", "random walk")
#: The null models' names: each learner's untrained policy, then the pose echoes.
UNTRAINED = tuple(f"untrained {a}" for a in ALGOS)
ECHOES = tuple(f"pose echo {d}" for d in range(ECHO_DRAWS))
MEASURES = {"procrustes_error": "paper's error", "graded_error": "graded error"}


def is_null(policy: str) -> bool:
    """Whether ``policy`` names a null model (an untrained learner or a pose echo)."""
    return policy.startswith(("untrained ", "pose echo "))


def kind_of(policy: str) -> str:
    """Return ``reference``, ``null`` or ``learner``: ``beyond-maze.csv``'s ``kind``."""
    return "reference" if policy in REFERENCES else "null" if is_null(policy) else "learner"


def _mean(rows: list[dict[str, Any]], who: str, key: str) -> float:
    vals = [r[key] for r in rows if r["policy"] == who and r[key] is not None]
    return float(np.mean(vals)) if vals else float("nan")


def _value(rows: list[dict[str, Any]], who: str, seed: int, key: str) -> float | None:
    """Return the ``key`` of ``who`` on ``seed`` (None when it is not measured)."""
    vals = [r[key] for r in rows if r["policy"] == who and r["seed"] == seed]
    return None if not vals or vals[0] is None else float(vals[0])


def against_nulls(rows: list[dict[str, Any]], key: str) -> list[dict[str, Any]]:
    """Per seed, the knowers against the strongest null by ``key`` (the declared comparison).

    The knowers are the oracle and every learner whose final success rate is at least
    :data:`COMPETENCE`; the strongest null is the null model (:func:`is_null`) with the lowest
    ``key`` on that seed. A row per seed with an oracle: ``seed``, ``oracle``, ``worst``
    (the highest knower's error) and ``worst_who``, ``null`` and ``null_who`` (None when no
    null was measured), ``margin`` (``null - worst``), ``oracle_below`` (the oracle below the
    null) and ``held`` (every knower below it).
    """
    out = []
    for seed in sorted({r["seed"] for r in rows if r["policy"] == "oracle"}):
        mine = [r for r in rows if r["seed"] == seed and r[key] is not None]
        knowers = [
            r for r in mine
            if r["policy"] == "oracle"
            or (r["policy"] in ALGOS and (r.get("success_rate") or 0) >= COMPETENCE)
        ]  # fmt: skip
        nulls = [r for r in mine if is_null(r["policy"])]
        oracle = _value(rows, "oracle", seed, key)
        if not knowers or oracle is None:
            continue
        worst = max(knowers, key=lambda r: r[key])
        best = min(nulls, key=lambda r: r[key]) if nulls else None
        null = None if best is None else float(best[key])
        out.append(
            {
                "seed": seed, "oracle": oracle, "worst": float(worst[key]),
                "worst_who": worst["policy"], "null": null,
                "null_who": None if best is None else best["policy"],
                "margin": None if null is None else null - float(worst[key]),
                "oracle_below": null is not None and oracle < null,
                "held": null is not None and float(worst[key]) < null,
            }
        )  # fmt: skip
    return out


def verdicts(rows: list[dict[str, Any]]) -> dict[str, bool]:
    """Compute the declared verdicts (the package docstring) from the per-seed rows.

    Keys: ``recovers vs nulls (<measure>)``, ``recovers (<measure>)`` (against the random walk),
    for the paper's ``procrustes_error`` and the ``graded_error``; ``follows the walls vs
    nulls`` and ``follows the walls`` (its first half alone, the verdict until 2026-12-23).
    """
    out = {}
    for key in MEASURES:
        seeds = against_nulls(rows, key)
        out[f"recovers vs nulls ({key})"] = bool(seeds) and all(s["held"] for s in seeds)
        by_seed = {
            r["seed"]: r[key] for r in rows if r["policy"] == "oracle" and r[key] is not None
        }
        walk = {
            r["seed"]: r[key] for r in rows if r["policy"] == "random walk" and r[key] is not None
        }
        common = sorted(by_seed.keys() & walk.keys())
        below = bool(common) and all(by_seed[s] < walk[s] for s in common)
        scale = (
            1 - np.mean([by_seed[s] for s in common]) / np.mean([walk[s] for s in common])
            if common
            else float("nan")
        )
        out[f"recovers ({key})"] = below and bool(scale >= RECOVERS_SCALE)
    oracle = [r for r in rows if r["policy"] == "oracle"]
    out["follows the walls"] = bool(oracle) and all(
        r["error_vs_geodesic"] < r["procrustes_error"] for r in oracle
    )
    below_nulls = []
    for r in oracle:
        nulls = [
            n["error_vs_geodesic"] for n in rows
            if is_null(n["policy"]) and n["seed"] == r["seed"]
            and n["error_vs_geodesic"] is not None
        ]  # fmt: skip
        below_nulls.append(bool(nulls) and r["error_vs_geodesic"] < min(nulls))
    out["follows the walls vs nulls"] = out["follows the walls"] and all(below_nulls)
    return out


def _strongest_null(rows: list[dict[str, Any]], key: str) -> float:
    """Return the mean over seeds of each seed's strongest null's ``key`` (nan: no null)."""
    vals = [s["null"] for s in against_nulls(rows, key) if s["null"] is not None]
    return float(np.mean(vals)) if vals else float("nan")


def _groups(rows: list[dict[str, Any]]) -> list[tuple[str, list[dict[str, Any]]]]:
    """Return the table's lines: references, untrained learners, the echoes pooled, learners."""
    out = []
    for who in (*REFERENCES, *UNTRAINED, "pose echo", *ALGOS):
        if who == "pose echo":
            mine = [r for r in rows if r["policy"].startswith("pose echo ")]
            draws = len({r["policy"] for r in mine})
            label = f"pose echo ({draws} draw{'s' * (draws != 1)})"
        else:
            mine = [r for r in rows if r["policy"] == who]
            label = who
        if mine:
            out.append((label, mine))
    return out


def _results_table(rows: list[dict[str, Any]], budgets: dict[str, int]) -> str:
    """Return the summary's table: a line per policy, the mean ± sd over its seeds (and draws)."""
    table_rows = []
    walk_mean = _mean(rows, "random walk", "procrustes_error")
    null_mean = _strongest_null(rows, "procrustes_error")
    for label, mine in _groups(rows):

        def ms(key: str, mine: list[dict[str, Any]] = mine) -> str:
            vals = [float(r[key]) for r in mine if r[key] is not None]
            return mean_sd(vals) if vals else "-"

        errors = [float(r["procrustes_error"]) for r in mine if r["procrustes_error"] is not None]
        mean = float(np.mean(errors)) if errors else float("nan")
        who = mine[0]["policy"]
        learner = who in ALGOS
        competent = sum(r["competent_at"] is not None for r in mine) if learner else 0
        table_rows.append(
            [
                f"{who.upper()} ({budgets[who]:,} steps)" if learner else _label(label),
                ms("success_rate"),
                ms("procrustes_error"),
                f"{1 - mean / walk_mean:.2f}",
                f"{1 - mean / null_mean:.2f}",
                ms("graded_error"),
                ms("error_vs_geodesic"),
                ms("spearman_geodesic"),
                ms("spearman_euclidean"),
                f"{competent}/{len(mine)}" if learner else "-",
            ]
        )
    return markdown_table(
        [
            "policy", "success", "error (paper's)", "1 - E/E_random", "1 - E/E_null",
            "graded error", "error vs geodesic layout", "rho geodesic", "rho straight-line",
            f"competent (success >= {COMPETENCE:g})",
        ],
        table_rows,
    )  # fmt: skip


def _label(name: str) -> str:
    """``untrained SAC`` for ``untrained sac``; other names as they are."""
    if name.startswith("untrained "):
        return f"untrained {name.split(' ', 1)[1].upper()}"
    return name


def _seeds_table(rows: list[dict[str, Any]]) -> str:
    """Return the per-seed table: the oracle, the worst knower and the strongest null."""
    lines = []
    for key, what in MEASURES.items():
        for s in against_nulls(rows, key):
            null = "-" if s["null"] is None else f"{s['null']:.3f} ({_label(s['null_who'])})"
            worst = s["worst_who"].upper() if s["worst_who"] in ALGOS else s["worst_who"]
            lines.append(
                [
                    what, str(s["seed"]), f"{s['oracle']:.3f}", f"{s['worst']:.3f} ({worst})",
                    null, "-" if s["margin"] is None else f"{s['margin']:+.3f}",
                    "yes" if s["held"] else "no",
                ]
            )  # fmt: skip
    return markdown_table(
        [
            "measure", "seed", "oracle", "worst knower", "strongest null",
            "margin (null - worst knower)", "every knower below the null",
        ],
        lines,
    )  # fmt: skip


def _verdict(rows: list[dict[str, Any]]) -> str:
    """Return the summary's verdict: the outcomes, the declared criteria, a null at the oracle."""
    v = verdicts(rows)
    said = {True: "yes", False: "no"}
    fmt = {"echoes": ECHO_DRAWS, "scale": RECOVERS_SCALE, "competence": COMPETENCE}
    name = {k: t[0] for k, t in VERDICT_TEXT.items()}
    rule = {k: t[1].format(**fmt) for k, t in VERDICT_TEXT.items()}
    parts = [
        f"{name['recovers vs nulls']}: paper's error "
        f"{said[v['recovers vs nulls (procrustes_error)']]}, graded "
        f"{said[v['recovers vs nulls (graded_error)']]}; {name['recovers vs random']}: paper's "
        f"error {said[v['recovers (procrustes_error)']]}, graded "
        f"{said[v['recovers (graded_error)']]}.",
        f"{name['walls vs nulls']}: {said[v['follows the walls vs nulls']]} (closer to the "
        f"geodesic layout than to the true positions: {said[v['follows the walls']]}).",
        f"Declared on {DECLARED}, before any run with the null models: "
        f"{name['recovers vs nulls'].lower()} if, {rule['recovers vs nulls']}; "
        f"{name['recovers vs random']} if {rule['recovers vs random']}; "
        f"{name['walls vs nulls'].lower()} if, {rule['walls vs nulls']}.",
    ]
    where = []
    for key, what in MEASURES.items():
        seeds = against_nulls(rows, key)
        k = sum(not s["oracle_below"] for s in seeds)
        if k:
            where.append(f"in {k}/{len(seeds)} seed(s) by the {what}")
    if where:
        parts.append(CANNOT_CREDIT.format(where=", ".join(where)))
    return " ".join(parts)


def _summary(
    rows: list[dict[str, Any]],
    checkpoints: list[dict[str, Any]],
    speed: list[dict[str, Any]],
    config: ReproduceConfig,
    maze: Maze,
    budgets: dict[str, int],
    n_starts: int,
) -> Summary:
    table = _results_table(rows, budgets)
    speed_table = markdown_table(
        ["rollout", "steps", "measurement steps/s", "plain env steps/s", "gap"],
        [
            [r["rollout"], f"{r['steps']:,}", f"{r['ours_steps_per_s']:,.0f}",
             f"{r['plain_steps_per_s']:,.0f}", f"{r['gap']:.2f}x"]
            for r in speed
        ],
    )  # fmt: skip
    verdict = _verdict(rows)
    notes = [
        f"World: {maze.label}"
        + (
            f"; goal cell {tuple(maze.env_kwargs['goal_cell'])}, step limit "
            f"{maze.env_kwargs['time_limit']}."
            if maze.env_kwargs
            else "."
        ),
        _budget_note(maze, budgets, config.quick),
        f"{config.seeds} seed(s); {n_starts} starts per seed (uniform over the free cells, "
        "at rest), the same for every policy of a seed; learners measured at "
        f"{LEARNER_CHECKPOINTS} evenly spaced checkpoints plus the start and the end.",
        "Null models (issue 33, `results/null-models/`): each learner's untrained policy (its "
        f"checkpoint 0, the network before any update) and {ECHO_DRAWS} pose echoes "
        "(`embedding.nulls.PoseEchoPolicy`, draw d of seed s seeded 1000 s + d), on the same "
        "starts; the strongest null of a seed is the one with the lowest error there. "
        "`1 - E/E_null` is anchored at the seeds' strongest nulls by the paper's error (mean "
        "over seeds), `1 - E/E_random` at the random walk (the scale's anchor, not a null). "
        "The second table compares, per seed, the knowers (the oracle and every learner whose "
        f"final success is >= {COMPETENCE:g}) with the strongest null.",
        "Learners that did not reach the competence threshold within their budget are counted "
        "in the last column, not hidden: their geometry is that of a policy that does not yet "
        "reach the goal.",
        "Rollout speed, timed inside this run (the machine's load included; `smembed bench maze` "
        "is the benchmark of record):\n\n" + speed_table,
    ]
    return Summary(
        title=f"Beyond the paper: PointMaze {_short(maze)} (gymnasium-robotics, MuJoCo)",
        claim=CLAIM,
        verdict=verdict,
        tables=[table, _seeds_table(rows)],
        figures=["beyond-maze.png"],
        notes=notes,
    )


def _short(maze: Maze) -> str:
    """Name the maze for the title: ``UMaze``, ``Medium`` or the made-up maze's."""
    return {"umaze": "UMaze", "medium": "Medium"}.get(maze.name, f"{maze.name} (made up)")


def _budget_note(maze: Maze, budgets: dict[str, int], quick: bool) -> str:
    """Say each learner's budget as run and where it came from."""
    ran = ", ".join(f"{a.upper()} {budgets[a]:,}" for a in ALGOS if a in budgets)
    if quick:
        return f"Learner budgets as run: {ran} timesteps (`--quick`, with {QUICK_HYPERPARAMS})."
    files = ", ".join(f"`benchmarks/hyperparams/{a}.yml`" for a in ALGOS)
    return (
        f"Learner budgets as run: {ran} timesteps: `n_timesteps` of the entry for "
        f"{maze.env_id} in {files} (the geometry suite's budgets), with that entry's "
        "hyperparameters."
    )
