"""`smembed reproduce beyond-maze` and `smembed bench maze` (the maze extra, which CI installs)."""

import csv

import numpy as np
import pytest

from smembed.benchmarks.cli import main as cli
from smembed.benchmarks.cli.readme import verdict_lead
from smembed.benchmarks.reproduce.beyond_maze import (
    ALGOS,
    CUSTOM_ID,
    DECLARED,
    ECHO_DRAWS,
    ECHOES,
    LEARNER_CHECKPOINTS,
    MAZES,
    MIN_TIME_LIMIT,
    REFERENCES,
    STEPS_PER_CELL,
    UNTRAINED,
    against_nulls,
    resolve_maze,
    verdicts,
)
from smembed.benchmarks.reproduce.beyond_maze.analysis import _verdict

#: A made-up maze: a ring of 8 cells around one wall, no border written (it is added).
RING = ["G..", ".#.", "..."]


def _rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def _layout(tmp_path, rows, name="ring"):
    path = tmp_path / f"{name}.txt"
    path.write_text("\n".join(rows) + "\n")
    return str(path)


def test_a_made_up_maze_becomes_a_maze_map_with_a_border(tmp_path):
    maze = resolve_maze(_layout(tmp_path, RING))
    assert (maze.name, maze.env_id) == ("ring", CUSTOM_ID)
    assert maze.env_kwargs["maze_map"] == [
        [1, 1, 1, 1, 1],
        [1, 0, 0, 0, 1],
        [1, 0, 1, 0, 1],
        [1, 0, 0, 0, 1],
        [1, 1, 1, 1, 1],
    ]
    assert maze.env_kwargs["goal_cell"] == (1, 1)  # the G, moved by the border
    assert maze.env_kwargs["time_limit"] == MIN_TIME_LIMIT  # farthest cell 4 moves away
    assert "ring" in maze.label and CUSTOM_ID in maze.label


def test_a_framed_maze_keeps_its_frame_and_a_long_one_gets_more_steps(tmp_path):
    rows = ["#######", "#G....#", "#####.#", "#.....#", "#.#####", "#.....#", "#######"]
    maze = resolve_maze(_layout(tmp_path, rows, "s"))
    grid = np.array(maze.env_kwargs["maze_map"])
    assert grid.shape == (7, 7) and grid.tolist() == [[int(c == "#") for c in r] for r in rows]
    assert maze.env_kwargs["goal_cell"] == (1, 1)
    # the far end of the S is 16 cells from the goal
    assert maze.env_kwargs["time_limit"] == STEPS_PER_CELL * 17 > MIN_TIME_LIMIT
    assert maze.make().unwrapped.max_steps == STEPS_PER_CELL * 17  # where the rollouts cap


def test_named_mazes_are_the_recipe_ids():
    assert resolve_maze(None) == resolve_maze("umaze")
    assert resolve_maze(None).env_id == MAZES["umaze"] == "SensorimotorPointMaze-UMaze-v3"
    medium = resolve_maze("medium")
    assert (medium.env_id, medium.env_kwargs) == ("SensorimotorPointMaze-Medium-v3", {})


def test_the_oracle_and_the_geodesic_reference_work_on_a_made_up_maze(tmp_path):
    from smembed.benchmarks.reproduce.beyond_maze.run import _reference, geodesic_reference

    env = resolve_maze(_layout(tmp_path, RING)).make()
    assert env.unwrapped.max_steps == MIN_TIME_LIMIT
    starts = env.unwrapped.evaluation_starts(8, rng=np.random.default_rng(0))
    cells = env.unwrapped.env.cell_of(starts)
    assert not np.any((cells == (2, 2)).all(axis=1))  # never in the ring's middle wall
    geo = geodesic_reference(env, starts)
    # around the wall: no shorter than the straight line, and longer for some pair
    assert np.all(geo["distances"] >= geo["euclidean"] - 1e-9)
    assert np.max(geo["distances"] - geo["euclidean"]) > 0.5
    report = _reference(env, "oracle", starts, seed=0)
    assert report.success_rate == 1.0


