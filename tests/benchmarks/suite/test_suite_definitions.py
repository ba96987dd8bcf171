"""A run folder is one definition, one writer at a time, named things checked (issue 31).

One complete tiny run (real Ray, in this process) is made for the module; each case works on
a copy of it. Every refusal here comes before Ray starts or a file is written.
"""

import csv
import dataclasses
import json
import os
import re
import shutil
import socket
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from smembed.benchmarks.cli import main
from smembed.benchmarks.suite import fingerprint
from smembed.benchmarks.suite.definition import SuiteError, load_suite
from smembed.benchmarks.suite.runner import (
    TRIALS,
    RunConfig,
    check_tables,
    read_trials,
    run_suite,
)

ray = pytest.importorskip("ray")

TINY = Path(__file__).with_name("tiny.yml")
TINY_V1 = Path(__file__).with_name("tiny-v1.yml")
TINY_V3 = Path(__file__).with_name("tiny-v3.yml")
#: one experiment, LSPI and the two references, two seeds: 6 trials
SELECT = ["--experiments", "grid/l-room", "--algos", "lspi", "--seeds", "2"]
L_ROOM = "experiments['grid/l-room']"


@pytest.fixture(scope="module")
def complete(tmp_path_factory):
    """A finished run folder (and Ray, up for the module's resumes)."""
    ray.init(
        num_cpus=2, object_store_memory=80 * 2**20, include_dashboard=False, log_to_driver=False
    )
    out = tmp_path_factory.mktemp("complete") / "run"
    config = RunConfig(suite=load_suite(TINY), output=out, progress=False,
                       experiments=["grid/l-room"], algorithms=["lspi"], seeds=2)  # fmt: skip
    run_suite(config)
    yield out
    ray.shutdown()


def _copy(complete, tmp_path):
    folder = tmp_path / "run"
    shutil.copytree(complete, folder)
    return folder


def _files(folder):
    return {p.name: p.read_bytes() for p in folder.iterdir() if p.is_file()}


def _one_line(capsys):
    err = capsys.readouterr().err
    assert err.startswith("smembed: error: ") and err.count("\n") == 1, err
    assert "Traceback" not in err
    return err


def _edited(text, old, new):
    assert old in text, old
    return text.replace(old, new)


# -- every trial records its definition ----------------------------------------------------------
@pytest.mark.slow
def test_every_trial_records_the_fingerprint_of_its_definition(complete):
    trials = read_trials(complete)
    recorded = fingerprint.read_definitions(complete)
    suite = load_suite(TINY)
    for tid, t in trials.items():
        spec = fingerprint.spec_of(suite, t["experiment"], t["algo"], int(t["seed"]), 1.0)
        fields = fingerprint.definition(suite, spec)
        assert t["definition"] == fingerprint.fingerprint(fields), tid
        assert recorded[t["definition"]] == json.loads(json.dumps(fields))
    lspi = recorded[trials["grid/l-room|lspi|0"]["definition"]]
    assert lspi[f"{L_ROOM}.budget.lspi"] == 800  # the trial's own budget, not the family table
    assert lspi[f"{L_ROOM}.env_kwargs"]["n_actions"] == 8
    assert lspi["checkpoints"] == 2 and lspi["measures"] == ["procrustes_error"]
    assert not any(k.endswith("description") or k == "seeds" for k in lspi)


def test_a_field_added_to_the_dataclasses_is_in_the_definition_without_a_change():
    """The definition is derived from the parsed dataclasses, not from a list of fields."""
    from smembed.benchmarks.suite.definition import Experiment, Suite

    suite = load_suite(TINY)
    exp = suite.experiments["grid/l-room"]

    @dataclasses.dataclass(frozen=True)
    class Later(Experiment):  # made-up names, of no field the dataclasses have or will have
        made_up_margin: float = 0.05

    @dataclasses.dataclass(frozen=True)
    class MadeUp:
        threshold: float = 0.9

    @dataclasses.dataclass(frozen=True)
    class LaterSuite(Suite):
        made_up_rule: MadeUp = dataclasses.field(default_factory=MadeUp)

    later = Later(**{f.name: getattr(exp, f.name) for f in dataclasses.fields(exp)})
    new_suite = LaterSuite(**{f.name: getattr(suite, f.name) for f in dataclasses.fields(suite)})
    spec = fingerprint.spec_of(suite, "grid/l-room", "lspi", 0, 1.0)
    base = fingerprint.definition(suite, spec)
    grown = fingerprint.definition(new_suite, dataclasses.replace(spec, experiment=later))
    assert set(grown) - set(base) == {f"{L_ROOM}.made_up_margin", "made_up_rule.threshold"}
    assert fingerprint.fingerprint(grown) != fingerprint.fingerprint(base)
    assert fingerprint.difference(base, grown) == (f"{L_ROOM}.made_up_margin", "<not set>", 0.05)


