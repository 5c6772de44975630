"""3D data and training end to end on tiny sets (issue 56), and training under MirroredStrategy."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from repro.core.grid import validate_path
from repro.data import dataset
from repro.files import InputError
from tests.conftest import ROOT

# Tests train the 3D network's shape at a tiny width and depth; the real one is 20 x 64 wide.
TINY_LAYERS, TINY_FILTERS, EPOCHS = 3, 8, 4


@pytest.fixture(scope="module")
def tiny3d(tmp_path_factory):
    path = tmp_path_factory.mktemp("tiny3d") / "tiny3d_6.npz"
    dataset.save(dataset.build(6, 40, seed=4, workers=1, dims=3), path)
    return path


def test_a_3d_set_holds_valid_astar_paths_and_records_its_layout(tiny3d):
    data = dataset.load(tiny3d)
    assert data.maps.shape == (40, 6, 6, 6) and data.starts.shape == (40, 1, 3)
    assert data.paths.shape == (40, 1, 6, 6, 6)
    manifest = data.manifest
    assert manifest["dims"] == 3 and manifest["generator"] == "columns"
    assert manifest["tie_break"] == "authors" and manifest["min_start_goal_distance"] == 3.0
    for i in range(5):
        start, goal = tuple(data.starts[i, 0]), tuple(data.goals[i])
        assert np.linalg.norm(np.subtract(start, goal)) >= 3.0
        cells = {tuple(int(v) for v in c) for c in np.argwhere(data.paths[i, 0])}
        assert start in cells and goal in cells and not data.maps[i][data.paths[i, 0] == 1].any()
    # a path map has as many cells as its A* path, and the A* path is a legal one
    from repro.core.astar import astar

    path = astar(data.maps[0], tuple(data.starts[0, 0]), tuple(data.goals[0]), tie_break="authors")
    assert validate_path(data.maps[0], path, path[0], path[-1]) and len(path) == data.paths[0, 0].sum()


def test_a_3d_set_does_not_depend_on_the_worker_count():
    one = dataset.build(5, 8, seed=9, workers=1, dims=3)
    two = dataset.build(5, 8, seed=9, workers=2, dims=3)
    assert np.array_equal(one.maps, two.maps) and np.array_equal(one.paths, two.paths)


def test_3d_options_that_have_no_meaning_are_refused():
    with pytest.raises(InputError, match="3D sets"):
        dataset.build(5, 8, seed=1, dims=3, multi=True)
    with pytest.raises(InputError, match="--dims"):
        dataset.build(5, 8, seed=1, dims=4)


@pytest.fixture(scope="module")
def one_device_run(tiny3d, tmp_path_factory):
    """The tiny 3D network trained in this process on its one CPU device: (folder, summary)."""
    from repro.config import PaperConfig
    from repro.nn.train import TrainOptions, train

    out = tmp_path_factory.mktemp("run3d")
    tiny = PaperConfig(conv_layers=TINY_LAYERS, filters=TINY_FILTERS)
    return out, train(tiny3d, out, TrainOptions(runs=1, epochs=EPOCHS, verbose=0), tiny)


def losses_of(run_dir) -> list[float]:
    return [row["loss"] for row in json.loads((run_dir / "run_0" / "state.json").read_text())["history"]]


def test_a_tiny_3d_model_trains_end_to_end_and_its_loss_falls(one_device_run):
    from repro.nn.model import load_model, network_of

    out, summary = one_device_run
    assert summary["network"] == "fcn3d" and summary["model"] == "fcn3d_6.keras"
    assert json.loads((out / "run_0" / "state.json").read_text())["network"] == "fcn3d"
    losses = losses_of(out)
    assert len(losses) == EPOCHS and losses[-1] < losses[0]
    model = load_model(out / "fcn3d_6.keras")
    assert network_of(model) == "fcn3d" and model.output_shape == (None, None, None, None, 1)


def test_a_finished_3d_run_ships_its_float_files_and_a_manifest_entry(one_device_run, tmp_path):
    from repro.nn.ship import ship
    from repro.registry import shipped

    out, _ = one_device_run
    record = ship(out, tmp_path)
    assert record["size"] == 6 and record["calibration"]["maps"] == 0
    assert sorted(record["files"]) == sorted(
        f"fcn3d_6{suffix}"
        for suffix in (
            ".keras",
            "_float32.tflite",
            "_float32.json",
            "_float16.tflite",
            "_float16.json",
            "_float32_resizable.tflite",
            "_float32_resizable.json",
        )
    )
    assert list(shipped(tmp_path, dims=3)) == ["fcn3d_6"] and shipped(tmp_path) == {}


def test_a_2d_network_is_refused_for_a_3d_set(tiny3d, tmp_path):
    from repro.nn.train import TrainOptions, train

    with pytest.raises(InputError, match="3D maps"):
        train(tiny3d, tmp_path / "run", TrainOptions(runs=1, epochs=1, network="fcn"))


DISTRIBUTED = f"""
import json, sys
import tensorflow as tf
devices = int(sys.argv[2])
if devices > 1:
    cpu = tf.config.list_physical_devices("CPU")[0]
    tf.config.set_logical_device_configuration(cpu, [tf.config.LogicalDeviceConfiguration()] * devices)
