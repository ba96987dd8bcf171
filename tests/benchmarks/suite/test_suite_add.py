"""``smembed suite add``: a plug-in that lives outside the package, added to a finished run.

One tiny run per suite format is made by Ray on this machine (module fixtures); ``add`` then
puts a PPO subclass written to a temporary folder beside its learners into a new folder.
"""

import csv
import json
import os
import re
import stat
import sys
from pathlib import Path

import pytest
import yaml

from smembed.benchmarks.cli import main
from smembed.benchmarks.suite.definition import parse_suite

TINY = Path(__file__).with_name("tiny.yml")
TINY_V1 = Path(__file__).with_name("tiny-v1.yml")
TINY_V3 = Path(__file__).with_name("tiny-v3.yml")
ROOT = Path(__file__).resolve().parents[3]

PLUGIN = '''
from stable_baselines3 import PPO


class MyPPO(PPO):
    """PPO with short rollouts, so that a few hundred steps learn something."""

    def __init__(self, policy, env, n_steps=64, batch_size=32, n_epochs=2, **kwargs):
        super().__init__(policy, env, n_steps=n_steps, batch_size=batch_size,
                         n_epochs=n_epochs, **kwargs)
'''


def test_a_suite_file_budget_key_for_a_plug_in_keeps_its_capitals():
    raw = yaml.safe_load(TINY.read_text())
    raw["algorithms"] = ["lspi", "myalgo:MyPPOv2"]
    raw["experiments"]["grid/corridor"]["budget"]["myalgo:MyPPOv2"] = 700
    suite = parse_suite(raw)
    assert suite.budget("grid/corridor", "myalgo:MyPPOv2", 1.0) == 700
    raw["experiments"]["grid/corridor"]["budget"]["myalgo:MyPPOv3"] = 700
    with pytest.raises(ValueError, match=r"unknown key 'myalgo:MyPPOv3'"):
        parse_suite(raw)  # a key no algorithm of the file is named by


def test_a_suite_file_learner_has_a_name_a_class_and_a_family():
    raw = yaml.safe_load(TINY.read_text())
    raw["learners"] = {"my-ppo": {"class": "myalgo:MyPPO", "family": "policy"}}
    raw["experiments"]["grid/l-room"]["budget"]["my-ppo"] = 500
    suite = parse_suite(raw)
    assert suite.learners == {"my-ppo": "myalgo:MyPPO"}
    assert suite.family("my-ppo") == "policy"
    assert suite.budget("grid/corridor", "my-ppo", 1.0) == 600  # the policy family's
    assert suite.budget("grid/l-room", "my-ppo", 1.0) == 500  # its own key
    raw["learners"]["my-ppo"]["budget"] = {"grid/corridor": 450}  # per experiment
    assert parse_suite(raw).budget("grid/corridor", "my-ppo", 1.0) == 450
    raw["learners"]["my-ppo"]["budget"] = {"grid/coridor": 450}
    with pytest.raises(ValueError, match=r"learners.my-ppo.budget has an unknown key 'grid/cor"):
        parse_suite(raw)
    raw["learners"] = {"my-ppo": {"class": "myalgo:MyPPO", "family": "polcy"}}
    with pytest.raises(ValueError, match=r"learners.my-ppo.family must be a family"):
        parse_suite(raw)


# -- through Ray ---------------------------------------------------------------------------
@pytest.fixture(scope="module")
def plugin_ray(tmp_path_factory):
    """Ray on this machine whose workers import ``mymod`` from a folder outside the package."""
    ray = pytest.importorskip("ray")
    where = tmp_path_factory.mktemp("plugin")
    (where / "mymod.py").write_text(PLUGIN)
    saved = os.environ.get("PYTHONPATH")
    os.environ["PYTHONPATH"] = os.pathsep.join(p for p in (str(ROOT), str(where), saved) if p)
    sys.path.insert(0, str(where))
    ray.init(
        num_cpus=2, object_store_memory=80 * 2**20, include_dashboard=False, log_to_driver=False
    )
    yield where
    ray.shutdown()
    sys.path.remove(str(where))
    if saved is None:
        os.environ.pop("PYTHONPATH", None)
    else:
        os.environ["PYTHONPATH"] = saved