def test_a_shipped_suite_is_named_by_its_name_and_a_file_of_that_name_wins(tmp_path, monkeypatch):
    from smembed.benchmarks.suite.definition import DEFAULT_SUITE

    v3 = load_suite("geometry-v3")
    assert (v3.name, v3.version) == ("geometry", 3)
    assert load_suite("geometry-v3.yml").version == 3
    assert load_suite(None).path == str(DEFAULT_SUITE)
    monkeypatch.chdir(tmp_path)
    shutil.copy(TINY_V3, tmp_path / "geometry-v3")  # a file where the command runs comes first
    assert load_suite("geometry-v3").name == "tiny-levels"
    with pytest.raises(SuiteError, match=r"shipped suite's name .*'geometry-v99' does not exist"):
        load_suite("geometry-v99")


@pytest.mark.parametrize("key", ["spacing_check", "landing_check"])
def test_a_report_check_is_no_part_of_a_trials_definition(key):
    """How the report judges the rows (reading.spacing_check, .landing_check) leaves v3's
    trials as they ran."""
    from smembed.benchmarks.suite.definition import parse_suite

    text = yaml.safe_load(TINY_V3.read_text())
    checked = yaml.safe_load(TINY_V3.read_text())
    checked["reading"][key] = True
    a, b = parse_suite(text), parse_suite(checked)
    assert getattr(b.reading, key) and not getattr(a.reading, key)
    eid = next(iter(a.experiments))
    spec = fingerprint.spec_of(a, eid, "lspi", 0, 1.0)
    assert fingerprint.definition(a, spec) == fingerprint.definition(b, spec)
    checked["reading"][key] = "yes"
    with pytest.raises(SuiteError, match=rf"reading\.{key} must be true or false; got 'yes'"):
        parse_suite(checked)


# -- resume and report refuse a definition that differs ------------------------------------------
RESUME_CHANGES = [
    (("n_actions: 8", "n_actions: 4"), f"{L_ROOM}.env_kwargs", '"n_actions": 8', '"n_actions": 4'),
    (("starts: 10", "starts: 12"), f"{L_ROOM}.starts", "10", "12"),
    (("checkpoints: 2", "checkpoints: 3"), "checkpoints", "2", "3"),
    (("measures: [procrustes_error]", "measures: [graded_error]"), "measures",
     '["procrustes_error"]', '["graded_error"]'),
]  # fmt: skip


def _resume(suite_file, folder):
    return ["suite", "run", "--suite", str(suite_file), *SELECT, "-o", str(folder), "--resume",
            "--no-report", "--no-progress"]  # fmt: skip


def _lroom_budget(text, new):
    head, tail = text.split("grid/l-room:", 1)
    return head + "grid/l-room:" + _edited(tail, "budget: {lspi: 800, policy: 600}", new)


@pytest.mark.slow
@pytest.mark.parametrize(("edit", "field", "was", "now"), RESUME_CHANGES,
                         ids=[c[1] for c in RESUME_CHANGES])  # fmt: skip
def test_resume_with_a_changed_definition_is_refused_naming_the_field(
    complete, tmp_path, capsys, edit, field, was, now
):
    folder = _copy(complete, tmp_path)
    own = tmp_path / "mine.yml"  # one's own suite file, same name and version
    own.write_text(_edited(TINY.read_text(), *edit))
    before = _files(folder)
    assert main([*_resume(own, folder), "--seeds", "3"]) == 2
    err = _one_line(capsys)
    found = re.search(
        rf"trial grid/l-room\|\w+\|\d: {re.escape(field)} ran with (.*); --suite "
        rf"{re.escape(str(own))} gives (.*): a run folder holds one definition",
        err,
    )
    assert found and was in found.group(1) and now in found.group(2), err
    assert _files(folder) == before  # nothing changed, no seed 2 ran