from repro.config import PaperConfig
from repro.nn.backend import distribution_strategy
from repro.nn.train import TrainOptions, train
strategy = distribution_strategy()
tiny = PaperConfig(conv_layers={TINY_LAYERS}, filters={TINY_FILTERS})
train(sys.argv[1], sys.argv[3], TrainOptions(runs=1, epochs={EPOCHS}, verbose=0), tiny)
state = json.load(open(sys.argv[3] + "/run_0/state.json"))
losses = [r["loss"] for r in state["history"]]
print(json.dumps({{"replicas": strategy.num_replicas_in_sync, "losses": losses}}))
"""


def test_training_under_mirrored_strategy_on_two_cpu_devices_falls_as_on_one(
    tiny3d, one_device_run, tmp_path
):
    done = subprocess.run(
        [sys.executable, "-c", DISTRIBUTED, str(tiny3d), "2", str(tmp_path / "run")],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    result = json.loads(done.stdout.strip().splitlines()[-1])
    assert result["replicas"] == 2
    two, one = result["losses"], losses_of(one_device_run[0])
    assert two[-1] < two[0], two
    # the same data and seed: the two end within a factor of two of each other
    assert 0.5 < two[-1] / one[-1] < 2.0, (one, two)


def test_a_run_started_from_a_smaller_maps_model_begins_at_its_weights(one_device_run, tmp_path):
    """--init (a curriculum): one epoch on a few maps moves the weights far less than the
    distance between the init's weights and a fresh network's."""
    from repro.config import PaperConfig
    from repro.nn.model import build_model, load_model
    from repro.nn.train import TrainOptions, train

    out, _ = one_device_run
    init = out / "fcn3d_6.keras"
    tiny = PaperConfig(conv_layers=TINY_LAYERS, filters=TINY_FILTERS)
    small = tmp_path / "tiny3d_5.npz"
    dataset.save(dataset.build(5, 20, seed=7, workers=1, dims=3), small)
    summary = train(small, tmp_path / "run", TrainOptions(runs=1, epochs=1, verbose=0, init=str(init)), tiny)
    assert summary["init"]["model"] == "fcn3d_6.keras" and len(summary["init"]["sha256"]) == 64
    kernel = [w for w in load_model(init).weights if "conv_2" in w.path and "kernel" in w.path][0].numpy()
    after = [w for w in load_model(tmp_path / "run" / "fcn3d_5.keras").weights if "conv_2" in w.path]
    fresh = [w for w in build_model(tiny, network="fcn3d").weights if "conv_2" in w.path]
    moved = np.abs(after[0].numpy() - kernel).max()
    assert moved < 0.2 * np.abs(fresh[0].numpy() - kernel).max()
    other = tmp_path / "run" / "fcn3d_5.keras"  # a run resumed under another --init is refused
    with pytest.raises(InputError, match="did not start from"):
        train(small, tmp_path / "run", TrainOptions(runs=1, epochs=1, resume=True, init=str(other)), tiny)


def test_an_init_model_of_another_network_is_refused_before_training(tiny3d, tmp_path):
    from repro.config import PaperConfig
    from repro.nn.model import build_model
    from repro.nn.train import TrainOptions, train

    tiny = PaperConfig(conv_layers=TINY_LAYERS, filters=TINY_FILTERS)
    three_d = tmp_path / "fcn3d_6.keras"
    build_model(tiny, network="fcn3d").save(three_d)
    two_d_set = tmp_path / "single_6.npz"
    dataset.save(dataset.build(6, 20, seed=1, workers=1), two_d_set)
    with pytest.raises(InputError, match="not a fcn model"):  # a 3D model cannot start a 2D run
        train(two_d_set, tmp_path / "run", TrainOptions(runs=1, epochs=1, init=str(three_d)), tiny)
    assert not (tmp_path / "run").exists()


def test_a_2d_model_starting_a_3d_run_is_inflated_and_answers_as_it_on_a_map_alike_on_every_floor(
    tiny3d, tmp_path
):
    from repro.config import PaperConfig
    from repro.core.grid import encode
    from repro.data.grids import random_map
    from repro.nn.model import build_model
    from repro.nn.train import TrainOptions, start_from, train

    tiny = PaperConfig(conv_layers=TINY_LAYERS, filters=TINY_FILTERS)
    two_d = build_model(tiny)
    rng = np.random.default_rng(3)
    for layer in two_d.layers:  # trained-looking statistics, so the check is not of zeros and ones
        layer.set_weights([w + rng.normal(0, 0.1, w.shape).astype(w.dtype) for w in layer.get_weights()])
    path = tmp_path / "fcn_6.keras"
    two_d.save(path)
    three_d, state = build_model(tiny, network="fcn3d"), {"run": 0}
    start_from(three_d, path, state)
    assert state["init"]["inflated"] is True
    x2 = encode(random_map(8, rng), [(0, 0)], (7, 7))[None]
    floors = 2 * (TINY_LAYERS + 1) + 1  # the middle floor lies beyond every layer's reach of the ends
    x3 = np.repeat(x2[:, None], floors, axis=1)
    middle = np.asarray(three_d(x3, training=False))[0, floors // 2]
    np.testing.assert_allclose(middle, np.asarray(two_d(x2, training=False))[0], atol=1e-4)
    summary = train(tiny3d, tmp_path / "run", TrainOptions(runs=1, epochs=1, verbose=0, init=str(path)), tiny)
    assert summary["init"]["inflated"] is True


def test_path_weights_weigh_path_cells_and_reach_the_loss(tiny3d, one_device_run, tmp_path):
    from repro.config import PaperConfig
    from repro.nn.train import TrainOptions, path_weights, train

    y = np.zeros((1, 2, 2, 2, 1), np.float32)
    y[0, 1, 0, 1, 0] = 1.0
    weights = path_weights(y, 5.0)
    assert weights.shape == (1, 2, 2, 2) and weights.sum() == 7 + 5 and weights[0, 1, 0, 1] == 5
    assert path_weights(y, None) is None
    tiny = PaperConfig(conv_layers=TINY_LAYERS, filters=TINY_FILTERS)
    summary = train(tiny3d, tmp_path, TrainOptions(runs=1, epochs=1, verbose=0, path_weight=50.0), tiny)
    state = json.loads((tmp_path / "run_0" / "state.json").read_text())
    assert state["path_weight"] == 50.0 and summary["path_weight"] == 50.0
    # the same seed and maps: path cells 50 times heavier make the first epoch's loss far larger
    assert losses_of(tmp_path)[0] > 1.5 * losses_of(one_device_run[0])[0]
    with pytest.raises(InputError, match="--path-weight"):
        train(tiny3d, tmp_path / "bad", TrainOptions(runs=1, epochs=1, path_weight=0.0), tiny)
