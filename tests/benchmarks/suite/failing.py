"""An algorithm that always raises in ``learn`` (for the suite's failure test)."""

import os

from stable_baselines3 import A2C


class Exploding(A2C):
    def learn(self, *args, **kwargs):
        path = os.environ.get("SMEMBED_TEST_ATTEMPTS")
        if path:
            with open(path, "a") as f:
                f.write("attempt\n")
        raise RuntimeError("boom: this algorithm always fails")