@pytest.mark.slow
def test_a_changed_budget_of_the_run_learner_is_refused_and_of_another_is_not(
    complete, tmp_path, capsys
):
    folder = _copy(complete, tmp_path)
    own = tmp_path / "mine.yml"
    own.write_text(_lroom_budget(TINY.read_text(), "budget: {lspi: 200, policy: 600}"))
    assert main([*_resume(own, folder), "--seeds", "3"]) == 2
    err = _one_line(capsys)
    assert f": {L_ROOM}.budget.lspi ran with 800; --suite {own} gives 200" in err, err
    # a2c's budget is no field of these trials: the resume goes on (nothing is missing)
    own.write_text(_lroom_budget(TINY.read_text(), "budget: {lspi: 800, policy: 100}"))
    assert main(_resume(own, folder)) == 0
    # --quick scales the budget: a quick resume of a full run is a different definition
    assert main([*_resume(TINY, folder), "--quick"]) == 2
    assert f"{L_ROOM}.budget.lspi ran with 800; --suite {TINY} gives 400" in _one_line(capsys)


@pytest.mark.slow
def test_report_refuses_a_suite_yml_edited_after_the_run(complete, tmp_path, capsys):
    folder = _copy(complete, tmp_path)
    text = (folder / "suite.yml").read_text()
    (folder / "suite.yml").write_text(_lroom_budget(text, "budget: {lspi: 4000, policy: 600}"))
    assert main(["suite", "report", str(folder)]) == 2
    err = _one_line(capsys)
    assert (
        f"{L_ROOM}.budget.lspi ran with 800; {folder / 'suite.yml'} gives 4000; nothing is "
        "reported from a folder whose suite.yml is not the definition its trials ran with"
    ) in err
    assert not (folder / "leaderboard.md").exists()
    # and a resume does not overwrite the edit silently either (its --suite is the folder's)
    argv = ["suite", "run", "--suite", str(folder / "suite.yml"), *SELECT, "-o", str(folder)]
    assert main([*argv, "--resume", "--no-report"]) == 2
    assert "budget.lspi ran with 800" in _one_line(capsys)


@pytest.mark.slow
def test_a_folder_from_before_fingerprints_resumes_and_reports(complete, tmp_path, capsys):
    """results/suite, suite-v1 and suite-v2 have no fingerprints: their suite.yml is taken."""
    folder = _copy(complete, tmp_path)
    (folder / fingerprint.DEFINITIONS).unlink()
    with open(folder / TRIALS, newline="") as f:
        rows = list(csv.DictReader(f))
    with open(folder / TRIALS, "w", newline="") as f:
        w = csv.DictWriter(f, [c for c in rows[0] if c != "definition"], extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)
    assert main(["suite", "report", str(folder), "--reps", "50"]) == 0
    assert "6 trials of " in capsys.readouterr().err  # said: suite.yml is taken as theirs
    # its suite.yml edited: the resume compares the new suite with it, field by field
    good = (folder / "suite.yml").read_text()
    (folder / "suite.yml").write_text(_edited(good, "n_actions: 8", "n_actions: 4"))
    argv = ["suite", "run", "--suite", str(TINY), *SELECT[:-1], "3", "-o", str(folder), "--resume"]
    assert main([*argv, "--no-report", "--no-progress"]) == 2
    assert '.env_kwargs ran with {"layout"' in _one_line(capsys)
    (folder / "suite.yml").write_text(good)
    assert main([*argv, "--no-report", "--no-progress"]) == 0
    assert "resume: 6 finished trials of -o" in capsys.readouterr().err
    trials = read_trials(folder)
    assert len(trials) == 9 and all(t["definition"] for t in trials.values())
    lspi = [fingerprint.read_definitions(folder)[trials[f"grid/l-room|lspi|{k}"]["definition"]]
            for k in range(3)]  # fmt: skip
    assert lspi[0] == lspi[1] and LSPI_ENTRY not in lspi[0]  # which entry they ran is not known
    assert {k: v for k, v in lspi[2].items() if k != LSPI_ENTRY} == lspi[0]  # the new trial's is
    assert check_tables(folder)[0].ok


