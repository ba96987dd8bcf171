"""``smembed bench checkpoint`` on a tiny budget: what it counts, not how fast it ran."""

import numpy as np
import pytest

from smembed.benchmarks.bench import checkpoint
from smembed.embedding.rollouts import rollout


@pytest.mark.slow
def test_the_breakdown_counts_the_checkpoints_own_work_and_prints_every_stage(capsys):
    config = checkpoint.Config(envs=["GridWorld-v0"], repeats=1, timesteps=0, train_repeats=0)
    result = checkpoint.main(config)
    (b,) = result["breakdown"]
    model, env, starts = checkpoint._policy_and_env("GridWorld-v0", 0)
    lengths = rollout(model, env, starts, seed=0).lengths[:, 0]
    rl = b["rollout_limit"]
    # The limit is made of this checkpoint's own work: its env steps and its predict calls.
    assert rl["env_steps"] == int(lengths.sum()) and rl["predict_calls"] == int(lengths.max())
    assert b["whole_limit"] == pytest.approx(sum(b["limit"].values()))
    assert b["n_starts"] == len(starts) == 99
    checkpoint.print_result(config, result)
    out = capsys.readouterr().out
    for stage, ours in b["ours"].items():
        line = next(ln for ln in out.splitlines() if ln.startswith(f"| {stage} "))
        cells = [c.strip() for c in line.strip("|").split("|")]
        assert cells[1] == f"{1e3 * ours:.1f}"
    assert "whole checkpoint within 2x its limit:" in out


def test_cells_count_the_pairs_of_distinct_sequences():
    seqs = [np.zeros((n, 2)) for n in (2, 3, 5)]
    assert checkpoint._cells(seqs) == 2 * 3 + 2 * 5 + 3 * 5
