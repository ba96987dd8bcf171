"""The RovingEye reproductions (``table1``, ``scree``, ``figure6``, ``beyond-eye``) and training
SB3 agents on RovingEye with ``smembed train``."""

import csv
import re
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch

from smembed import envs  # noqa: F401
from smembed.agents import GradientPolicy, PooledEyeExtractor
from smembed.benchmarks.cli import main as cli
from smembed.benchmarks.reproduce import ReproduceConfig, _eye
from smembed.benchmarks.reproduce.scree import analysis as scree
from smembed.benchmarks.reproduce.table1 import analysis as table1
from smembed.benchmarks.train import load_hyperparams, parse_value
from smembed.embedding import evaluate


def _rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def _reproduce(name, tmp_path, *extra):
    out = tmp_path / "results"
    argv = ["reproduce", name, "--quick", "--seeds", "1", "--output", str(out), "--no-progress"]
    assert cli([*argv, *extra]) == 0
    suffix = f"-{Path(extra[1]).stem}" if extra else ""
    folder = out / f"{name}{suffix}"
    summary = (folder / "summary.md").read_text()
    assert "**Here:**" in summary
    assert f"smembed reproduce {name} --seeds 1 {' '.join(extra)}".strip() in summary
    return folder


METHODS = [
    "MDS (sensor)",
    "gradient",
    "epsilon-gradient",
    "hand-coded (oracle)",
    "ballistic (fit on these starts)",
    "ballistic (fit on other starts)",
    "PPO (16 moves)",
    "PPO (ballistic)",
]


@pytest.mark.slow
def test_table1_quick(tmp_path):
    folder = _reproduce("table1", tmp_path)
    assert (folder / "table1.png").stat().st_size > 0
    agg = _rows(folder / "table1.csv")  # one row per method, aggregated over seeds
    assert [r["method"] for r in agg] == METHODS
    for column in ("group", "env", "n_seeds", "mean_score_mean", "mean_score_sd",
                   "procrustes_error_mean", "procrustes_error_sd", "error_reached_mean",
                   "success_rate_mean", "mean_length_mean", "seconds_mean"):  # fmt: skip
        assert column in agg[0]
    seeds = _rows(folder / "table1_seeds.csv")  # one row per method and seed
    assert [r["method"] for r in seeds] == METHODS and {r["seed"] for r in seeds} == {"0"}
    by = {r["method"]: r for r in seeds}
    assert by["MDS (sensor)"]["mean_score"] == ""  # no policy, no score
    assert all(r["n_starts"] == "30" for r in seeds)
    assert float(by["hand-coded (oracle)"]["success_rate"]) == 1.0
    # jumps learned on the evaluation starts land near the goal: nearly the starts' coordinates
    # (--quick searches a quarter of the jumps, so "near" is within a few pixels)
    assert float(by["ballistic (fit on these starts)"]["procrustes_error"]) < 0.05
    assert by["PPO (16 moves)"]["env"] == "RovingEye-v0"
    assert by["PPO (ballistic)"]["env"] == "RovingEyeBallistic-v0"
    assert int(by["PPO (16 moves)"]["timesteps"]) >= 1024


@pytest.mark.slow
def test_scree_quick_on_a_synthetic_image(tmp_path):
    folder = _reproduce("scree", tmp_path, "--image", "benchmarks/images/blobs.png")
    assert folder.name == "scree-blobs" and (folder / "scree.png").exists()
    summary = (folder / "summary.md").read_text()
    assert "`benchmarks/images/blobs.png`" in summary
    rows = _rows(folder / "scree.csv")
    assert list(rows[0]) == [
        "method", "component", "weight_mean", "weight_sd", "n_seeds", "by_construction"
    ]  # fmt: skip
    methods = list(dict.fromkeys(r["method"] for r in rows))
    assert methods == METHODS  # every method, gradient and epsilon-gradient included
    for m in methods:
        w = [float(r["weight_mean"]) for r in rows if r["method"] == m]
        assert len(w) == 10 and w == sorted(w, reverse=True)
        assert sum(w) == pytest.approx(1.0)
    flagged = {r["method"] for r in rows if r["by_construction"] == "True"}
    assert flagged == {m for m in METHODS if "ballistic" in m}
    for m in flagged:  # 2-D jumps: no third component, whatever the jumps
        w = [float(r["weight_mean"]) for r in rows if r["method"] == m]
        assert w[2:] == [0.0] * 8


