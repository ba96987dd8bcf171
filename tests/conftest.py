"""Test-wide settings."""

import torch

# The tests run in two xdist workers on two cores; torch's thread pool on top of that makes the
# tiny networks of the tests several times slower (see `smembed train --num-threads`).
torch.set_num_threads(1)
