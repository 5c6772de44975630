"""Training (section 2.3) and the evaluation pipeline end to end, on tiny data."""

from __future__ import annotations

import dataclasses
import json
import os
import signal
import subprocess
import sys
import time

import pytest

from repro.data import dataset
from tests.conftest import ROOT, tiny_config, tiny_dataset

TINY = tiny_config()


@pytest.fixture(scope="module")
def tiny_data(tmp_path_factory):
    return tiny_dataset(tmp_path_factory.mktemp("tiny"), 60, seed=3)


def killed_run(run_dir, tiny_data, best_epoch: int, keep_best_weights: bool):
    """A float32 run killed after epoch 1, written by hand: checkpoint, state and maybe best weights."""
    from repro.nn.model import build_model, compile_model
    from repro.nn.record import BEST_WEIGHTS, new_state, save_best_weights
    from repro.nn.train import arrays

    run_dir.mkdir()
    data = dataset.load(tiny_data)
    x, y = arrays(data.split("train"))
    model = compile_model(build_model())
    model.fit(x[:64], y[:64], batch_size=64, epochs=1, verbose=0)
    model.save(run_dir / "checkpoint.keras")
    if keep_best_weights:
        save_best_weights(model, run_dir / BEST_WEIGHTS)
    state = new_state(0, 0, "float32", data.manifest["sha256"])
    state.update(epoch=1, best_val_accuracy=0.5, best_epoch=best_epoch, history=[{"epoch": 1}])
    (run_dir / "state.json").write_text(json.dumps(state))
    return state


def history(run_dir):
    return [row["epoch"] for row in json.loads((run_dir / "state.json").read_text())["history"]]


def test_tiny_end_to_end_train_and_evaluate(tiny_data, tmp_path, capsys):
    from repro.core.cpu import describe
    from repro.nn.train import TrainOptions, train

    out = tmp_path / "run"
    summary = train(tiny_data, out, TrainOptions(runs=2, epochs=2, verbose=0), TINY)
    assert summary["best_of"] == 2 and summary["size"] == 10
    assert (out / "fcn_10.keras").is_file() and (out / "summary.json").is_file()
    for r in range(2):
        state = json.loads((out / f"run_{r}" / "state.json").read_text())
        assert state["finished"] and state["epoch"] == 2 and state["stopped_by"] == "epoch cap"
        assert history(out / f"run_{r}") == [1, 2]
        assert not (out / f"run_{r}" / "checkpoint.keras").exists()
        assert [row["cpu"] for row in state["history"]] == [describe()] * 2
    assert summary["best_val_accuracy"] == max(s["best_val_accuracy"] for s in summary["runs"])

    from repro.__main__ import main
    from repro.api import open_predictor
    from repro.paper.evaluate import evaluate_single

    # evaluate prints what evaluate_single measures on the test split with the trained model.
    test = dataset.load(tiny_data).split("test")
    expected = evaluate_single(open_predictor(out / "fcn_10.keras"), test)["summary"]
    capsys.readouterr()
    code = main(
        ["evaluate", "--model", str(out / "fcn_10.keras"), "--data", str(tiny_data), "--split", "test"]
    )
    printed = json.loads(capsys.readouterr().out)
    assert code == 0 and printed["paths"] == expected["paths"] == len(test) > 0
    assert (printed["found"], printed["optimal"]) == (expected["found"], expected["optimal"])