def test_scree_verdict_leaves_out_what_is_true_by_construction():
    beyond = {
        _eye.SENSOR_MDS: np.array([0.10, 0.12]),
        _eye.GRADIENT: np.array([0.20, 0.05]),
        _eye.HAND_CODED: np.array([0.05, 0.04]),
        _eye.BALLISTIC_OTHER: np.array([0.0, 0.0]),  # 2-D jumps: 0 whatever they are
    }
    verdict = scree._verdict(beyond, 2)
    assert verdict.startswith("Held partly") and "more than 1 of the 2 multi-step" in verdict
    assert "all of them in 1/2 seeds" in verdict and "less than gradient" in verdict
    beyond[_eye.GRADIENT] = np.array([0.01, 0.01])
    assert scree._verdict(beyond, 2).startswith("Held:")


def _agg(method, score, error, env="RovingEye-v0"):
    group = table1._group(method)
    return {"method": method, "group": group, "env": env, "mean_score_mean": score,
            "procrustes_error_mean": error}  # fmt: skip


JUMP = "RovingEyeBallistic-v0"


def test_table1_verdict_leaves_out_what_is_true_by_construction():
    agg = [
        _agg(_eye.SENSOR_MDS, None, 0.5),
        _agg(_eye.GRADIENT, 0.4, 0.3),
        _agg(_eye.EPSILON, 0.5, 0.2),
        _agg(_eye.HAND_CODED, 0.6, 0.1),
        _agg(_eye.BALLISTIC_FIT, 1.0, 0.0, JUMP),
        _agg(_eye.BALLISTIC_OTHER, 0.9, 0.15, JUMP),
    ]
    rows = [{**a, "seed": 0, "procrustes_error": a["procrustes_error_mean"]} for a in agg]
    verdict = table1._verdict(agg, rows, 1)
    # the generalising ballistic row is not the lowest: the by-construction 0 cannot rescue it
    assert "fit on other starts does not have the lowest (0.150; lowest in 0/1 seeds; lowest: " \
        "hand-coded (oracle))" in verdict  # fmt: skip
    assert "Left out as true by construction: ballistic (fit on these starts)" in verdict
    sets = table1._within_action_type(agg)
    assert all(_eye.BALLISTIC_FIT not in s["methods"] for s in sets)


def _eye_agg(multi_errors, jump=((0.96, 0.26), (0.97, 0.11))):
    """Gradient, epsilon, hand-coded, PPO 16 moves (scores rising) and the two jump methods."""
    multi = [_eye.GRADIENT, _eye.EPSILON, _eye.HAND_CODED, "PPO (16 moves)"]
    agg = [_agg(_eye.SENSOR_MDS, None, 0.5)]
    agg += [
        _agg(m, 0.4 + 0.05 * i, e) for i, (m, e) in enumerate(zip(multi, multi_errors, strict=True))
    ]
    agg += [_agg(_eye.BALLISTIC_OTHER, *jump[0], JUMP), _agg("PPO (ballistic)", *jump[1], JUMP)]
    rows = [{**a, "seed": 0, "procrustes_error": a["procrustes_error_mean"]} for a in agg]
    return table1._verdict(agg, rows, 1)


