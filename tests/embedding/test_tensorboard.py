import gymnasium as gym
import pytest
from stable_baselines3 import PPO
from tensorboard.backend.event_processing.event_file_loader import EventFileLoader
from tensorboard.plugins.custom_scalar import layout_pb2
from tensorboard.plugins.hparams import plugin_data_pb2

from smembed.embedding.callback import SensorimotorEmbeddingCallback


def _summaries(folder):
    out = {}
    for path in sorted(folder.rglob("events.out.tfevents.*")):
        for event in EventFileLoader(str(path)).Load():
            for value in event.summary.value:
                out.setdefault(value.metadata.plugin_data.plugin_name, []).append(value)
    return out


@pytest.mark.parametrize("given", [None, {"algo": "ppo", "gamma": 0.5, "layout": "barrier"}])
def test_config_as_text_and_hparams_with_the_embedding_as_metrics(tmp_path, given):
    env = gym.make("smembed.envs:GridWorld-v0", layout="barrier")
    model = PPO(
        "MlpPolicy",
        env,
        n_steps=32,
        batch_size=32,
        n_epochs=1,
        gamma=0.5,
        seed=0,
        tensorboard_log=str(tmp_path),
        device="cpu",
    )
    cb = SensorimotorEmbeddingCallback(eval_freq=32, log_figures=False, hparams=given)
    model.learn(64, callback=cb)
    found = _summaries(tmp_path)
    text = [v for v in found["text"] if v.tag.startswith("config")]
    assert text and b"gamma: 0.5" in text[0].tensor.string_val[0]
    hp = [
        plugin_data_pb2.HParamsPluginData.FromString(v.metadata.plugin_data.content)
        for v in found["hparams"]
    ]
    experiment = next(h.experiment for h in hp if h.HasField("experiment"))
    metrics = {m.name.tag for m in experiment.metric_infos}
    assert {"embedding/procrustes_error", "policy/success_rate", "policy/optimality"} <= metrics
    session = next(h.session_start_info for h in hp if h.HasField("session_start_info"))
    assert session.hparams["gamma"].number_value == 0.5
    if given:
        assert session.hparams["layout"].string_value == "barrier"
    else:
        assert session.hparams["algo"].string_value == "PPO"
    layout = layout_pb2.Layout.FromString(found["custom_scalars"][0].tensor.string_val[0])
    chart = layout.category[0].chart[0]
    # TensorBoard colours a chart's lines by run: each line is a run of its own, named by it
    assert list(chart.multiline.tag) == ["^chart$"]
    runs = {p.parent.name for p in tmp_path.rglob("events.out.tfevents.*")}
    lines = {"chart_paper_error", "chart_graded_error", "chart_coverage", "chart_quality"}
    assert lines <= runs
    errors = layout.category[0].chart[1]
    assert list(errors.multiline.tag) == ["embedding/procrustes_error", "embedding/graded_error"]
