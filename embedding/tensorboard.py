"""TensorBoard as users expect it: the run's config, hparams with the embedding, one chart.

Written through the SB3 logger's TensorBoard output format (so nothing is written where the run
has no TensorBoard output, and no other format sees these values):

- ``config``: the run's settings as YAML text, when training starts;
- a custom-scalars layout (TensorBoard's *Custom Scalars* tab) with one chart of the paper's
  error, the graded error, coverage and the policy's quality (:func:`log_chart`). TensorBoard
  colours lines by run, not by tag, so each of the four is written to a run of its own
  (``<run>/chart_paper_error``, ...; torch's ``SummaryWriter.add_scalars`` does this): four
  colours, and the run list names each line (the chart has no legend of its own);
- SB3's ``HParam`` when training ends: the settings as hparams, and the final Procrustes error
  and quality as its metrics (TensorBoard's *HParams* tab compares runs by them).
"""

from __future__ import annotations

from typing import Any

#: Scalars the hparams metrics use (those a run logged).
QUALITY_TAGS = ("policy/success_rate", "policy/optimality", "policy/mean_score")
ERROR_TAG = "embedding/procrustes_error"
GRADED_TAG = "embedding/graded_error"
COVERAGE_TAG = "policy/coverage"
#: The chart's tag; its lines are the runs ``<run>/chart_<line>`` (:data:`CHART_LINES`).
CHART_TAG = "chart"
#: Lines of the chart: name -> the CSV column it shows (quality: optimality, else success).
CHART_LINES = {
    "paper_error": "procrustes_error",
    "graded_error": "graded_error",
    "coverage": "coverage",
    "quality": ("optimality", "success_rate"),
}

#: Model attributes taken as hyperparameters when the run gives none.
MODEL_ATTRIBUTES = (
    "gamma",
    "learning_rate",
    "n_steps",
    "batch_size",
    "n_epochs",
    "ent_coef",
    "buffer_size",
    "learning_starts",
    "train_freq",
    "features",
    "ridge",
    "n_envs",
    "seed",
)

_EXCLUDE = ("stdout", "log", "json", "csv")


def model_hparams(model: Any, env: Any = None) -> dict[str, Any]:
    """Return the algorithm, the env id and the model's scalar hyperparameters."""
    out: dict[str, Any] = {"algo": type(model).__name__}
    spec = getattr(env, "spec", None)
    if spec is not None:
        out["env"] = spec.id
    for name in MODEL_ATTRIBUTES:
        value = getattr(model, name, None)
        if isinstance(value, (bool, int, float, str)):
            out[name] = value
    return out


def _tensorboard_formats(logger: Any) -> list[Any]:
    from stable_baselines3.common.logger import TensorBoardOutputFormat

    formats = getattr(logger, "output_formats", []) or []
    return [f for f in formats if isinstance(f, TensorBoardOutputFormat)]


def _write(logger: Any, key: str, value: Any, step: int) -> None:
    """Write one value through SB3's TensorBoard output format only (no other format sees it)."""
    for fmt in _tensorboard_formats(logger):
        fmt.write({key: value}, {key: _EXCLUDE}, step)


def _scalar(value: Any) -> bool | int | float | str:
    if isinstance(value, (bool, int, float, str)):
        return value
    return str(value)


def log_config(logger: Any, config: dict[str, Any], step: int) -> None:
    """Record ``config`` as YAML text and write the custom-scalars layout (TensorBoard only)."""
    formats = _tensorboard_formats(logger)
    if not formats:
        return
    import yaml

    text = yaml.safe_dump({str(k): _scalar(v) for k, v in config.items()}, sort_keys=False)
    # Markdown: indented by four spaces, TensorBoard shows it as a code block.
    _write(logger, "config", "    " + text.replace("\n", "\n    "), step)
    layout = {
        "sensorimotor embedding": {
            "paper's error, graded error, coverage, quality (one run per line)": [
                "Multiline",
                [f"^{CHART_TAG}$"],
            ],
            "errors (this run)": ["Multiline", [ERROR_TAG, GRADED_TAG]],
        }
    }
    for fmt in formats:
        fmt.writer.add_custom_scalars(layout)


def log_text(logger: Any, key: str, text: str, step: int) -> None:
    """Write ``text`` (markdown) at ``step`` as TensorBoard text."""
    _write(logger, key, text, step)


def log_image(logger: Any, key: str, rgb: Any, step: int) -> None:
    """Write pixels of shape (height, width, 3) at ``step`` as a TensorBoard image."""
    from stable_baselines3.common.logger import Image

    _write(logger, key, Image(rgb, "HWC"), step)


def chart_values(row: dict[str, Any]) -> dict[str, float]:
    """Return the chart's lines of one checkpoint row (:data:`CHART_LINES`; those that are set)."""
    out: dict[str, float] = {}
    for line, column in CHART_LINES.items():
        columns = column if isinstance(column, tuple) else (column,)
        value = next((row[c] for c in columns if row.get(c) is not None), None)
        if value is not None:
            out[line] = float(value)
    return out


def log_chart(logger: Any, row: dict[str, Any], step: int) -> None:
    """Write the chart's lines of ``row`` at ``step``, each to its own run (module docstring)."""
    values = chart_values(row)
    for fmt in _tensorboard_formats(logger):
        fmt.writer.add_scalars(CHART_TAG, values, step)
        fmt.writer.flush()


def log_hparams(
    logger: Any, config: dict[str, Any], history: list[dict[str, Any]], step: int
) -> None:
    """Record SB3's ``HParam``: ``config`` and the final error and quality as the metrics."""
    if not _tensorboard_formats(logger) or not history:
        return
    from stable_baselines3.common.logger import HParam

    last = history[-1]
    metrics: dict[str, float] = {ERROR_TAG: float(last["procrustes_error"])}
    for tag in QUALITY_TAGS:
        value = last.get(tag.split("/", 1)[1])
        if value is not None:
            metrics[tag] = float(value)
    hparams = {str(k): _scalar(v) for k, v in config.items()}
    _write(logger, "hparams", HParam(hparams, metrics), step)
