"""Test-wide settings."""

import os
import secrets

import pytest
import torch

# The tests run in two xdist workers on two cores; torch's thread pool on top of that makes the
# tiny networks of the tests several times slower (see `smembed train --num-threads`).
torch.set_num_threads(1)


@pytest.fixture(scope="session", autouse=True)
def ray_token(tmp_path_factory):
    """A Ray token file of this test process's own, for every Ray it and its subprocesses start.

    Ray >= 2.52 reads ``~/.ray/auth_token`` when it starts, and an embedded ``ray.init()``
    writes it when it is missing; two workers starting Ray at once race on that one file (a
    reader may find it empty while the other writes it, and stop). With ``RAY_AUTH_TOKEN_PATH``
    naming a file that exists, each worker's clusters reuse their own token and ``~/.ray`` is
    left alone. A token given from outside (``RAY_AUTH_TOKEN``, ``RAY_AUTH_TOKEN_PATH``) wins.
    """
    if "RAY_AUTH_TOKEN" in os.environ or "RAY_AUTH_TOKEN_PATH" in os.environ:
        yield None
        return
    path = tmp_path_factory.mktemp("ray") / "auth_token"
    path.write_text(secrets.token_hex(32))
    path.chmod(0o600)
    os.environ["RAY_AUTH_TOKEN_PATH"] = str(path)
    yield path
    os.environ.pop("RAY_AUTH_TOKEN_PATH", None)
