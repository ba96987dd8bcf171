"""``smembed train``'s smaller faults of issue 31: flags named right, closing lines that hold."""

import shlex

import pytest

from smembed.benchmarks.cli import main as cli

QUIET = ["--no-figures", "--verbose", "0"]


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--seed", "-1"], "smembed: error: --seed must be an int >= 0; got -1.\n"),
        (
            ["--env-kwargs", "layout:['G..#']"],
            "smembed: error: --env-kwargs layout must give GridWorld-v0 evaluation starts >= 3 "
            "(a 2-D embedding needs them); got 2 starts (--n-eval-starts was not given).\n",
        ),
    ],
    ids=["a negative seed", "a layout of two free cells"],
)
def test_the_flag_at_fault_is_the_one_named(tmp_path, capsys, argv, message):
    assert cli(["train", "-f", str(tmp_path / "logs"), "-tb", "", *QUIET, *argv]) == 2
    assert capsys.readouterr().err == message
    assert not (tmp_path / "logs").exists()


def test_n_eval_starts_is_named_when_it_was_given(tmp_path, capsys):
    argv = ["train", "-f", str(tmp_path), "-tb", "", *QUIET, "--n-eval-starts", "2"]
    assert cli(argv) == 2
    assert "--n-eval-starts must be an int >= 3" in capsys.readouterr().err


@pytest.mark.slow
def test_the_closing_lines_name_files_that_exist_and_quote_paths(tmp_path, capsys):
    logs, board = tmp_path / "my logs", tmp_path / "tensor board"
    code = cli(["train", "-n", "1500", "-f", str(logs), "-tb", str(board), "--no-figures"])
    assert code == 0
    out = capsys.readouterr().out.splitlines()
    closing = {line.split(":", 1)[0]: line.split(":", 1)[1].strip() for line in out
               if line.startswith(("model:", "checkpoints:", "tensorboard:"))}  # fmt: skip
    assert set(closing) == {"model", "checkpoints", "tensorboard"}  # no figures: none listed
    from pathlib import Path

    assert Path(closing["model"]).is_file()
    assert Path(closing["checkpoints"].rsplit(" (", 1)[0]).is_file()
    command = shlex.split(closing["tensorboard"])  # copied to a shell, the path stays whole
    assert command == ["tensorboard", "--logdir", str(board)]