def _source(tmp_path_factory, suite, experiments, seeds):
    """A finished run of ``a2c`` and the references, made read-only; its files' bytes."""
    from smembed.benchmarks.suite.definition import load_suite
    from smembed.benchmarks.suite.runner import RunConfig, run_suite

    src = tmp_path_factory.mktemp("committed") / "run"
    config = RunConfig(
        suite=load_suite(suite), output=src, experiments=experiments, algorithms=["a2c"],
        seeds=seeds, progress=False, quick=True,
    )  # fmt: skip
    result = run_suite(config)
    assert not result["failed"]
    for p in (src, *src.iterdir()):
        p.chmod(p.stat().st_mode & ~(stat.S_IWUSR | stat.S_IWGRP | stat.S_IWOTH))
    return src, _snapshot(src)


def _snapshot(folder):
    return {p.name: (p.read_bytes(), p.stat().st_mtime_ns) for p in sorted(folder.iterdir())}


@pytest.fixture(scope="module")
def competence_run(plugin_ray, tmp_path_factory):
    # the competence format: 1 experiment x (a2c + random + oracle + optimal) x 2 seeds, at
    # the quick budget (150 steps)
    return _source(tmp_path_factory, TINY_V1, ["grid/zigzag"], 2)


def _trials(folder):
    with open(folder / "trials.csv", newline="") as f:
        return {r["trial"]: r for r in csv.DictReader(f)}


def _add(src, out, *flags):
    return main(["suite", "add", "--from", str(src), "-o", str(out), "--no-progress", *flags])