LSPI_ENTRY = fingerprint.ENTRY + "lspi.yml[GridWorld-v0]"


def _entries_dir(tmp_path, monkeypatch, old, new):
    """A copy of benchmarks/hyperparams/ with lspi.yml edited, made the one trials read."""
    from smembed.benchmarks.train import hyperparams

    copy = tmp_path / "hyperparams"
    shutil.copytree(Path(hyperparams.__file__).parents[1] / "hyperparams", copy)  # the shipped
    (copy / "lspi.yml").write_text(_edited((copy / "lspi.yml").read_text(), old, new))
    monkeypatch.setattr(hyperparams, "HYPERPARAMS_DIR", copy)


@pytest.mark.slow
def test_a_learners_definition_holds_its_hyperparameter_entry_as_written(complete):
    from smembed.benchmarks.train import raw_hyperparams

    trials = read_trials(complete)
    recorded = fingerprint.read_definitions(complete)
    entry = raw_hyperparams("lspi", "GridWorld-v0")
    del entry["n_timesteps"]  # the suite's budget replaces it
    assert recorded[trials["grid/l-room|lspi|0"]["definition"]][LSPI_ENTRY] == entry
    assert not any(k.startswith(fingerprint.ENTRY) for k in
                   recorded[trials["grid/l-room|oracle|0"]["definition"]])  # fmt: skip


@pytest.mark.slow
def test_an_entry_edited_after_the_run_refuses_a_resume_and_not_a_report(
    complete, tmp_path, capsys, monkeypatch
):
    folder = _copy(complete, tmp_path)
    _entries_dir(tmp_path, monkeypatch, "  gamma: 0.9\n", "  gamma: 0.5\n")
    before = _files(folder)
    assert main([*_resume(TINY, folder), "--seeds", "3"]) == 2
    err = _one_line(capsys)
    found = re.search(rf"{re.escape(LSPI_ENTRY)} ran with (.*); --suite .* gives (.*): a run", err)
    assert found and '"gamma": 0.9' in found.group(1) and '"gamma": 0.5' in found.group(2), err
    assert _files(folder) == before
    # its budget in the file is not what a suite trial runs (the suite's budget is): no refusal
    _entries_dir(tmp_path / "b", monkeypatch, "n_timesteps: 20000", "n_timesteps: 300")
    assert main(_resume(TINY, folder)) == 0
    # the rows were written with the old entry: what the files say now does not change them
    _entries_dir(tmp_path / "c", monkeypatch, "  gamma: 0.9\n", "  gamma: 0.5\n")
    assert main(["suite", "report", str(folder), "--reps", "50"]) == 0


