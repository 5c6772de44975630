"""The network of section 2.3: structure, parameter count, any map size."""

from __future__ import annotations

import numpy as np
import pytest

from repro.nn.model import build_model


@pytest.fixture(scope="module")
def model():
    return build_model()


def test_parameter_count_is_the_papers(model):
    # conv_1: 3*3*3*64 + 64 = 1,792; conv_2..conv_20: 19 * (3*3*64*64 + 64) = 19 * 36,928 = 701,632;
    # 20 batch norms of 64 channels: 20 * 4 * 64 = 5,120; deconv: 3*3*64*1 + 1 = 577; last batch norm: 4.
    # 1,792 + 701,632 + 5,120 + 577 + 4 = 709,125.
    assert model.count_params() == 709_125


def test_layer_sequence_matches_the_paper(model):
    kinds = [layer.__class__.__name__ for layer in model.layers[1:]]
    assert kinds == ["Conv2D", "BatchNormalization"] * 20 + [
        "Conv2DTranspose",
        "BatchNormalization",
        "Dropout",
    ]
    convs = [layer for layer in model.layers if layer.__class__.__name__ == "Conv2D"]
    assert all(c.filters == 64 and c.kernel_size == (3, 3) and c.padding == "same" for c in convs)
    assert all(c.activation.__name__ == "relu" for c in convs)
    deconv = model.get_layer("deconv")
    assert deconv.filters == 1 and deconv.activation.__name__ == "sigmoid"
    assert model.get_layer("dropout").rate == pytest.approx(0.1)
    assert convs[0].kernel_initializer.__class__.__name__ == "Orthogonal"


@pytest.mark.parametrize("shape", [(10, 10), (15, 15), (20, 20), (30, 30), (12, 17)])
def test_output_keeps_the_map_shape(model, shape):
    x = np.zeros((2, *shape, 3), np.float32)
    assert model(x, training=False).shape == (2, *shape, 1)