@pytest.mark.slow
def test_a_plug_in_joins_a_run_in_a_new_folder(competence_run, tmp_path, capsys):
    src, before = competence_run
    out = tmp_path / "mine"
    flags = ["--algos", "mymod:MyPPO", "--name", "my-ppo", "--family", "policy", "--seeds", "1"]
    assert _add(src, out, *flags) == 0
    assert _snapshot(src) == before  # the run added to is only read (and is read-only)
    old, new = _trials(src), _trials(out)
    # only the plug-in's one trial ran (seed 0); the baselines' rows are the source's
    assert set(new) - set(old) == {"grid/zigzag|my-ppo|0"}
    for tid, row in old.items():
        assert {k: new[tid][k] for k in row} == row, tid
    mine = new["grid/zigzag|my-ppo|0"]
    assert (mine["status"], mine["class"], mine["family"]) == ("done", "mymod:MyPPO", "policy")
    with open(out / "results.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert {r["trial"] for r in rows if r["algo"] == "my-ppo"} == {"grid/zigzag|my-ppo|0"}
    info = json.loads((out / "run.json").read_text())
    assert info["learners"]["my-ppo"]["class"] == "mymod:MyPPO"
    assert info["learners"]["my-ppo"]["family"] == "policy"
    assert info["learners"]["my-ppo"]["budget"]["grid/zigzag"] == 400  # policy's 800 x 0.5
    carried, own = info["invocations"][:-1], info["invocations"][-1]
    assert carried and all(i["source"] == str(src) for i in carried)
    assert "suite add" in own["command"] and own["trials_run"] == 1 and "source" not in own
    assert own["wall_time"] > 0 and own["start"] and own["versions"]
    summary = (out / "summary.md").read_text()
    assert "my-ppo" in summary and "mymod:MyPPO" in summary
    assert re.search(r"\*\*Not run\*\*.*my-ppo on grid/zigzag \(seed 1\)", summary)
    assert "my-ppo" in (out / "leaderboard.md").read_text()
    # a resume of the new folder appends an invocation and runs nothing
    capsys.readouterr()
    assert _add(src, out, *flags, "--resume", "--no-report") == 0
    assert "0 trials run" in capsys.readouterr().out
    again = json.loads((out / "run.json").read_text())["invocations"]
    assert again[:-1] == info["invocations"] and again[-1]["command"].endswith("--resume")
    assert again[-1]["trials_run"] == 0
    assert _snapshot(src) == before


def _fails(argv, match, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1, err
    assert re.search(match, err), err


@pytest.mark.slow
@pytest.mark.parametrize(
    ("flags", "match"),
    [
        (["--family", "polcy"], r"--family must be a budget family of .*Did you mean 'policy'"),
        (["--budget", "0"], r"--budget must be an int >= 1; got 0"),
        (["--budget", "-5"], r"--budget must be an int >= 1; got -5"),
        (["--name", "a", "b"], r"--name must give one name per --algos entry \(1\); got 2"),
        (["--name", "My PPO"], r"--name must be lower case letters"),
        (["--name", "a2c"], r"--name must name no algorithm but this one"),
        ([], r"--family or --budget: myppo \(mymod:MyPPO\) needs a budget"),
    ],
    ids=["family", "budget-0", "budget-negative", "name-count", "name-form", "name-taken", "none"],
)
def test_bad_add_flags_fail_before_anything_is_written(
    competence_run, tmp_path, flags, match, capsys
):
    src, before = competence_run
    out = tmp_path / "mine"
    _fails(["suite", "add", "--from", str(src), "-o", str(out), "--algos", "mymod:MyPPO",
            *flags], match, capsys)  # fmt: skip
    assert not out.exists() and _snapshot(src) == before
    assert [p.name for p in tmp_path.iterdir()] == []  # no temporary copy either


@pytest.mark.slow
def test_add_refuses_an_output_that_is_the_source_or_not_empty(competence_run, tmp_path, capsys):
    src, before = competence_run
    add = ["suite", "add", "--from", str(src), "--algos", "mymod:MyPPO", "--budget", "200"]
    _fails([*add, "-o", str(src)], r"-o must be a new folder outside --from", capsys)
    _fails([*add, "-o", str(src / "inside")], r"-o must be a new folder outside --from", capsys)
    busy = tmp_path / "busy"
    busy.mkdir()
    (busy / "notes.txt").write_text("mine")
    _fails([*add, "-o", str(busy)], r"-o must be a new or empty folder; .* is not empty", capsys)
    assert [p.name for p in busy.iterdir()] == ["notes.txt"]
    _fails([*add, "--resume", "-o", str(tmp_path / "new")], r"-o .* holds no run", capsys)
    assert _snapshot(src) == before


@pytest.mark.slow
def test_a_plug_in_joins_a_levels_format_run(plugin_ray, tmp_path_factory, tmp_path):
    # 1 experiment x (a2c + random + oracle + optimal + echo) x 1 seed
    src, before = _source(tmp_path_factory, TINY_V3, ["grid/zigzag"], 1)
    out = tmp_path / "mine"
    assert _add(src, out, "--algos", "mymod:MyPPO", "--name", "my-ppo", "--family", "policy") == 0
    assert _snapshot(src) == before
    assert "my-ppo" in (out / "summary.md").read_text()
    old, new = _trials(src), _trials(out)
    assert {"grid/zigzag|echo|0", "grid/zigzag|optimal|0"} <= set(old)
    assert set(new) - set(old) == {"grid/zigzag|my-ppo|0"}
    mine = new["grid/zigzag|my-ppo|0"]
    assert (mine["status"], mine["class"], mine["family"]) == ("done", "mymod:MyPPO", "policy")
    info = json.loads((out / "run.json").read_text())
    # --family policy: per experiment the largest budget of a policy learner (a2c's own 1200 on
    # the zigzag, over the family's 800; the family's 2000 on the eye), scaled by --quick (0.1)
    assert info["learners"]["my-ppo"]["budget"] == {"grid/zigzag": 120, "eye/small": 200}
    assert [i.get("trials_run") for i in info["invocations"]] == [5, 1]
    learners = yaml.safe_load((out / "suite.yml").read_text())["learners"]
    assert learners["my-ppo"]["budget"] == {"grid/zigzag": 1200, "eye/small": 2000}
    # --budget N: its own on every experiment (scaled by --quick as every budget)
    other = tmp_path / "short"
    flags = ["--algos", "mymod:MyPPO", "--name", "my-ppo-short", "--budget", "256"]
    assert _add(src, other, *flags, "--no-report") == 0
    info = json.loads((other / "run.json").read_text())
    assert info["learners"]["my-ppo-short"]["budget"] == {"grid/zigzag": 26, "eye/small": 26}
    assert info["learners"]["my-ppo-short"]["family"] == "default"
    assert _snapshot(src) == before