def test_table1_judges_the_ordering_within_each_action_type_not_across_them():
    # Errors fall with score among the multi-step methods and between the two jumps: held,
    # although the ballistic error (0.26) is above the hand-coded one (0.10), so the mixed
    # correlation over the paper's scored methods is -0.80 (the jump ranks first on score
    # whatever its error).
    verdict = _eye_agg([0.9, 0.7, 0.03, 0.2])
    assert verdict.startswith("Ordering within each action type held only partly")
    verdict = _eye_agg([0.9, 0.7, 0.1, 0.03])
    assert verdict.startswith(
        "Ordering within each action type held (multi-step (16 moves): "
        "Spearman -1.00 over 4; one jump: PPO (ballistic) scores higher"
    )
    assert "Not evidence: the Spearman over the paper's scored methods (-0.80 over 4)" in verdict
    # the same mixed correlation with the multi-step ordering reversed: now it did not hold
    verdict = _eye_agg([0.03, 0.3, 0.7, 0.9], jump=((0.96, 0.11), (0.97, 0.26)))
    assert verdict.startswith("Ordering within each action type did not hold")
    assert "and has the higher error (0.260 vs 0.110)" in verdict


def test_figure6_quick(tmp_path):
    folder = _reproduce("figure6", tmp_path)
    assert (folder / "figure6.png").exists()
    points = _rows(folder / "figure6_points.csv")
    panels = ["ground truth", "gradient", "ballistic (fit on other starts)",
              "ballistic (fit on these starts)"]  # fmt: skip
    assert list(dict.fromkeys(r["method"] for r in points)) == panels
    assert len(points) == 4 * 30
    for column in ("seed", "point", "true_x", "true_y", "aligned_x", "aligned_y",
                   "embedding_0", "embedding_1"):  # fmt: skip
        assert column in points[0]
    truth = [r for r in points if r["method"] == "ground truth"]
    assert all(r["aligned_x"] == r["true_x"] and r["embedding_0"] == "" for r in truth)
    # every panel embeds the same points in the same order
    for m in panels[1:]:
        mine = [r for r in points if r["method"] == m]
        assert [(r["true_x"], r["true_y"]) for r in mine] == [
            (r["true_x"], r["true_y"]) for r in truth
        ]
    errors = _rows(folder / "figure6_errors.csv")
    assert [r["method"] for r in errors] == panels[1:]


@pytest.mark.slow
def test_beyond_eye_quick(tmp_path):
    folder = _reproduce("beyond-eye", tmp_path)
    assert (folder / "beyond-eye.png").exists() and (folder / "beyond-eye_distances.png").exists()
    rows = _rows(folder / "beyond-eye_checkpoints.csv")
    assert list(rows[0]) == ["agent", "env", "seed", "checkpoint", "timesteps",
                             "procrustes_error", "error_reached", "mean_score", "success_rate",
                             "mean_length"]  # fmt: skip
    for agent in ("PPO (16 moves)", "PPO (ballistic)"):
        steps = [int(r["timesteps"]) for r in rows if r["agent"] == agent]
        assert len(steps) >= 3 and steps[0] == 0 and steps == sorted(steps)
    spear = _rows(folder / "beyond-eye_spearman.csv")
    assert [(r["agent"], r["seed"]) for r in spear] == [
        ("PPO (16 moves)", "0"), ("PPO (16 moves)", "pooled"),
        ("PPO (ballistic)", "0"), ("PPO (ballistic)", "pooled"),
    ]  # fmt: skip
    dist = _rows(folder / "beyond-eye_distances.csv")
    assert {(r["policy"], r["distance"]) for r in dist} == {
        (p, d)
        for p in ("gradient", "epsilon-gradient", "hand-coded (oracle)", "PPO (16 moves)")
        for d in ("dtw", "dtw-remaining", "goal-aligned")
    }
    assert len(dist) == 12


