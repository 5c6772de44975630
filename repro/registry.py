"""The model registry: which models are shipped, what each is, and the one rule for their file names.

A shipped model is ``{name}.keras`` with its TFLite variants ``{name}_{variant}.tflite`` in
``export/``; ``export/MANIFEST.json`` records each (size, dataset, runs). The paper's three
models are ``fcn_{n}`` (section 2.3); the models beyond the paper add a family suffix:
``_released`` (maps fitted to the authors' release), ``_multi`` (1-3 starts, section 4),
``_multi_released`` (both), ``_general`` (the mixture of ``repro.data.general``). A folder
without a manifest (a test's, a fresh training's) is read from the ``.keras`` files it holds.
No TensorFlow: the device layer and the CLI use it too.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from pathlib import Path

from repro.config import NETWORKS_3D, RESIZABLE_VARIANTS, VARIANTS
from repro.core.predictor import DEFAULT_WINDOW

# the paper's, then beyond it; "_general": maps a user draws (repro.data.general, issue 29)
FAMILIES = ("", "_released", "_multi", "_multi_released", "_general")
GENERAL = "_general"  # the family made for the maps a user draws: plan's default where shipped
# the TFLite files of every shipped 2D model
TFLITE_FILES = (*VARIANTS, *(f"{v}_resizable" for v in RESIZABLE_VARIANTS))
NAME = re.compile(r"^fcn_(\d+)(" + "|".join(f for f in FAMILIES if f) + ")?$")
# 3D models (issue 56): ``{network}_{n}``, family "_3d" (the text's widths) or "_3d_release"
FAMILIES_3D = {"fcn3d": "_3d", "fcn3d_release": "_3d_release"}
NAME_3D = re.compile(r"^(fcn3d|fcn3d_release)_(\d+)$")


def model_name(size: int, family: str = "") -> str:
    """``fcn_15``, ``fcn_15_released``, ...: the one place the naming rule lives."""
    if family not in FAMILIES:
        raise ValueError(f"unknown model family {family!r}")
    return f"fcn_{size}{family}"


def model_name_3d(size: int, network: str = "fcn3d") -> str:
    """``fcn3d_10``, ``fcn3d_release_10``: the 3D networks' names (``repro.nn.model.NETWORKS``)."""
    if network not in NETWORKS_3D:
        raise ValueError(f"unknown 3D network {network!r}")
    return f"{network}_{size}"


@dataclass(frozen=True)
class Model:
    """One shipped model: its name, map size, family and folder."""

    name: str
    size: int
    family: str
    folder: Path

    @property
    def keras(self) -> Path:
        return self.folder / f"{self.name}.keras"

    def tflite(self, variant: str) -> Path:
        if variant not in TFLITE_FILES:
            raise ValueError(f"unknown TFLite variant {variant!r}")
        return self.folder / f"{self.name}_{variant}.tflite"

    def has_tflite(self) -> bool:
        return all(self.tflite(v).is_file() for v in TFLITE_FILES)


def size_from_name(name: str) -> int | None:
    """The map size a model's name starts with (``fcn_20...`` -> 20), or None."""
    match = re.match(r"fcn_(\d+)", name) or re.match(r"fcn3d(?:_release)?_(\d+)", name)
    return int(match.group(1)) if match else None


def parse_name(name: str) -> tuple[int, str] | None:
    """(size, family) of a model name, or None where it does not follow the rule."""
    match = NAME.match(name)
    if match is None:
        match = NAME_3D.match(name)
        return (int(match.group(2)), FAMILIES_3D[match.group(1)]) if match else None
    return int(match.group(1)), match.group(2) or ""


def is_3d(family: str) -> bool:
    return family in FAMILIES_3D.values()


def family_of_file(path) -> str | None:
    """The family of a model file by its name (``fcn_20_general_float32.tflite`` ->
    ``"_general"``, ``fcn_15.keras`` -> ``""``), or None where the name follows no rule."""
    stem = Path(path).stem
    for variant in sorted(TFLITE_FILES, key=len, reverse=True):
        if stem.endswith(f"_{variant}"):
            stem = stem[: -len(variant) - 1]
            break
    parsed = parse_name(stem)
    return parsed[1] if parsed else None


def shipped(folder="export", dims: int = 2) -> dict[str, Model]:
    """Every model in ``folder`` by name: the manifest's where it lists them, else the ``.keras``
    files present; only those whose ``.keras`` file is there, and that plan in ``dims`` (2: the
    paper's models, every table of section 3; 3: the 3D ones)."""
    folder = Path(folder)
    manifest = folder / "MANIFEST.json"
    records = json.loads(manifest.read_text())["models"] if manifest.is_file() else {}
    names = set(records) | {path.stem for path in folder.glob("fcn*.keras")}
    models = {}
    for name in sorted(names):
        parsed = parse_name(name)
        if parsed is None or not (folder / f"{name}.keras").is_file() or is_3d(parsed[1]) != (dims == 3):
            continue
        size = int(records.get(name, {}).get("size") or parsed[0])
        models[name] = Model(name, size, parsed[1], folder)
    return models


def find(folder, size: int, family: str = "") -> Model | None:
    """The shipped model of ``size`` and ``family`` in ``folder``, if there is one."""
    return shipped(folder).get(model_name(size, family))


def planning_record(name: str, size: int) -> dict:
    """How to plan with a model, written into each of its sidecar JSON files (``repro export``)
    and read by ``repro.core.predictor``: its family, the size it trained on, the window of its
    passes on larger maps, and the mode ``auto`` takes (the general model: windows at every
    size, its finishing pays within one window too; the paper's: section 2.4's single pass)."""
    parsed = parse_name(name)
    family = parsed[1] if parsed else ""
    return {
        "family": family or "paper",
        "trained_size": int(size),
        "window": DEFAULT_WINDOW,
        "default_mode": "windows" if family == GENERAL else "auto",
    }
