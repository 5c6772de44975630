"""A run's compact carry between sessions (``repro.nn.compact``, issue 68): half the bytes, and a
run resumed from it trains on as one resumed from its float32 checkpoint does."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

from repro.files import InputError
from repro.nn.compact import CARRY, pack, unpack
from repro.nn.train import TrainOptions, train
from tests.conftest import tiny_config, tiny_dataset

TINY = tiny_config()


@pytest.fixture(scope="module")
def tiny_data(tmp_path_factory):
    return tiny_dataset(tmp_path_factory.mktemp("compact"), 120, seed=5)


def losses(run_dir):
    return [row["loss"] for row in json.loads((run_dir / "run_0" / "state.json").read_text())["history"]]


def test_a_run_resumed_from_its_compact_carry_trains_on_as_from_its_checkpoint(tiny_data, tmp_path):
    # paused after its first epoch (the first best one past the instant 0), unfinished
    options = TrainOptions(runs=1, epochs=4, verbose=0, backup_seconds=None, pause_after=0.0)
    train(tiny_data, tmp_path / "whole", TrainOptions(runs=1, epochs=4, verbose=0, backup_seconds=None), TINY)
    train(tiny_data, tmp_path / "float32", options, TINY)
    shutil.copytree(tmp_path / "float32", tmp_path / "source")
    pack(tmp_path / "source", tmp_path / "carry")
    unpack(tmp_path / "carry", tmp_path / "compact", config=TINY)
    checkpoint = (tmp_path / "float32" / "run_0" / "checkpoint.keras").stat().st_size
    assert (tmp_path / "carry" / CARRY).stat().st_size < 0.6 * checkpoint
    more = TrainOptions(runs=1, epochs=4, resume=True, verbose=0, backup_seconds=None)
    train(tiny_data, tmp_path / "float32", more, TINY)
    train(tiny_data, tmp_path / "compact", more, TINY)
    whole, exact, compact = (
        losses(tmp_path / "whole"),
        losses(tmp_path / "float32"),
        losses(tmp_path / "compact"),
    )
    assert len(compact) == len(exact) == len(whole) == 4 and compact[:1] == exact[:1]  # history carried
    # epochs 2 to 4: the carry's rounding moves the loss far less than a resume itself does
    # (another shuffle from the resumed epoch on) against the run that never stopped
    gap = np.abs(np.subtract(compact[1:], exact[1:])).max()
    print(f"losses: never stopped {whole}, float32 checkpoint {exact}, compact carry {compact}")
    assert gap <= 0.01 * max(exact[1:]), (compact, exact, whole)
    assert gap <= np.abs(np.subtract(exact[1:], whole[1:])).max() + 1e-6, (compact, exact, whole)


def test_a_finished_run_is_not_carried_and_a_folder_without_a_carry_is_refused(tiny_data, tmp_path):
    train(tiny_data, tmp_path / "done", TrainOptions(runs=1, epochs=1, verbose=0), TINY)
    with pytest.raises(InputError, match="has finished"):
        pack(tmp_path / "done", tmp_path / "carry")
    with pytest.raises(InputError, match="holds no carry.npz"):
        unpack(tmp_path / "nothing", tmp_path / "run", config=TINY)


def test_the_plateau_rule_stops_after_two_small_gains_and_only_then():
    from repro.nn.record import plateaued

    def rows(*shares):
        return [{"epoch": i + 1, "test": {"cleaned": {"within_10": s}}} for i, s in enumerate(shares)]

    assert plateaued(rows(95.2, 95.0, 94.8), 0.3)  # two epochs each gained less than 0.3
    assert plateaued(rows(90.0, 95.0, 95.2, 95.4), 0.3)  # the last two count
    assert not plateaued(rows(95.0, 95.5, 95.6), 0.3)  # the first of the two gained 0.5
    assert not plateaued(rows(95.0, 95.1), 0.3) and not plateaued(rows(95.2, 95.0, 94.8), None)


def test_a_run_with_a_plateau_rule_stops_there_and_says_so(tiny_data, tmp_path):
    options = TrainOptions(runs=1, epochs=10, verbose=0, score_maps=5, plateau=1000.0)
    summary = train(tiny_data, tmp_path / "run", options, TINY)
    run = summary["runs"][0]
    assert run["stopped_by"] == "plateau" and run["epoch"] == 3  # the first three scored epochs
    assert all("within_10" in row["test"]["cleaned"] for row in run["history"])


def test_a_model_trained_on_from_its_shipped_self_keeps_every_stage():
    from repro.nn.ship import continued_stages

    shipped = {
        "files": {"m.keras": "abc"},
        "epochs": {"0": 2},
        "wall_seconds": 10.0,
        "trained_on": {"0": [[1, "Zen 3"]]},
    }
    entry = {
        "files": {"m.keras": "def"},
        "epochs": {"0": 3},
        "wall_seconds": 5.0,
        "trained_on": {"0": [[1, "Zen 5"]]},
    }
    stages = continued_stages(shipped, entry, {"init": {"sha256": "abc"}}, "m")
    assert [s["epochs"] for s in stages] == [{"0": 2}, {"0": 3}]
    assert [s["trained_on"]["0"][0][1] for s in stages] == ["Zen 3", "Zen 5"]
    again = continued_stages(
        {**entry, "stages": stages}, {**entry, "epochs": {"0": 4}}, {"init": {"sha256": "def"}}, "m"
    )
    assert len(again) == 3  # a third stage after the two
    assert continued_stages(shipped, entry, {"init": {"sha256": "other"}}, "m") is None


def test_non_finite_numbers_are_refused_and_a_loss_gone_non_finite_stops_the_run(tiny_data, tmp_path):
    import math

    with pytest.raises(InputError, match="--path-weight must be a positive finite number, got inf"):
        train(tiny_data, tmp_path / "a", TrainOptions(runs=1, epochs=1, path_weight=math.inf), TINY)
    with pytest.raises(InputError, match="--plateau must be a finite number"):
        train(tiny_data, tmp_path / "b", TrainOptions(runs=1, epochs=1, plateau=math.nan), TINY)
    # a weight so large that the first batch's loss overflows float32: stopped, nothing kept of it
    with pytest.raises(InputError, match="the loss became non-finite in epoch 1, before any good epoch"):
        train(tiny_data, tmp_path / "c", TrainOptions(runs=1, epochs=2, verbose=0, path_weight=1e38), TINY)
    state = json.loads((tmp_path / "c" / "run_0" / "state.json").read_text())  # strict JSON
    assert (
        state["epoch"] == 0 and state["history"] == [] and state["stopped_by"] == "non-finite loss in epoch 1"
    )


def test_the_cli_refuses_inf_and_nan_for_its_number_options(capsys):
    from repro.__main__ import main

    for value in ("inf", "nan"):
        code = main(["train", "--data", "x.npz", "--out", "y", "--path-weight", value])
        assert code == 2 and "expected a finite number" in capsys.readouterr().err


def test_the_models_table_gives_each_stage_of_a_model_its_row():
    from repro.paper.tables import models_table

    stage = {
        "best_of_runs": 1,
        "best_run": 0,
        "best_epochs": {"0": 2},
        "epochs": {"0": 2},
        "best_val_accuracy": 0.9,
    }
    stage.update(
        wall_seconds=3600.0,
        hardware="CPU",
        precision={"0": [[1, "float32"]]},
        trained_on={"0": [[1, "Zen 3"]]},
    )
    later = {**stage, "epochs": {"0": 3}, "best_epochs": {"0": 3}, "trained_on": {"0": [[1, "Zen 5"]]}}
    table = models_table({"m": {**later, "stages": [stage, later]}, "n": stage}).splitlines()
    assert [row.split(" | ")[0] for row in table[2:]] == ["| m, stage 1 of 2", "| m, stage 2 of 2", "| n"]
    assert "Zen 3" in table[2] and "Zen 5" in table[3] and "| 3 | 3 |" in table[3]


def test_a_kill_after_the_commit_point_leaves_no_stale_best_weights(tiny_data, tmp_path):
    import keras

    from repro.nn.model import load_model
    from repro.nn.record import BEST_WEIGHTS

    paused = TrainOptions(runs=1, epochs=3, verbose=0, backup_seconds=None, pause_after=0.0)
    train(tiny_data, tmp_path, paused, TINY)  # epoch 1, its best, committed and checkpointed
    run_dir = tmp_path / "run_0"
    weights = keras.saving.load_model(run_dir / "checkpoint.keras").get_weights()
    stale = np.load(run_dir / BEST_WEIGHTS)
    np.savez(run_dir / BEST_WEIGHTS, *[np.zeros_like(stale[k]) for k in stale.files])  # the kill's leftover
    summary = train(tiny_data, tmp_path, TrainOptions(runs=1, epochs=1, resume=True, verbose=0), TINY)
    final = load_model(tmp_path / summary["model"]).get_weights()
    assert all(np.array_equal(a, b) for a, b in zip(final, weights))  # epoch 1's, not the leftover