@pytest.mark.parametrize("layout", ["umaze", "medium", "ring"])
def test_the_learners_budgets_are_the_hyperparameter_files(tmp_path, layout):
    from smembed.benchmarks.reproduce.beyond_maze import QUICK_BUDGET, learner_config
    from smembed.benchmarks.train import load_hyperparams

    maze = resolve_maze(_layout(tmp_path, RING) if layout == "ring" else layout)
    for algo in ALGOS:
        entry = load_hyperparams(algo, maze.env_id)  # the file as it is now
        config, budget = learner_config(algo, 0, maze, False, None, str(tmp_path))
        assert budget == entry["n_timesteps"] and config.hyperparams == {}
        assert config.env == maze.env_id and config.env_kwargs == maze.env_kwargs
        n_envs = entry.get("n_envs", 1)
        per = n_envs * LEARNER_CHECKPOINTS
        assert config.eval_freq * per <= budget < (config.eval_freq + 1) * per
        _, quick = learner_config(algo, 0, maze, True, None, str(tmp_path))
        assert quick == QUICK_BUDGET


BAD = {
    "no goal": ([".....", "....."], "exactly one goal 'G'; found 0"),
    "two goals": (["G...G", "....."], "exactly one goal 'G'; found 2"),
    "unknown character": (["G..x.", "....."], "unknown character 'x' at row 0, column 3"),
    "unreachable": (["G.#..", "..#.."], "every free cell must be able to reach the goal"),
    "one free cell": (["G##", "###"], "a free cell besides the goal"),
}


@pytest.mark.parametrize("rows, message", BAD.values(), ids=BAD.keys())
def test_a_bad_layout_is_a_one_line_error_naming_the_flag(tmp_path, rows, message):
    path = _layout(tmp_path, rows, "bad")
    with pytest.raises(ValueError, match="--layout") as e:
        resolve_maze(path)
    assert message in str(e.value) and "\n" not in str(e.value)
    out = tmp_path / "out"
    argv = ["reproduce", "beyond-maze", "--quick", "--layout", path, "--output", str(out)]
    assert cli(argv) == 2
    assert not out.exists()  # nothing written


def test_an_unknown_maze_name_lists_the_names(tmp_path, capsys):
    with pytest.raises(ValueError, match=r"--layout must be one of \['medium', 'umaze'\]"):
        resolve_maze("large")
    out = tmp_path / "out"
    assert cli(["reproduce", "beyond-maze", "--layout", "large", "--output", str(out)]) == 2
    assert "got 'large'" in capsys.readouterr().err and not out.exists()


@pytest.mark.slow
def test_beyond_maze_quick_on_a_made_up_maze(tmp_path):
    layout = _layout(tmp_path, RING)
    argv = ["reproduce", "beyond-maze", "--quick", "--seeds", "1", "--output", str(tmp_path)]
    assert cli([*argv, "--layout", layout, "--no-progress"]) == 0
    out = tmp_path / "beyond-maze--ring"
    world = resolve_maze(layout).label
    rows = _rows(out / "beyond-maze.csv")
    learners = [x for a in ALGOS for x in (a, f"untrained {a}")]
    assert [r["policy"] for r in rows] == [*REFERENCES, *ECHOES, *learners]
    assert {r["world"] for r in rows} == {world}
    kinds = {r["policy"]: r["kind"] for r in rows}
    assert {p for p, k in kinds.items() if k == "null"} == {*ECHOES, *UNTRAINED}
    assert {p for p, k in kinds.items() if k == "learner"} == set(ALGOS)
    oracle, walk = rows[0], rows[1]
    assert float(oracle["success_rate"]) == 1.0 > float(walk["success_rate"])
    assert float(oracle["procrustes_error"]) < float(walk["procrustes_error"])
    echoes = {float(r["procrustes_error"]) for r in rows if r["policy"] in ECHOES}
    assert len(echoes) == ECHO_DRAWS  # three different maps
    checkpoints = _rows(out / "beyond-maze_checkpoints.csv")
    steps = {r["policy"]: int(r["timesteps"]) for r in checkpoints}
    assert set(steps) == set(ALGOS) and min(steps.values()) >= 300  # every learner trained
    assert {r["world"] for r in checkpoints} == {world}
    by_name = {r["policy"]: r for r in rows}
    for algo in ALGOS:  # the untrained null is the learner's own checkpoint 0
        first = next(r for r in checkpoints if r["policy"] == algo and r["timesteps"] == "0")
        null = by_name[f"untrained {algo}"]
        assert null["timesteps"] == "0"
        for key in ("procrustes_error", "graded_error", "success_rate"):
            assert float(null[key]) == pytest.approx(float(first[key]), abs=1e-9), (algo, key)
    speed = _rows(out / "beyond-maze_speed.csv")
    assert [r["rollout"] for r in speed] == ["random walk", "waypoint oracle"]
    assert all(float(r["gap"]) > 0 for r in speed) and {r["world"] for r in speed} == {world}
    summary = (out / "summary.md").read_text()
    assert "Recovers the maze better than any null model: paper's error" in summary
    assert "; better than the random walk: paper's error" in summary
    assert "Follows the walls better than any null model: " in summary
    assert f"Declared on {DECLARED}, before any run with the null models: " in summary
    assert "| untrained SAC |" in summary and "| pose echo (3 draws) |" in summary
    assert "strongest null" in summary and "1 - E/E_null" in summary
    assert f"World: {world}; goal cell (1, 1), step limit {MIN_TIME_LIMIT}." in summary
    ppo = max(int(r["timesteps"]) for r in checkpoints if r["policy"] == "ppo")
    assert f"budgets as run: SAC 300, TD3 300, PPO {ppo:,} timesteps (`--quick`" in summary
    assert f"--layout {layout}" in summary  # the command regenerates this world
    assert (out / "beyond-maze.png").stat().st_size > 10_000


