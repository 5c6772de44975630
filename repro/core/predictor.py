"""The network of section 2.3 as the planner sees it: a predictor that knows its own file.

One convention for every runtime: encoded maps (B, n, m, 3) float32 in, output maps (B, n, m)
out. A ``Predictor`` also says what the planner must know before it predicts: the file and its
sha256, the runtime (``backend``, which sizes the memory check), the map shape a fixed-size file
takes (``map_shape``, None where any shape goes), whether a batch runs in one call, and the
window of ``--mode windows``. LiteRT (``repro.core.runtime``) and Keras (``repro.nn.predict``)
subclass it; ``FunctionPredictor`` wraps a plain function (an oracle in tests). numpy only.
"""

from __future__ import annotations

import hashlib
import json
import time
from functools import cached_property
from pathlib import Path

import numpy as np

from repro.files import InputError, sha256_file

# Not in the paper: our choice. A model's windows (repro.core.windows) see at most this many cells a
# side unless its sidecar says otherwise: the largest size the paper trained on.
DEFAULT_WINDOW = 20


class Predictor:
    """Encoded maps (B, n, m, 3) to output maps (B, n, m); subclasses set the facts below."""

    path: Path | None = None  # the model file, None for an in-memory model
    backend: str = "function"  # "litert", "openvino", "keras" or "function": the runtime
    precision: str | None = None  # the arithmetic: "f32", "bf16" or "int8"; None where unknown
    map_shape: tuple[int, int] | None = None  # the shape a fixed-size file takes; None: any
    batches: bool = True  # whether a batch of maps runs in one call
    dims: int | None = None  # the maps it plans: 2 (row, col) or 3 (z, row, col); None: unknown

    def __call__(self, x: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    @property
    def resizable(self) -> bool:
        return self.map_shape is None

    @cached_property
    def planning(self) -> dict:
        """How to plan with this model, as its sidecar JSON says (``repro.registry.planning_record``,
        written by ``repro export``): family, trained size, window, default mode. A ``.keras``
        file reads the sidecar of its resizable float32 file beside it; a model without one plans
        by the defaults (``DEFAULT_WINDOW``, mode ``auto``'s single pass within the window)."""
        if self.path is None:
            return {}
        path = Path(self.path)
        sidecars = [path.with_suffix(".json"), path.with_name(f"{path.stem}_float32_resizable.json")]
        for sidecar in sidecars if path.suffix == ".keras" else sidecars[:1]:
            if sidecar.is_file():
                try:
                    record = json.loads(sidecar.read_text())
                    return dict(record.get("planning") or {})
                except (OSError, ValueError, AttributeError, TypeError):
                    # a broken sidecar would plan by other settings without a word (issue 55)
                    raise InputError(
                        f"{sidecar} is not a readable sidecar JSON (repro export writes it anew)"
                    ) from None
        return {}

    @property
    def window(self) -> int:
        """The window side of ``--mode windows``: the side a fixed-size file takes, else its
        sidecar's window, else ``DEFAULT_WINDOW``."""
        if self.map_shape is not None:
            return min(self.map_shape)
        return int(self.planning.get("window", DEFAULT_WINDOW))

    @property
    def windows_everywhere(self) -> bool:
        """Whether mode auto plans through windows at every map size: where the sidecar's default
        mode is ``windows`` (the general model, made for the maps a user draws, whose finishing
        pays within the window too). A paper model keeps section 2.4's single pass there."""
        return self.planning.get("default_mode") == "windows"

    @cached_property
    def sha256(self) -> str | None:
        return sha256_file(self.path) if self.path is not None else None

    @property
    def name(self) -> str:
        return str(self.path) if self.path is not None else self.backend


class FunctionPredictor(Predictor):
    """A plain batch function as a predictor: any map shape, one call per batch."""

    def __init__(self, function, name: str = "function"):
        self.function, self.backend = function, name

    def __call__(self, x: np.ndarray) -> np.ndarray:
        return np.asarray(self.function(x), dtype=np.float32)


def fixed_shape_error(predictor: Predictor, shape) -> InputError:
    """The one line for a map that a fixed-size file cannot take (a larger one: a smaller one is
    padded, ``Padded``)."""
    name = predictor.path.name if predictor.path is not None else predictor.name
    fixed, given = ("x".join(str(int(v)) for v in s) for s in (predictor.map_shape, shape))
    return InputError(
        f"{name} takes maps of at most {fixed} cells (smaller ones are padded with obstacles), "
        f"got a {given} map: use a resizable file (*_float32_resizable.tflite)"
    )


def _inner(name: str):
    return property(lambda self: getattr(self.inner, name), doc=f"the inner predictor's {name}")


class Layer(Predictor):
    """A predictor around another, ``inner``: every fact of the model (its file, runtime, shape,
    batching, arithmetic, dimension, sidecar) is the inner one's, and ``each_view`` passes its
    views on. Each cross-cutting layer (``Padded``, ``Counted``, ``repro.core.budget.Budgeted``,
    ``repro.core.views.Views``, ``Kept``) is the few lines it adds on top."""

    path, backend, map_shape = _inner("path"), _inner("backend"), _inner("map_shape")
    batches, precision, dims = _inner("batches"), _inner("precision"), _inner("dims")
    planning, sha256 = _inner("planning"), _inner("sha256")

    def __init__(self, inner: Predictor):
        self.inner = inner

    def __call__(self, x: np.ndarray) -> np.ndarray:
        return self.inner(x)

    def each_view(self, x: np.ndarray, symmetries=None) -> np.ndarray:
        return self.inner.each_view(x, symmetries)


class Kept(Layer):
    """``inner`` whose outputs are kept and given again for the same maps (``__call__``, and
    ``each_view`` with the same views): the newest ``entries`` of them, within ``budget_bytes``.
    The one cache of the predictor's layers: ``make paper``'s averaged and chosen readings of the
    same maps, and the 3D table's readings of the same passes, predict once. Over a ``Views`` of
    several views, ``__call__`` averages the kept ``each_view`` as ``Views`` does (float64, then
    float32), so a reading scores the same whichever came first."""

    count = property(lambda self: getattr(self.inner, "count", 1), doc="the inner views' count")

    def __init__(self, inner: Predictor, budget_bytes: int = 1 << 30, entries: int | None = None):
        super().__init__(inner)
        self.budget, self.entries, self.hits = budget_bytes, entries, 0
        self._kept: dict = {}

    def _get(self, key, compute) -> np.ndarray:
        if key in self._kept:
            self.hits += 1
            self._kept[key] = self._kept.pop(key)  # the newest last
            return self._kept[key]
        out = self._kept[key] = compute()
        while len(self._kept) > 1 and (
            (self.entries is not None and len(self._kept) > self.entries)
            or sum(v.nbytes for v in self._kept.values()) > self.budget
        ):
            self._kept.pop(next(iter(self._kept)))
        return out

    @staticmethod
    def _key(kind: str, x: np.ndarray, symmetries=None) -> tuple:
        x = np.ascontiguousarray(x, dtype=np.float32)
        views = None if symmetries is None else tuple(symmetries)
        return kind, views, x.shape, hashlib.sha256(x.tobytes()).digest()

    def __call__(self, x: np.ndarray) -> np.ndarray:
        if self.count > 1:
            return np.mean(self.each_view(x), axis=0, dtype=np.float64).astype(np.float32)
        return self._get(self._key("call", x), lambda: self.inner(x))

    def each_view(self, x: np.ndarray, symmetries=None) -> np.ndarray:
        return self._get(self._key("views", x, symmetries), lambda: self.inner.each_view(x, symmetries))


class Padded(Layer):
    """A fixed-size file on smaller maps: each map padded with obstacles to the file's shape (as
    the windows pad theirs), its output cut back. Maps of the file's shape pass as they are."""

    def __call__(self, x: np.ndarray) -> np.ndarray:
        shape = tuple(x.shape[1:-1])  # (rows, cols), or (z, rows, cols)
        if self.map_shape is None or shape == tuple(self.map_shape):
            return self.inner(x)
        if len(shape) != len(self.map_shape) or any(s > f for s, f in zip(shape, self.map_shape)):
            raise fixed_shape_error(self, shape)
        padded = np.zeros((len(x), *self.map_shape, x.shape[-1]), np.float32)
        padded[..., 0] = 1.0  # channel 0 is the obstacle map (repro.core.grid.encode)
        inside = (slice(None), *(slice(0, s) for s in shape))
        padded[inside] = x
        return self.inner(padded)[inside]


def as_predictor(predictor) -> Predictor:
    """A ``Predictor`` as it is; a plain function wrapped."""
    return predictor if isinstance(predictor, Predictor) else FunctionPredictor(predictor)


class Counted(Layer):
    """Another predictor, with the maps it predicted, its calls and the seconds it spent counted."""

    def __init__(self, inner: Predictor):
        super().__init__(inner)
        self.maps, self.calls, self.seconds = 0, 0, 0.0

    def __call__(self, x: np.ndarray) -> np.ndarray:
        return self._counted(self.inner, x)

    def each_view(self, x: np.ndarray, symmetries=None) -> np.ndarray:
        """The inner ``repro.core.views.Views``' outputs view by view (``symmetries``: some of
        them), counted as one pass."""
        return self._counted(lambda x: self.inner.each_view(x, symmetries), x)

    def add(self, other: Counted) -> None:
        """Count what ``other`` counted too (the windows' one-view plans of the chosen reading)."""
        self.maps, self.calls, self.seconds = (
            self.maps + other.maps,
            self.calls + other.calls,
            self.seconds + other.seconds,
        )

    def _counted(self, function, x: np.ndarray) -> np.ndarray:
        clock = time.perf_counter()
        y = function(x)
        self.seconds += time.perf_counter() - clock
        self.maps += len(x)
        self.calls += 1
        return y
