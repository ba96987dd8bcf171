"""Each setting has one home (issue 32): no second copy of the schedule or of the start draw.

The checkpoint schedule, ``budget // (n_checkpoints * n_envs)``, is
:func:`smembed.embedding.callback.checkpoint_every`; the seeded start draw,
``evaluation_starts(n, rng=default_rng(seed))``, is :func:`smembed.embedding.protocol.draw_starts`.
The scans read the library's source (``envs``, ``agents``, ``embedding``, ``benchmarks``) as an
AST, so a copy is found however it is spaced or named:

- a schedule is a floor division (``//``) whose divisor mentions a checkpoint count or
  ``n_envs`` (a name, attribute or subscript key containing ``checkpoint`` or ``n_envs``);
- a start draw is a call of ``evaluation_starts`` that builds its generator with
  ``default_rng`` in its own arguments.

Each is allowed only in its home. ``.venv/bin/python tests/test_one_home.py`` lists the copies.
"""

from __future__ import annotations

import ast
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
FOLDERS = ("envs", "agents", "embedding", "benchmarks")
SCHEDULE_HOME = "embedding/callback.py::checkpoint_every"
DRAW_HOME = "embedding/protocol.py::draw_starts"


def _names(node: ast.AST) -> list[str]:
    """Every identifier in ``node``: names, attributes and string subscript keys."""
    out = []
    for sub in ast.walk(node):
        if isinstance(sub, ast.Name):
            out.append(sub.id)
        elif isinstance(sub, ast.Attribute):
            out.append(sub.attr)
        elif isinstance(sub, ast.Constant) and isinstance(sub.value, str):
            out.append(sub.value)
    return out


def _is_schedule(node: ast.AST) -> bool:
    if not (isinstance(node, ast.BinOp) and isinstance(node.op, ast.FloorDiv)):
        return False
    return any("checkpoint" in n.lower() or "n_envs" in n for n in _names(node.right))


def _is_draw(node: ast.AST) -> bool:
    if not isinstance(node, ast.Call):
        return False
    func = node.func
    name = func.attr if isinstance(func, ast.Attribute) else getattr(func, "id", "")
    if name != "evaluation_starts":
        return False
    args = [*node.args, *(k.value for k in node.keywords)]
    return any("default_rng" in _names(a) for a in args)


def _where(tree: ast.Module, path: str) -> dict[int, str]:
    """Line -> ``path::qualname`` of the innermost function holding it."""
    out: dict[int, str] = {}

    def visit(node: ast.AST, qual: str) -> None:
        for child in ast.iter_child_nodes(node):
            name = qual
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                name = f"{qual}.{child.name}" if qual else child.name
                for line in range(child.lineno, (child.end_lineno or child.lineno) + 1):
                    out[line] = f"{path}::{name}"
            visit(child, name)

    visit(tree, "")
    return out


def copies(root: Path = ROOT, folders: tuple[str, ...] = FOLDERS) -> dict[str, list[str]]:
    """Where the schedule and the draw are written: kind -> ``path:line (function)`` each."""
    found: dict[str, list[tuple[str, int, str]]] = {"schedule": [], "draw": []}
    for folder in folders:
        for file in sorted((root / folder).rglob("*.py")):
            path = file.relative_to(root).as_posix()
            tree = ast.parse(file.read_text(encoding="utf-8"))
            where = _where(tree, path)
            for node in ast.walk(tree):
                for kind, test, home in (
                    ("schedule", _is_schedule, SCHEDULE_HOME),
                    ("draw", _is_draw, DRAW_HOME),
                ):
                    if test(node):
                        at = where.get(node.lineno, f"{path}::<module>")
                        if at != home:
                            found[kind].append((path, node.lineno, at.split("::")[1]))
    return {kind: [f"{p}:{n} ({q})" for p, n, q in sorted(set(v))] for kind, v in found.items()}


def test_the_checkpoint_schedule_is_written_once():
    found = copies()["schedule"]
    assert not found, (
        f"budget // (checkpoints * n_envs) is written again at {found}; call "
        "smembed.embedding.callback.checkpoint_every instead"
    )


def test_the_seeded_start_draw_is_written_once():
    found = copies()["draw"]
    assert not found, (
        f"evaluation_starts(n, rng=default_rng(seed)) is written again at {found}; call "
        "smembed.embedding.protocol.draw_starts instead"
    )