@pytest.mark.parametrize("layout", ["ring", "medium"])
def test_a_pose_echo_is_drawn_from_its_seed_and_draw(tmp_path, layout):
    from smembed.benchmarks.reproduce.beyond_maze.run import _reference

    env = resolve_maze(_layout(tmp_path, RING) if layout == "ring" else layout).make()
    starts = env.unwrapped.evaluation_starts(6, rng=np.random.default_rng(0))
    again = [_reference(env, "pose echo 1", starts, seed=0) for _ in range(2)]
    other = _reference(env, "pose echo 1", starts, seed=1)  # seeded 1001, not 1
    assert again[0].procrustes_error == again[1].procrustes_error != other.procrustes_error
    with pytest.raises(ValueError, match="who must be a reference or 'pose echo <d>'"):
        _reference(env, "echo", starts, seed=0)


def _row(policy, seed, error, graded, geodesic, success=1.0):
    return {
        "policy": policy, "seed": seed, "procrustes_error": error, "graded_error": graded,
        "error_vs_geodesic": geodesic, "success_rate": success,
    }  # fmt: skip


def test_the_declared_verdicts_follow_the_rules_and_can_fail():
    good = [
        _row("oracle", 0, 0.2, 0.2, 0.1), _row("random walk", 0, 0.9, 0.9, 0.9),
        _row("oracle", 1, 0.3, 0.5, 0.2), _row("random walk", 1, 0.8, 0.9, 0.8),
    ]  # fmt: skip
    # paper's: 1 - 0.25 / 0.85 = 0.71; graded: 1 - 0.35 / 0.9 = 0.61; geodesic below in both
    v = verdicts(good)
    assert v["recovers (procrustes_error)"] and v["recovers (graded_error)"]
    assert v["follows the walls"]
    # no null model measured: nothing to beat, so nothing is credited against the nulls
    assert not v["recovers vs nulls (procrustes_error)"] and not v["follows the walls vs nulls"]
    # Scale below 0.5 on the mean: not recovered, even though below the walk in every seed.
    weak = [_row("oracle", 0, 0.6, 0.6, 0.7), _row("random walk", 0, 0.9, 0.9, 0.9)]
    assert not verdicts(weak)["recovers (procrustes_error)"]
    assert not verdicts(weak)["follows the walls"]  # farther from the geodesic layout
    # One seed above the walk: not recovered, whatever the mean.
    split = [
        _row("oracle", 0, 0.1, 0.1, 0.1), _row("random walk", 0, 0.9, 0.9, 0.9),
        _row("oracle", 1, 0.8, 0.8, 0.1), _row("random walk", 1, 0.7, 0.7, 0.7),
    ]  # fmt: skip
    assert not verdicts(split)["recovers (procrustes_error)"]


