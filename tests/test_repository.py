"""The repository itself: no training state in git (datasets and checkpoints are regenerated)."""

from __future__ import annotations

import json
import shutil
import subprocess

import pytest

from tests.conftest import ROOT


def tracked(*paths: str) -> list[str]:
    if shutil.which("git") is None or not (ROOT / ".git").exists():
        pytest.skip("not a git checkout")
    done = subprocess.run(["git", "ls-files", *paths], cwd=ROOT, capture_output=True, text=True, check=True)
    return done.stdout.split()


def test_nothing_under_runs_is_tracked():
    assert tracked("runs") == []


def test_no_dataset_is_tracked_except_the_authors_test_sets():
    data = [path for path in tracked("data") if path != "data/README.md"]
    assert data == ["data/authors/maze_10x10_figures.npz", "data/authors/maze_15x15_multi.npz"]


def test_the_package_declares_a_console_script_a_version_and_a_device_only_base(capsys):
    import importlib
    import tomllib

    import repro
    from repro.__main__ import main

    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    module, function = project["scripts"]["repro"].split(":")
    assert callable(getattr(importlib.import_module(module), function))
    assert sorted(d.split(">")[0] for d in project["dependencies"]) == ["ai-edge-litert", "numpy"]
    assert "tensorflow>=2.21" in project["optional-dependencies"]["pipeline"]
    assert main(["--version"]) == 0 and capsys.readouterr().out.strip() == f"repro {repro.__version__}"


@pytest.mark.parametrize(
    "document",
    ["README.md", "REPRODUCTION.md", *sorted(f"docs/{p.name}" for p in (ROOT / "docs").glob("*.md"))],
)
def test_benchmark_tables_quoted_in_the_documents_are_the_ones_the_benchmarks_wrote(document):
    """Between ``<!-- from results/X.md -->`` and ``<!-- end -->``, every table row is one of X's."""
    import re

    text = (ROOT / document).read_text()
    quotes = re.findall(r"<!-- from (results/[\w.]+) -->\n(.*?)<!-- end -->", text, flags=re.S)
    for source, body in quotes:
        written = set((ROOT / source).read_text().splitlines())
        rows = [line for line in body.splitlines() if line.startswith("|")]
        assert rows and all(row in written for row in rows), f"{document} quotes rows {source} does not hold"


LAYERS = {  # each layer imports only the ones below it (the guide's layers)
    "core": ("repro.core", "repro.config", "repro.files"),
    "data": ("repro.core", "repro.data", "repro.config", "repro.files"),
}


@pytest.mark.parametrize("layer", sorted(LAYERS))
def test_no_import_points_up_a_layer(layer):
    import ast

    for path in sorted((ROOT / "repro" / layer).rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            names = []
            if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                names = [node.module]
            elif isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            for name in names:
                if name.startswith("repro") and name != "repro":  # the package root: its version
                    assert name.startswith(LAYERS[layer]), f"{path.relative_to(ROOT)} imports {name}"


def test_the_windows_planner_reads_its_settings_from_the_config_passed_down():
    for path in sorted((ROOT / "repro" / "core" / "windows").glob("*.py")) + [ROOT / "repro/core/planner.py"]:
        assert "OURS" not in path.read_text(), path.name


def test_every_shipped_sidecar_says_how_to_plan_with_its_model():
    """Each sidecar's planning record, read back by the predictor, gives the plan its family's
    behaviour: the general model windows at every size, a paper model one pass within the window."""
    from repro.core.runtime import LiteRTPredictor

    manifest = json.loads((ROOT / "export" / "MANIFEST.json").read_text())
    for name, entry in manifest["models"].items():
        sidecars = [f for f in entry["files"] if f.endswith(".json")]
        three_d = name.startswith("fcn3d")
        assert len(sidecars) == (3 if three_d else 5), name  # 3D: no int8 files (CONV_3D is float only)
        for file in sidecars:
            planning = json.loads((ROOT / "export" / file).read_text())["planning"]
            general = name.startswith("fcn_20_general")
            family = "_3d" if three_d else name[len(f"fcn_{entry['size']}") :] or "paper"
            assert planning["family"] == family, file
            assert planning["trained_size"] == entry["size"] and planning["window"] >= entry["size"]
            assert planning["default_mode"] == ("windows" if general else "auto"), file
    general = LiteRTPredictor(ROOT / "export" / "fcn_20_general_float32_resizable.tflite")
    paper = LiteRTPredictor(ROOT / "export" / "fcn_10_float32_resizable.tflite")
    assert general.windows_everywhere and not paper.windows_everywhere and paper.window == 20