def test_the_scans_find_planted_copies(tmp_path):
    (tmp_path / "embedding").mkdir()
    (tmp_path / "embedding" / "copy.py").write_text(
        "import numpy as np\n\n\n"
        "def every(total, spec, n_envs):\n"
        "    return max(1, total // (spec.checkpoints * n_envs))\n\n\n"
        "def literal(n, n_envs):\n"
        "    return n // (10 * n_envs)\n\n\n"
        "def keyed(n, budget, n_envs):\n"
        "    return n // (budget['n_checkpoints'] * n_envs)\n\n\n"
        "def draw(env, n, seed):\n"
        "    return env.unwrapped.evaluation_starts(n, rng=np.random.default_rng(seed))\n\n\n"
        "def spaced(base, n, seed):\n"
        "    return base.evaluation_starts(\n"
        "        n, np.random.default_rng([seed, 1])\n"
        "    )\n\n\n"
        "def fine(base, n, rng, d, lanes):\n"
        "    return base.evaluation_starts(n, rng=rng), n // (d * lanes)\n"
    )
    found = copies(tmp_path, ("embedding",))
    assert [f.split(" ")[1] for f in found["schedule"]] == ["(every)", "(literal)", "(keyed)"]
    assert [f.split(" ")[1] for f in found["draw"]] == ["(draw)", "(spaced)"]


if __name__ == "__main__":
    for kind, where in copies().items():
        print(f"{kind}: {len(where)} copies outside its home")
        for w in where:
            print(f"  {w}")
    sys.exit(0)


# -- what the homes give -------------------------------------------------------------------------


def test_checkpoint_every_spreads_the_checkpoints_over_the_budget():
    from smembed._checks import ParameterError
    from smembed.embedding.callback import N_CHECKPOINTS, checkpoint_every

    assert checkpoint_every(20_000, 8) == 20_000 // (N_CHECKPOINTS * 8) == 250
    assert checkpoint_every(1000, 1, 4) == 250
    assert checkpoint_every(30, 8, 4) == 1  # never 0: at least a checkpoint per call
    with pytest.raises(ParameterError, match="n_checkpoints must be an int >= 1; got 0"):
        checkpoint_every(1000, 1, 0)
    with pytest.raises(ParameterError, match="n_envs must be an int >= 1; got 0"):
        checkpoint_every(1000, 0)


def test_smembed_train_uses_the_one_schedule():
    from smembed.benchmarks.train import TrainConfig, resolve
    from smembed.embedding.callback import checkpoint_every

    s = resolve(TrainConfig(algo="ppo", n_timesteps=5000, hyperparams={"n_envs": 4}))
    assert s.eval_freq == checkpoint_every(5000, 4) == 125


def test_draw_starts_is_the_seeded_draw_every_caller_gets():
    import gymnasium as gym
    import numpy as np

    from smembed import envs  # noqa: F401  (registers the ids)
    from smembed.embedding.callback import SensorimotorEmbeddingCallback
    from smembed.embedding.protocol import draw_starts
    from smembed.embedding.rollouts import RandomPolicy, rollout

    env = gym.make("GridWorld-v0", layout="four-rooms")
    base = env.unwrapped
    drawn = draw_starts(env, 12, 3)
    np.testing.assert_array_equal(drawn, base.evaluation_starts(12, rng=np.random.default_rng(3)))
    assert drawn.dtype == np.float64 and drawn.shape == (12, 2)
    # another seed, another draw; no n: the env's default (every free non-goal cell)
    assert not np.array_equal(draw_starts(env, 12, 4), drawn)
    np.testing.assert_array_equal(draw_starts(env), base.evaluation_starts())
    cb = SensorimotorEmbeddingCallback(env, n_eval_starts=12, seed=3)
    np.testing.assert_array_equal(cb.starts, drawn)
    trajs = rollout(RandomPolicy(env.action_space, seed=0), env, n_starts=12, seed=3, max_steps=2)
    np.testing.assert_array_equal(trajs.starts, drawn)
    with pytest.raises(ValueError, match="lacks motor_vectors"):
        draw_starts(gym.make("CartPole-v1"), 3, 0)
