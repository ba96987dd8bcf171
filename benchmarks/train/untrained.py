"""Measure a policy that is not trained through :class:`SensorimotorEmbeddingCallback`."""

from __future__ import annotations

from typing import Any


class Untrained:
    """What the callback needs of a model, for a policy that is not trained (a reference).

    The suite's references and the reproductions' scripted policies are measured through the
    same callback as the learners (same starts, same row), so they get a model-shaped wrapper:
    no timesteps, no training env, ``predict`` passed through.
    """

    num_timesteps = 0

    def __init__(self, policy: Any, logger: Any) -> None:
        self.policy_ = policy
        self.logger = logger

    def get_env(self) -> None:
        """No training env: the callback builds its evaluation env from the one it was given."""
        return None

    def predict(self, *args: Any, **kwargs: Any) -> Any:
        """Return the policy's own ``predict``."""
        return self.policy_.predict(*args, **kwargs)