def test_reached_error_is_the_error_of_the_starts_that_reached():
    env = gym.make("RovingEye-v0")
    starts = env.unwrapped.evaluation_starts(40, rng=np.random.default_rng(0))
    policy = GradientPolicy(env)
    # a cap of 8 moves: the starts farther away do not reach the goal
    report = evaluate(policy, env, starts, max_steps=8)
    reached = report.trajectories.reached[:, 0]
    assert 5 < reached.sum() < len(starts)
    alone = evaluate(policy, env, starts[reached], max_steps=8)
    assert _eye.reached_error(report) == pytest.approx(alone.procrustes_error)
    picky = gym.make("RovingEye-v0", eval_starts="gradient-reachable")
    full = evaluate(policy, env, picky.unwrapped.evaluation_starts(40))
    assert full.trajectories.reached.all()
    assert _eye.reached_error(full) == full.procrustes_error


def test_other_starts_are_disjoint_from_the_evaluation_starts():
    work = _eye.EyeWork(ReproduceConfig(quick=True))
    starts = work.evaluation_starts(3)
    other = work.other_starts(3, starts)
    assert other.shape == (30, 2)
    assert not {tuple(p) for p in starts} & {tuple(p) for p in other}
    np.testing.assert_array_equal(starts, work.evaluation_starts(3))  # seeded
    # another image, another world: its starts lie in its own region
    flower = _eye.EyeWork(ReproduceConfig(quick=True, image="flower.jpg"))
    eye, _ = flower.make_envs()
    x, y = flower.evaluation_starts(3).astype(int).T
    assert np.all(eye.unwrapped.region_map[y, x] == 0)
    assert eye.unwrapped.image.shape == (214, 320) and flower.world == "`flower.jpg`"


def test_shared_work_is_explicit(monkeypatch):
    # one object computes each seed's methods once; a new object computes them again
    calls = []
    monkeypatch.setattr(_eye.EyeWork, "_method_jobs", lambda self, seed: calls.append(seed) or {})
    work = _eye.EyeWork(ReproduceConfig(quick=True))
    assert work.method_reports(0) is work.method_reports(0) and calls == [0]
    _eye.EyeWork(ReproduceConfig(quick=True)).method_reports(0)
    assert calls == [0, 0]


def test_synthetic_image_file_is_the_generator():
    import cv2

    saved = cv2.imread("benchmarks/images/blobs.png", cv2.IMREAD_GRAYSCALE)
    np.testing.assert_array_equal(saved, _eye.synthetic_image())


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--image", "mona"], r"--image must be an image file or one of \['china.jpg', 'flower"),
        (["--image", "no/such.png"], r"--image: no file 'no/such.png'"),
        (["--eval-starts", "best"], r"--eval-starts must be one of \['region', 'gradient-re"),
    ],
)
def test_bad_image_or_starts_fail_before_anything_runs(tmp_path, capsys, extra, message):
    out = tmp_path / "results"
    assert cli(["reproduce", "table1", "--output", str(out), *extra]) == 2
    assert re.search(message, capsys.readouterr().err)
    assert not out.exists()


def test_image_only_for_the_eye_experiments(tmp_path, capsys):
    code = cli(["reproduce", "figure1", "--image", "flower.jpg", "--output", str(tmp_path)])
    assert code == 2
    assert "--image and --eval-starts apply to the RovingEye" in capsys.readouterr().err
    assert not any(tmp_path.iterdir())


# -- the feature extractor ------------------------------------------------------------------
def test_pooled_eye_extractor_shapes_and_invariance():
    space = gym.spaces.Box(0, 255, (1, 28, 28), np.uint8)  # as SB3 hands it (channels first)
    fx = PooledEyeExtractor(space)
    assert fx.features_dim == 14 * 14
    x = torch.rand(5, 1, 28, 28)
    f = fx(x)
    assert f.shape == (5, 196)
    # standardised: a change of brightness and contrast leaves the features unchanged
    torch.testing.assert_close(fx(0.3 * x + 0.2), f, atol=1e-4, rtol=1e-4)
    assert torch.allclose(f.mean(dim=1), torch.zeros(5), atol=1e-5)  # pooling keeps the mean 0
    # a channels-last space gives the same features for the same images
    last = PooledEyeExtractor(gym.spaces.Box(0, 255, (28, 28, 1), np.uint8))
    torch.testing.assert_close(last(x.permute(0, 2, 3, 1)), f)
    # partial blocks at the border are averaged, not dropped
    assert PooledEyeExtractor(space, pool=3).features_dim == 10 * 10
    assert PooledEyeExtractor(space, pool=3)(x).shape == (5, 100)
    # a uniform eye has no contrast: all zeros, not NaN
    assert torch.equal(fx(torch.full((1, 1, 28, 28), 0.5)), torch.zeros(1, 196))