def _world(oracle, nulls, learners=(), seed=0):
    """A seed's rows: the oracle, the walk, nulls ``(name, error, geodesic)``, learners."""
    rows = [_row("oracle", seed, *oracle), _row("random walk", seed, 0.9, 0.9, 0.9, 0.1)]
    rows += [_row(name, seed, e, e, g, 0.0) for name, e, g in nulls]
    rows += [_row(name, seed, e, e, e, success) for name, e, success in learners]
    return rows


def test_the_verdicts_against_the_nulls_hold_where_every_knower_is_below_every_null():
    # oracle 0.2, competent SAC 0.3, strongest null 0.4 (the echo), in both seeds
    nulls = [("untrained ppo", 0.5, 0.5), ("pose echo 0", 0.4, 0.4)]
    rows = _world((0.2, 0.2, 0.1), nulls, [("sac", 0.3, 0.95)])
    rows += _world((0.25, 0.25, 0.1), nulls, [("sac", 0.35, 1.0)], seed=1)
    v = verdicts(rows)
    assert v["recovers vs nulls (procrustes_error)"] and v["recovers vs nulls (graded_error)"]
    assert v["follows the walls vs nulls"] and v["follows the walls"]
    seeds = against_nulls(rows, "procrustes_error")
    assert [(s["worst_who"], s["null_who"]) for s in seeds] == [("sac", "pose echo 0")] * 2
    assert [round(s["margin"], 3) for s in seeds] == [0.1, 0.05]
    assert all(s["held"] and s["oracle_below"] for s in seeds)
    assert "cannot credit" not in _verdict(rows)
    # a learner that is not competent does not count as a knower
    slow = _world((0.2, 0.2, 0.1), nulls, [("td3", 0.8, 0.5)])
    assert verdicts(slow)["recovers vs nulls (procrustes_error)"]


def test_the_verdicts_against_the_nulls_fail_where_a_null_embeds_as_well():
    # seed 1: the untrained PPO (0.1) below the oracle (0.3): the issue-33 case
    ok = _world((0.2, 0.2, 0.1), [("untrained ppo", 0.5, 0.5)])
    echo = _world((0.3, 0.3, 0.1), [("untrained ppo", 0.1, 0.5)], seed=1)
    v = verdicts(ok + echo)
    assert not v["recovers vs nulls (procrustes_error)"]
    assert v["recovers (procrustes_error)"]  # still far below the random walk
    text = _verdict(ok + echo)
    # the README's line is the first sentence: the outcomes, short; the criteria follow
    assert verdict_lead(f"**Here:** {text}") == (
        "Recovers the maze better than any null model: paper's error no, graded no; better than "
        "the random walk: paper's error yes, graded yes"
    )
    assert (
        "as the oracle (in 1/2 seed(s) by the paper's error, in 1/2 seed(s) by the graded " in text
    )
    assert "cannot credit" in text
    # the oracle below the null, but a competent learner above it
    rows = _world((0.2, 0.2, 0.1), [("pose echo 1", 0.4, 0.4)], [("ppo", 0.45, 0.9)])
    seed = against_nulls(rows, "procrustes_error")[0]
    assert seed["oracle_below"] and not seed["held"] and seed["worst_who"] == "ppo"
    assert not verdicts(rows)["recovers vs nulls (procrustes_error)"]
    assert "cannot credit" not in _verdict(rows)  # the oracle itself is below every null
    # closer to the geodesic layout than to the positions, but a null closer still
    walls = _world((0.2, 0.2, 0.15), [("untrained sac", 0.5, 0.1)])
    assert verdicts(walls)["follows the walls"]
    assert not verdicts(walls)["follows the walls vs nulls"]


def test_bench_maze_prints_both_rates_and_the_verdict(capsys):
    assert cli(["bench", "maze", "--starts", "4", "--repeats", "1"]) == 0
    out = capsys.readouterr().out
    rows = [line.split("|") for line in out.splitlines() if line.startswith("| rollout, ")]
    assert [r[1].strip() for r in rows] == ["rollout, random walk", "rollout, waypoint oracle"]
    gaps = [float(r[5]) for r in rows]
    assert all(np.isfinite(gaps)) and min(gaps) > 0
    assert f"largest gap {max(gaps):.2f}x; target < 1.5x: " in out
    assert cli(["bench", "maze", "--starts", "2"]) == 2  # a usage error, before any timing