@pytest.mark.slow
def test_resume_continues_a_killed_run_at_its_last_epoch(tiny_data, tmp_path):
    command = [
        sys.executable,
        "-m",
        "repro",
        "train",
        "--data",
        str(tiny_data),
        "--out",
        str(tmp_path),
        "--runs",
        "1",
        "--epochs",
        "5",
        "--resume",
        "--verbose",
        "0",
    ]
    env = dict(os.environ, TF_CPP_MIN_LOG_LEVEL="3")
    process = subprocess.Popen(command, cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    state_file = tmp_path / "run_0" / "state.json"
    deadline = time.time() + 300
    while time.time() < deadline and process.poll() is None:
        if state_file.exists() and json.loads(state_file.read_text())["epoch"] >= 1:
            break
        time.sleep(0.05)
    process.send_signal(signal.SIGKILL)
    process.wait()
    killed_at = json.loads(state_file.read_text())["epoch"]
    assert 1 <= killed_at < 5 and (tmp_path / "run_0" / "checkpoint.keras").exists()

    done = subprocess.run(command, cwd=ROOT, env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    assert f"resuming after epoch {killed_at}" in done.stdout
    state = json.loads(state_file.read_text())
    assert state["finished"] and state["epoch"] == 5
    assert history(tmp_path / "run_0") == [1, 2, 3, 4, 5]


@pytest.mark.slow
def test_precision_switch_keeps_weights_and_adam_state(tiny_data):
    import numpy as np

    from repro.nn.model import build_model, compile_model
    from repro.nn.train import arrays, switch_precision

    x, y = arrays(dataset.load(tiny_data).split("train"))
    saved = compile_model(build_model())
    saved.fit(x[:64], y[:64], batch_size=32, epochs=1, verbose=0)
    switched = switch_precision(saved, "mixed_bfloat16")
    assert switched.get_layer("conv_1").compute_dtype == "bfloat16"
    assert switched.get_layer("deconv").compute_dtype == "float32"
    assert int(switched.optimizer.iterations.numpy()) == 2
    for a, b in zip(switched.optimizer.variables, saved.optimizer.variables, strict=True):
        np.testing.assert_array_equal(np.asarray(a), np.asarray(b))
    for a, b in zip(switched.get_weights(), saved.get_weights(), strict=True):
        np.testing.assert_array_equal(a, b)
    # bfloat16 keeps about three significant digits through 20 blocks: close, not equal.
    full, half = saved.predict(x[:8], verbose=0), switched.predict(x[:8], verbose=0)
    assert switched.output.dtype == "float32" and 0 < np.abs(full - half).max() < 0.05


@pytest.mark.slow
def test_resumed_run_switches_precision_from_its_next_epoch(tiny_data, tmp_path):
    from repro.nn.model import load_model
    from repro.nn.train import TrainOptions, train

    killed_run(tmp_path / "run_0", tiny_data, best_epoch=1, keep_best_weights=True)

    options = TrainOptions(runs=1, epochs=3, resume=True, verbose=0, precision="mixed_bfloat16")
    summary = train(tiny_data, tmp_path, options)
    record = summary["runs"][0]
    assert record["epoch"] == 3 and record["precision"] == [[1, "float32"], [2, "mixed_bfloat16"]]
    shipped = load_model(tmp_path / "fcn_10.keras")
    assert shipped.get_layer("conv_1").compute_dtype == "float32"
    with pytest.raises(ValueError, match="precision"):
        train(tiny_data, tmp_path / "other", TrainOptions(runs=1, epochs=1, precision="float16"))


def test_finished_runs_are_not_redone_and_a_bad_resume_is_refused(tiny_data, tmp_path):
    from repro.nn.train import TrainOptions, train

    other = tmp_path / "other_12.npz"
    dataset.save(dataset.build(12, 60, seed=4, workers=1), other)
    train(tiny_data, tmp_path / "out", TrainOptions(runs=1, epochs=1, verbose=0), TINY)
    before = (tmp_path / "out" / "run_0" / "state.json").read_text()
    train(tiny_data, tmp_path / "out", TrainOptions(runs=1, epochs=1, resume=True, verbose=0), TINY)
    assert (tmp_path / "out" / "run_0" / "state.json").read_text() == before
    with pytest.raises(ValueError, match="stopped at the epoch cap of 1; .* --epochs 3 cannot extend it"):
        train(tiny_data, tmp_path / "out", TrainOptions(runs=1, epochs=3, resume=True, verbose=0), TINY)
    with pytest.raises(ValueError, match="--resume"):
        train(tiny_data, tmp_path / "out", TrainOptions(runs=1, epochs=1, verbose=0), TINY)
    with pytest.raises(ValueError, match="another dataset"):
        train(other, tmp_path / "out", TrainOptions(runs=1, epochs=2, resume=True, verbose=0), TINY)
    state_file = tmp_path / "out" / "run_0" / "state.json"
    state = json.loads(state_file.read_text())
    state_file.write_text(json.dumps(dict(state, finished=False)))
    with pytest.raises(ValueError, match="no checkpoint"):
        train(tiny_data, tmp_path / "out", TrainOptions(runs=1, epochs=2, resume=True, verbose=0), TINY)
    state_file.write_text("{not json")
    with pytest.raises(ValueError, match="state.json"):
        train(tiny_data, tmp_path / "out", TrainOptions(runs=1, epochs=2, resume=True, verbose=0), TINY)


def test_the_cpu_of_each_epoch_is_kept_as_segments_and_unrecorded_epochs_say_none():
    from repro.nn.record import cpu_segments

    rows = [{"epoch": 1}, {"epoch": 2}, *({"epoch": e, "cpu": c} for e, c in ((3, "A"), (4, "A"), (5, "B")))]
    assert cpu_segments({"history": rows}) == [[1, None], [3, "A"], [5, "B"]]
    assert cpu_segments({"history": [], "epoch": 63}) == [[1, None]]  # adopted from the manifest
    assert cpu_segments({"history": [], "epoch": 0}) == []  # a run that has not trained yet


@pytest.mark.slow
def test_a_run_carried_as_its_checkpoint_alone_resumes_only_from_its_best_epoch(tiny_data, tmp_path):
    from repro.core.cpu import describe
    from repro.nn.record import BEST_WEIGHTS, cpu_segments
    from repro.nn.train import TrainOptions, train

    run_dir = tmp_path / "run_0"
    state = killed_run(run_dir, tiny_data, best_epoch=0, keep_best_weights=False)
    options = TrainOptions(runs=1, epochs=2, resume=True, verbose=0)
    with pytest.raises(ValueError, match="best epoch 0 is not the checkpointed epoch 1"):
        train(tiny_data, tmp_path, options)
    (run_dir / "state.json").write_text(json.dumps(dict(state, best_epoch=1)))
    summary = train(tiny_data, tmp_path, options)
    assert summary["runs"][0]["epoch"] == 2 and (run_dir / BEST_WEIGHTS).is_file()
    # epoch 1 predates the CPU record (written by hand without one), epoch 2 names this machine
    assert cpu_segments(summary["runs"][0]) == [[1, None], [2, describe()]]


@pytest.mark.slow  # three short trainings: training plumbing, slow on 2 cores
def test_one_run_alone_waits_for_the_others_and_a_paused_run_carries_as_its_checkpoint(tiny_data, tmp_path):
    from repro.nn.record import BEST_WEIGHTS
    from repro.nn.train import TrainOptions, train

    out = tmp_path / "runs"
    # Run 1 alone, paused after its first epoch (always its best so far): nothing final is written.
    paused = train(tiny_data, out, TrainOptions(runs=2, epochs=2, only_run=1, pause_after=0.0, verbose=0))
    assert not paused["finished"] and paused["waiting_for"] == [0, 1]
    state = json.loads((out / "run_1" / "state.json").read_text())
    assert state["seed"] == 1 and state["epoch"] == 1 and state["best_epoch"] == 1 and not state["finished"]
    assert (out / "run_1" / "checkpoint.keras").is_file() and not (out / "run_0").exists()
    # Carried as its checkpoint and state.json alone, it resumes and finishes.
    (out / "run_1" / BEST_WEIGHTS).unlink()
    waiting = train(tiny_data, out, TrainOptions(runs=2, epochs=2, only_run=1, resume=True, verbose=0))
    assert waiting["waiting_for"] == [0] and history(out / "run_1") == [1, 2]
    assert not (out / "run_1" / "checkpoint.keras").exists() and not (out / "fcn_10.keras").exists()
    done = train(tiny_data, out, TrainOptions(runs=2, epochs=1, only_run=0, verbose=0))
    assert done["finished"] and done["best_of"] == 2 and (out / "fcn_10.keras").is_file()
    assert {r["seed"] for r in done["runs"]} == {0, 1}
    with pytest.raises(ValueError, match="--only-run must be in 0..1"):
        train(tiny_data, out, TrainOptions(runs=2, only_run=2, resume=True))


def test_the_pause_clock_runs_from_the_command_start_over_all_its_runs(tiny_data, tmp_path, monkeypatch):
    from repro.nn import train as training

    handed = []

    def one_run(run_dir, run, data, options, digest, config, pause_at=None, score=None):
        handed.append(pause_at)
        return {"finished": run == 0}  # run 0 finishes, run 1 pauses

    monkeypatch.setattr(training, "train_run", one_run)
    before = time.perf_counter()
    result = training.train(tiny_data, tmp_path / "runs", training.TrainOptions(runs=3, pause_after=600.0))
    after = time.perf_counter()
    # Run 1 gets the instant run 0 got, not 600 s from its own start; run 2 does not start.
    assert len(handed) == 2 and handed[0] == handed[1]
    assert before + 600 <= handed[0] <= after + 600
    assert not result["finished"] and result["waiting_for"] == [0, 1, 2]


def test_the_pause_comes_at_the_first_best_epoch_once_its_instant_has_passed(tmp_path):
    import keras

    from repro.nn.record import BEST_WEIGHTS, new_state
    from repro.nn.train import ResumableEarlyStopping

    model = keras.Sequential([keras.Input((2,)), keras.layers.Dense(1)])
    stopper = ResumableEarlyStopping(tmp_path, 10, new_state(0, 0, "float32", None), pause_at=0.0)
    stopper.set_model(model)
    stopper.on_train_begin()
    stopper.on_epoch_end(0, {"val_accuracy": 0.5})  # past the instant and the best: pause
    assert stopper.paused and model.stop_training and (tmp_path / BEST_WEIGHTS).is_file()
    stopper.paused = model.stop_training = False
    stopper.on_epoch_end(1, {"val_accuracy": 0.4})  # not a best epoch: no pause yet
    assert not stopper.paused and not model.stop_training and stopper.state["wait"] == 1
    later = ResumableEarlyStopping(tmp_path, 10, new_state(0, 0, "float32", None), time.perf_counter() + 3600)
    later.set_model(model)
    later.on_train_begin()
    later.on_epoch_end(0, {"val_accuracy": 0.9})
    assert not later.paused and not model.stop_training


@pytest.mark.parametrize("seed", ["-1", "4294967296"])
def test_a_seed_keras_cannot_take_is_one_line_and_leaves_no_run_folder(tiny_data, tmp_path, capsys, seed):
    from repro.__main__ import main

    out = tmp_path / "runs"
    code = main(["train", "--data", str(tiny_data), "--out", str(out), "--runs", "1", "--seed", seed])
    err = capsys.readouterr().err
    assert code == 2 and "--seed must be 0 to 4294967295 for 1 runs" in err and not out.exists()


@pytest.mark.slow  # three short trainings: training plumbing, slow on 2 cores
def test_a_shipped_best_of_one_becomes_run_0_of_the_best_of_more(tiny_data, tmp_path):
    import numpy as np

    from repro.nn.model import build_model, load_model
    from repro.nn.record import adopt_shipped
    from repro.nn.train import TrainOptions, train

    export = tmp_path / "export"
    export.mkdir()
    build_model().save(export / "fcn_10.keras")
    sha = dataset.load(tiny_data).manifest["sha256"]
    record = {
        "best_of_runs": 1,
        "best_run": 0,
        "best_val_accuracy": 0.999,  # better than any tiny run: run 0 stays the best
        "dataset_sha256": sha,
        "epochs": {"0": 12},
        "best_epochs": {"0": 2},
        "precision": {"0": [[1, "float32"]]},
        "stopped_by": {"0": "early stopping"},
        "wall_seconds": 60.0,
        "files": {"fcn_10.keras": "0" * 64},
    }
    (export / "MANIFEST.json").write_text(json.dumps({"models": {"fcn_10": record}}))
    out = tmp_path / "runs"
    state = adopt_shipped(export / "fcn_10.keras", out, tiny_data)
    assert state["finished"] and state["seed"] == 0 and (state["epoch"], state["best_epoch"]) == (12, 2)
    with pytest.raises(ValueError, match="already holds a run"):
        adopt_shipped(export / "fcn_10.keras", out, tiny_data)
    summary = train(tiny_data, out, TrainOptions(runs=2, epochs=1, only_run=1, verbose=0))
    assert summary["finished"] and summary["best_run"] == 0 and summary["best_of"] == 2
    shipped, final = load_model(export / "fcn_10.keras"), load_model(out / "fcn_10.keras")
    assert all(np.array_equal(a, b) for a, b in zip(shipped.get_weights(), final.get_weights(), strict=True))


@pytest.mark.parametrize("killed_in", [2])  # 1 works too (the backup alone, no checkpoint): 12 s more
def test_a_run_killed_within_an_epoch_starts_that_epoch_again_from_its_backup(
    tiny_data, tmp_path, capsys, killed_in, monkeypatch
):
    from repro.nn import resumable
    from repro.nn.train import TrainOptions, train

    real = resumable.ResumableEarlyStopping.on_train_batch_end

    def killed(self, batch, logs=None):
        real(self, batch, logs)
        if self.state["epoch"] + 1 == killed_in and batch == 0:
            raise KeyboardInterrupt  # a kill after the backup of the epoch's first batch

    monkeypatch.setattr(resumable.ResumableEarlyStopping, "on_train_batch_end", killed)
    options = TrainOptions(runs=1, epochs=2, verbose=0, backup_seconds=0.0)  # a backup every batch
    with pytest.raises(KeyboardInterrupt):
        train(tiny_data, tmp_path, options, TINY)
    run_dir = tmp_path / "run_0"
    state = json.loads((run_dir / "state.json").read_text())
    assert state["epoch"] == killed_in - 1 and (run_dir / "partial.keras").is_file()
    assert state["partial"]["epoch"] == killed_in and state["partial"]["batches"] == 1
    monkeypatch.setattr(resumable.ResumableEarlyStopping, "on_train_batch_end", real)
    capsys.readouterr()
    train(tiny_data, tmp_path, dataclasses.replace(options, resume=True), TINY)
    assert f"epoch {killed_in} again from its backup after batch 1" in capsys.readouterr().out
    state = json.loads((run_dir / "state.json").read_text())
    assert state["finished"] and state["epoch"] == 2 and "partial" not in state
    assert [row.get("resumed_after_batches") for row in state["history"]] == [
        1 if epoch == killed_in else None for epoch in (1, 2)
    ]
    assert not (run_dir / "partial.keras").exists()


def test_a_run_carried_as_its_backup_and_best_weights_goes_on_within_its_epoch(
    tiny_data, tmp_path, capsys, monkeypatch
):
    from repro.files import InputError
    from repro.nn import resumable
    from repro.nn.train import TrainOptions, train

    real = resumable.ResumableEarlyStopping.on_train_batch_end

    def killed(self, batch, logs=None):
        real(self, batch, logs)
        if self.state["epoch"] == 1 and batch == 0:
            raise KeyboardInterrupt  # within epoch 2, after its first batch's backup

    monkeypatch.setattr(resumable.ResumableEarlyStopping, "on_train_batch_end", killed)
    options = TrainOptions(runs=1, epochs=2, verbose=0, backup_seconds=0.0)
    with pytest.raises(KeyboardInterrupt):
        train(tiny_data, tmp_path, options, TINY)
    monkeypatch.setattr(resumable.ResumableEarlyStopping, "on_train_batch_end", real)
    run_dir = tmp_path / "run_0"
    (run_dir / "checkpoint.keras").unlink()  # the session carried the backup, not the checkpoint
    best = (run_dir / "best.weights.npz").read_bytes()
    (run_dir / "best.weights.npz").unlink()
    resumed = dataclasses.replace(options, resume=True)
    with pytest.raises(InputError, match="no checkpoint.keras .nor a backup within the next epoch"):
        train(tiny_data, tmp_path, resumed, TINY)  # without epoch 1's best weights: refused
    (run_dir / "best.weights.npz").write_bytes(best)
    capsys.readouterr()
    train(tiny_data, tmp_path, resumed, TINY)
    assert "epoch 2 again from its backup after batch 1" in capsys.readouterr().out
    state = json.loads((run_dir / "state.json").read_text())
    assert state["finished"] and state["epoch"] == 2 and state["history"][1]["resumed_after_batches"] == 1