def test_pooled_eye_extractor_errors():
    space = gym.spaces.Box(0, 255, (1, 28, 28), np.uint8)
    with pytest.raises(ValueError, match="pool must be an int >= 1; got 0"):
        PooledEyeExtractor(space, pool=0)
    with pytest.raises(ValueError, match="eps must be a positive finite number; got 0"):
        PooledEyeExtractor(space, eps=0)
    with pytest.raises(ValueError, match="observation_space must be an image Box"):
        PooledEyeExtractor(gym.spaces.Box(0, 1, (4,)))


def test_hyperparams_name_the_extractor():
    assert parse_value("dict(features_extractor_class=PooledEyeExtractor)") == {
        "features_extractor_class": PooledEyeExtractor
    }
    assert parse_value("Unknown") == "Unknown"  # other bare names stay text
    for algo, env_id in (("ppo", "RovingEye-v0"), ("ppo", "RovingEyeBallistic-v0"),
                         ("sac", "RovingEye-v0"), ("sac", "RovingEyeBallistic-v0")):  # fmt: skip
        hp = load_hyperparams(algo, env_id)
        assert hp["policy_kwargs"]["features_extractor_class"] is PooledEyeExtractor
        assert hp["n_timesteps"] > 0
    assert load_hyperparams("sac", "RovingEye-v0")["env_kwargs"] == {"action_type": "continuous"}


# -- smembed train on RovingEye (issue 6's end-to-end check) ---------------------------------
@pytest.mark.slow
@pytest.mark.parametrize(
    ("algo", "env_id", "extra"),
    [
        (
            "ppo",
            "RovingEye-v0",
            ["-n", "512", "-params", "n_envs:4", "n_steps:32", "batch_size:64"],
        ),
        ("sac", "RovingEye-v0", ["-n", "200", "-params", "learning_starts:100", "batch_size:64"]),
        ("sac", "RovingEyeBallistic-v0", ["-n", "200", "-params", "learning_starts:100"]),
    ],
)
def test_train_end_to_end_roving_eye(tmp_path, capsys, algo, env_id, extra):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    tb = tmp_path / "tb"
    code = cli(
        ["train", "--algo", algo, "--env", env_id, "-f", str(tmp_path), "-tb", str(tb),
         "--seed", "2", "--n-eval-starts", "20", "--no-figures", *extra]
    )  # fmt: skip
    assert code == 0
    assert "checkpoint  timesteps   error" in capsys.readouterr().out
    run = tmp_path / algo / f"{env_id}_1"
    assert (run / f"{env_id}.zip").exists()
    rows = _rows(run / "embedding.csv")
    assert len(rows) >= 2 and all(r["n_points"] == "20" for r in rows)
    (event_dir,) = tb.iterdir()
    acc = EventAccumulator(str(event_dir), size_guidance={"scalars": 0})
    acc.Reload()
    steps = [e.step for e in acc.Scalars("embedding/procrustes_error")]
    logged = [e.value for e in acc.Scalars("embedding/procrustes_error")]
    assert logged == pytest.approx([float(r["procrustes_error"]) for r in rows], rel=1e-6)
    assert steps == [int(r["timesteps"]) for r in rows] and len(steps) >= 2
    assert [e.step for e in acc.Scalars("policy/mean_score")] == steps