@pytest.mark.slow
def test_a_folder_recorded_before_entries_resumes_and_records_them_for_new_trials(
    complete, tmp_path, capsys
):
    """v4's and older folders' definitions have no entry: the rest of each is compared."""
    folder = _copy(complete, tmp_path)
    stripped = {p: {k: v for k, v in d.items() if not k.startswith(fingerprint.ENTRY)}
                for p, d in fingerprint.read_definitions(folder).items()}  # fmt: skip
    fingerprint.write_definitions(
        folder, {fingerprint.fingerprint(d): d for d in stripped.values()}
    )
    with open(folder / TRIALS, newline="") as f:
        rows = list(csv.DictReader(f))
    for row in rows:  # each trial's fingerprint as it was recorded then
        row["definition"] = fingerprint.fingerprint(stripped[row["definition"]])
    with open(folder / TRIALS, "w", newline="") as f:
        w = csv.DictWriter(f, list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    assert main(["suite", "report", str(folder), "--reps", "50"]) == 0
    assert main([*_resume(TINY, folder), "--seeds", "3"]) == 0
    trials, now = read_trials(folder), fingerprint.read_definitions(folder)
    assert LSPI_ENTRY not in now[trials["grid/l-room|lspi|0"]["definition"]]
    assert LSPI_ENTRY in now[trials["grid/l-room|lspi|2"]["definition"]]
    assert check_tables(folder)[0].ok


# -- named things are checked before anything runs ------------------------------------------------
NAMES = [
    (("measures: [procrustes_error]", "measures: [graded_eror, procrustes_error]"),
     r"measures must name columns the embedding callback writes \(procrustes_error, .*"
     r"graded_error.*\); got 'graded_eror'\. Did you mean 'graded_error'"),
    (("policy: [a2c, ppo]", "policy: [a2c, ppoo]"), r"families\.policy: algo .*'ppoo'"),
    (("    quality: optimality\n    budget: {lspi: 800, policy: 600}\n  grid/l-room",
      "    quality: optimality\n    skip: {dqnn: no reason}\n    budget: {lspi: 800, policy: 600}"
      "\n  grid/l-room"),
     r"experiments\['grid/corridor'\]\.skip: algo .*got 'dqnn'\. Did you mean 'dqn'"),
    (("    starts: 10\n", "    starts: 10\n    hyperparams: {lspii: {gamma: 0.9}}\n"),
     r"experiments\['grid/l-room'\]\.hyperparams: algo must be one of .*got 'lspii'"),
    (("quality: optimality\n    budget: {lspi: 800, policy: 600}\n", "quality: optimalty\n"
      "    budget: {lspi: 800, policy: 600}\n"), r"quality must be one of .*got 'optimalty'"),
]  # fmt: skip


@pytest.mark.parametrize(("edit", "match"), NAMES, ids=["measure", "family", "skip",
                                                        "hyperparams", "quality"])  # fmt: skip
@pytest.mark.parametrize("action", ["list", "run"])
def test_a_misspelled_name_in_a_suite_file_fails_naming_the_key(
    tmp_path, capsys, edit, match, action
):
    bad = tmp_path / "bad.yml"
    bad.write_text(_edited(TINY.read_text(), *edit))
    argv = ["suite", action, "--suite", str(bad)]
    if action == "run":
        argv += ["-o", str(tmp_path / "out")]
    assert main(argv) == 2
    err = _one_line(capsys)
    assert re.search(match, err), err
    assert not (tmp_path / "out").exists()


def test_a_misspelled_hyperparameter_fails_before_a_trial(tmp_path, capsys):
    bad = tmp_path / "bad.yml"
    bad.write_text(_edited(TINY.read_text(), "    starts: 10\n",
                           "    starts: 10\n    hyperparams: {lspi: {gama: 0.9}}\n"))  # fmt: skip
    out = tmp_path / "out"
    assert main(["suite", "run", "--suite", str(bad), *SELECT, "-o", str(out)]) == 2
    err = _one_line(capsys)
    assert "experiments['grid/l-room'].hyperparams.lspi: " in err and "'gama'" in err, err
    assert "Did you mean 'gamma'" in err and not out.exists()


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda p: p.write_bytes(os.urandom(4096)), r"must be a YAML file; byte \d+ is not UTF-8"),
        (
            lambda p: p.mkdir(),
            r"--suite must be a suite YAML file or a shipped suite's name "
            r"\(geometry-v0, .*geometry-v3.*\); '.*' is a directory\.",
        ),
    ],
    ids=["random bytes", "a directory"],
)
def test_a_suite_path_that_is_no_suite_file_is_one_line(tmp_path, capsys, make, match):
    path = tmp_path / "suite.yml"
    make(path)
    assert main(["suite", "run", "--suite", str(path), "-o", str(tmp_path / "out")]) == 2
    assert re.search(match, _one_line(capsys))


def test_storage_that_cannot_be_written_is_refused_before_anything_runs(tmp_path, capsys):
    out = tmp_path / "out"
    assert (
        main(["suite", "run", "--suite", str(TINY), "--storage", "/proc/nope", "-o", str(out)]) == 2
    )
    err = _one_line(capsys)
    assert "--storage must be a folder that can be written" in err and "'/proc/nope'" in err
    assert not out.exists()


