"""The integer-ready rewrite (repro.nn.integer): the walk takes the same steps on the float model."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from repro.config import PAPER
from repro.data import dataset
from tests.conftest import ROOT


def _random_network(seed: int, head_offset: float):
    """A small FCN with random batch norms, negative scales included, and a chosen head offset;
    the same network in every process (its kernels start from Keras's seeded initializers)."""
    from repro.nn.model import build_model
    from repro.nn.train import set_seed

    set_seed(seed)
    model = build_model(dataclasses.replace(PAPER, conv_layers=4, filters=8))
    rng = np.random.default_rng(seed)
    for layer in model.layers:
        if layer.name.startswith("batch_norm_") and layer.name != "batch_norm_out":
            channels = layer.get_weights()[0].shape
            gamma = rng.choice([-1.0, 1.0], channels) * rng.uniform(0.5, 2.0, channels)
            layer.set_weights(
                [
                    gamma,
                    rng.normal(0, 0.5, channels),
                    rng.normal(0, 0.5, channels),
                    rng.uniform(0.5, 2, channels),
                ]
            )
        elif layer.name.startswith("conv_") or layer.name == "deconv":
            kernel, bias = layer.get_weights()
            layer.set_weights([kernel * 3, rng.normal(0, 1, bias.shape)])
    model.get_layer("batch_norm_out").set_weights(
        [np.ones(1) * 20, np.full(1, head_offset), np.zeros(1), np.ones(1)]
    )
    return model


@pytest.fixture(scope="module")
def maps():
    return dataset.build(10, 60, seed=5, workers=1)


def _both(model, maps):
    from repro.core.grid import encode_batch
    from repro.nn.integer import integer_ready
    from repro.nn.predict import keras_predictor

    x = encode_batch(maps.maps, maps.starts, maps.goals)
    folded, window = integer_ready(model)
    return keras_predictor(model)(x), keras_predictor(folded)(x), window


@pytest.mark.parametrize(
    "head_offset", [-0.5, 0.3], ids=["zero inside the sigmoid's range", "every cell above zero"]
)
def test_folded_network_keeps_order_and_zero_of_the_paper_head(maps, head_offset):
    original, folded, window = _both(_random_network(1, head_offset), maps)
    assert window["floor_shift"] == (head_offset >= 0)
    for y, out in zip(original.reshape(len(maps), -1), folded.reshape(len(maps), -1)):
        # Where the paper's output is above the walk's zero, so is the walk score, and vice versa.
        assert np.array_equal(y > 1e-5, out > 1e-5) or np.allclose(y[(y > 0) != (out > 0)], 0, atol=1e-5)
        # Never lower where y is higher. (Where float32 rounds y to a tie, the score may still
        # differ: the walk test below checks that this does not change a step.)
        order = np.lexsort((out, y))
        assert np.all(np.diff(out[order]) >= -1e-4)


@pytest.mark.parametrize("head_offset", [-0.5, 0.3])
def test_folded_network_walks_the_same_paths(maps, head_offset):
    from repro.paper.evaluate import score_paths

    original, folded, _ = _both(_random_network(2, head_offset), maps)
    assert score_paths(maps, original, 1)["paths"] == score_paths(maps, folded, 1)["paths"]


@pytest.mark.parametrize("name", ["fcn_10", "fcn_15"])
def test_folded_shipped_model_walks_the_same_paths(name):
    from repro.nn.model import load_model
    from repro.paper.evaluate import score_paths

    n = int(name.split("_")[1])
    test = dataset.test_split(n, limit=150)
    original, folded, window = _both(load_model(ROOT / "export" / f"{name}.keras"), test)
    a, b = score_paths(test, original, 1), score_paths(test, folded, 1)
    assert sum(p is not None for p in a["paths"]) >= 140  # a trained model: the walks mostly arrive
    assert a["paths"] == b["paths"]


def test_a_decreasing_head_is_refused():
    from repro.files import InputError
    from repro.nn.integer import head_window

    with pytest.raises(InputError, match="not increasing"):
        head_window(-1.0, 0.5)
    with pytest.raises(InputError, match="at or below 0"):
        head_window(1.0, -1.0)


def test_channel_caps_rescale_exactly_below_the_cap_and_clip_above_it(maps):
    from repro.core.grid import encode_batch
    from repro.nn.integer import activation_caps, integer_ready
    from repro.nn.predict import keras_predictor
    from repro.paper.evaluate import score_paths

    model = _random_network(3, -0.5)
    x = encode_batch(maps.maps, maps.starts, maps.goals)
    plain = keras_predictor(integer_ready(model)[0])(x)
    caps = activation_caps(model, x, 1.0)  # the maximum on these very maps: nothing is clipped
    assert len(caps) == 4 and all(c.shape == (8,) and (c > 0).all() for c in caps)
    capped = keras_predictor(integer_ready(model, caps)[0])(x)
    assert np.abs(capped - plain).max() < 1e-4
    assert score_paths(maps, capped, 1)["paths"] == score_paths(maps, plain, 1)["paths"]
    clipped = keras_predictor(integer_ready(model, activation_caps(model, x, 0.5))[0])(x)
    assert np.abs(clipped - plain).max() > 1e-3  # a median cap does clip
