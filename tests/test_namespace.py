"""The installed distribution is one import package: users' own packages cannot shadow it."""

import subprocess
import sys
import textwrap


def test_user_packages_named_envs_and_agents_do_not_shadow_ours(tmp_path):
    for name in ("envs", "agents", "embedding", "benchmarks"):
        (tmp_path / name).mkdir()
        (tmp_path / name / "__init__.py").write_text(f"MINE = {name!r}\n")
    script = textwrap.dedent(
        """
        import gymnasium as gym
        import envs, agents, embedding, benchmarks
        assert (envs.MINE, agents.MINE, embedding.MINE, benchmarks.MINE) == (
            "envs", "agents", "embedding", "benchmarks")
        import smembed.envs
        from smembed.agents import LSPI
        from smembed.embedding import evaluate
        env = gym.make("smembed.envs:GridWorld-v0")
        assert type(env.unwrapped).__module__ == "smembed.envs.grid_world"
        assert gym.make("GridWorld-v0").unwrapped.spec.id == "GridWorld-v0"
        print("ok")
        """
    )
    out = subprocess.run(
        [sys.executable, "-c", script], cwd=tmp_path, capture_output=True, text=True, timeout=120
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "ok"


def test_the_top_level_folders_are_not_importable_on_their_own(tmp_path):
    out = subprocess.run(
        [sys.executable, "-c", "import embedding"], cwd=tmp_path, capture_output=True, text=True
    )
    assert out.returncode != 0
    assert "No module named 'embedding'" in out.stderr