# -- one writer per folder ----------------------------------------------------------------------
@pytest.mark.slow
def test_a_second_driver_is_refused_naming_the_holder_and_a_stale_lock_is_taken(
    complete, tmp_path, capsys
):
    folder = _copy(complete, tmp_path)
    holder = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(120)"])
    host = socket.gethostname()
    lock = {"pid": holder.pid, "host": host, "since": "2026-01-01T00:00:00",
            "command": "smembed suite run ... --resume"}  # fmt: skip
    (folder / ".lock").write_text(json.dumps(lock))
    before = _files(folder)
    resume = ["suite", "run", "--suite", str(TINY), *SELECT, "-o", str(folder), "--resume",
              "--no-report", "--no-progress"]  # fmt: skip
    try:
        for argv in (resume, ["suite", "report", str(folder), "--reps", "50"]):
            assert main(argv) == 2
            err = _one_line(capsys)
            assert f"is being written by pid {holder.pid} on {host} (since " in err, err
        assert _files(folder) == before
    finally:
        holder.kill()
        holder.wait()
    assert main(resume) == 0  # the holder is gone: its lock is taken over, with a note
    err = capsys.readouterr().err
    assert f"-o {folder}: took over the lock of pid {holder.pid} on {host}, which is gone" in err
    assert not (folder / ".lock").exists()  # and released at the end


# -- the report's fix names the folder given ------------------------------------------------------
@pytest.mark.slow
def test_the_fix_of_a_damaged_copy_names_the_copy(complete, tmp_path, capsys):
    copy = _copy(complete, tmp_path)
    lines = (copy / "results.csv").read_bytes().splitlines(keepends=True)
    (copy / "results.csv").write_bytes(b"".join(lines[:-1]))  # a row of a finished trial gone
    assert main(["suite", "report", str(copy)]) == 2
    err = _one_line(capsys)
    fix = re.search(r"`(smembed suite run .*)` runs the damaged trials again", err).group(1)
    assert fix.endswith(f"-o {copy} --resume") and str(complete) not in fix, err
    argv = fix.split()[1:]  # the fix, followed: the copy is repaired, not the original
    assert main([*argv, "--no-report", "--no-progress"]) == 0
    assert check_tables(copy)[0].ok


# -- a failed learner is shown as failed, with its reason, in both report formats -----------------
BOOM = "RuntimeError: boom: this algorithm always fails"


def _add_failed(folder, algo, seeds, experiment):
    from smembed.benchmarks.suite.runner import write_trials

    trials = read_trials(folder)
    for seed in seeds:
        tid = f"{experiment}|{algo}|{seed}"
        trials[tid] = {"trial": tid, "experiment": experiment, "algo": algo, "seed": seed,
                       "status": "failed", "error": BOOM}  # fmt: skip
    write_trials(folder, trials)


def _board_rows(folder):
    lines = (folder / "leaderboard.md").read_text().splitlines()
    return {ln.split("|")[1].strip(): ln for ln in lines[2:] if ln.startswith("| ")}


@pytest.mark.slow
def test_a_failed_learner_is_shown_failed_with_its_reason_in_the_v0_report(complete, tmp_path):
    from smembed.benchmarks.suite.report import write_report

    folder = _copy(complete, tmp_path)
    _add_failed(folder, "exploding", [0, 1], "grid/l-room")
    _add_failed(folder, "lspi", [2], "grid/l-room")  # one failed trial beside done ones
    write_report(folder, reps=50)
    rows = _board_rows(folder)
    assert f"exploding (failed: {BOOM})" in rows, rows
    assert rows[f"exploding (failed: {BOOM})"].rstrip().endswith(f"0 done, 2 failed ({BOOM}) |")
    assert f"2 done, 1 failed ({BOOM})" in rows["lspi"]


def test_a_failed_learner_is_shown_failed_with_its_reason_in_the_competence_report(tmp_path):
    from smembed.benchmarks.suite.report import write_report
    from tests.benchmarks.suite.test_leaderboard import E, synthetic, write_folder

    rows, trials = synthetic()
    for seed in range(5):
        tid = f"{E}|exploding|{seed}"
        trials[tid] = {"trial": tid, "experiment": E, "algo": "exploding", "seed": str(seed),
                       "status": "failed", "error": BOOM}  # fmt: skip
    folder = write_folder(tmp_path / "run", rows, trials)
    write_report(folder, reps=50)
    board = _board_rows(folder)
    name = f"exploding (failed: {BOOM})"
    assert name in board and "not run: skipped everywhere" not in board[name], board
    assert board[name].rstrip().endswith("0 done, 5 failed |")
    short = (folder / "leaderboard-readme.md").read_text()  # the README's form says it too
    assert f"| {name} |" in short, short
