"""What every reproduction takes and returns: :class:`ReproduceConfig` and :class:`Summary`."""

from __future__ import annotations

import sys
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any


@dataclass
class ReproduceConfig:
    """What ``smembed reproduce`` runs."""

    seeds: int = 5
    """Independent seeds per configuration (0 .. seeds-1)."""
    quick: bool = False
    """Tiny budgets (for tests): the files and columns are those of a full run."""
    output: Path = Path("results")
    progress: bool = True
    """A progress bar per experiment (tqdm, on stderr)."""
    layout: str | None = None
    """Grid experiments: the world (a layout name or a file of rows) instead of their default;
    results go to ``<output>/<name>--<layout>``."""
    image: str | None = None
    """RovingEye experiments: an image file or a scikit-learn sample name (``flower.jpg``);
    None: the env's default photograph. Results go to ``<output>/<name>-<image stem>/``."""
    eval_starts: str = "region"
    """RovingEye experiments: ``region`` (uniform over the region of attraction) or
    ``gradient-reachable`` (only starts the gradient policy finishes from)."""
    jobs: int = 1
    """Trainings at once, each in its own process with one torch thread (``measures``); the
    results do not depend on it (every training is seeded and cached by its key)."""

    def __post_init__(self) -> None:
        if not isinstance(self.seeds, int) or self.seeds < 1:
            raise ValueError(f"seeds must be an int >= 1; got {self.seeds!r}.")
        if isinstance(self.jobs, bool) or not isinstance(self.jobs, int) or self.jobs < 1:
            raise ValueError(f"--jobs must be an int >= 1; got {self.jobs!r}.")
        self.output = Path(self.output)
        from smembed.envs.roving_eye import EVAL_STARTS

        if self.eval_starts not in EVAL_STARTS:
            raise ValueError(
                f"--eval-starts must be one of {list(EVAL_STARTS)}; got {self.eval_starts!r}."
            )
        if self.image is not None:
            check_image(self.image)

    def folder(self, name: str) -> Path:
        """``<output>/<name>``, or ``<output>/<name>-<image stem>[-<eval_starts>]`` off defaults."""
        suffix = "" if self.image is None else f"-{Path(self.image).stem}"
        if self.eval_starts != "region":
            suffix += f"-{self.eval_starts}"
        if self.layout is not None:  # a grid experiment on another world
            suffix += f"--{Path(self.layout).stem}"
        return self.output / f"{name}{suffix}"

    def progress_bar(self, iterable: Iterable[Any], desc: str, total: int | None = None) -> Any:
        """Wrap ``iterable`` in a tqdm bar when progress is on."""
        if not self.progress:
            return iterable
        from tqdm.auto import tqdm

        return tqdm(iterable, desc=desc, total=total, leave=False, file=sys.stderr)


@dataclass
class Summary:
    """What an experiment found, for ``summary.md`` and the README."""

    title: str
    claim: str
    """The paper's claim, in one sentence."""
    verdict: str
    """One sentence on whether it held here, computed from the numbers."""
    tables: list[str] = field(default_factory=list)
    """Markdown tables (see :func:`markdown_table`)."""
    figures: list[str] = field(default_factory=list)
    """PNG file names inside the experiment's folder."""
    notes: list[str] = field(default_factory=list)


def check_image(image: str) -> None:
    """Raise ``ValueError`` (naming ``--image``) unless ``image`` loads as a RovingEye image."""
    from smembed.envs.roving_eye import SAMPLE_IMAGES, load_image

    if not Path(image).is_file() and image not in SAMPLE_IMAGES:
        if "/" in image or Path(image).suffix:
            raise ValueError(f"--image: no file {image!r}.")
        raise ValueError(
            f"--image must be an image file or one of {list(SAMPLE_IMAGES)}; got {image!r}."
        )
    try:
        load_image(image)
    except ValueError as e:
        raise ValueError(f"--image: {e}") from e
