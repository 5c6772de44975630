"""Helpers of the ``plan`` command's tests: a small text map and a way to run the command."""

from __future__ import annotations

import numpy as np

from repro.__main__ import main
from tests.conftest import ROOT

ROOT_MAPS = ROOT / "tests" / "maps"

TEXT = """\
..........
..##......
...#......
...#..#...
......#...
..........
"""


def run(capsys, *argv):
    code = main(["plan", *argv])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def run_on_text(capsys, folder, model, *extra):
    """``plan`` on TEXT from (0,0) to (5,9) with ``model``."""
    (folder / "m.txt").write_text(TEXT)
    return run(
        capsys,
        "--map",
        str(folder / "m.txt"),
        "--start",
        "0,0",
        "--goal",
        "5,9",
        "--model",
        str(model),
        *extra,
    )


def write_formats(folder):
    grid = np.array([[1 if ch == "#" else 0 for ch in line] for line in TEXT.split()], np.uint8)
    (folder / "map.txt").write_text(TEXT)
    (folder / "binary.txt").write_text("\n".join(" ".join(str(v) for v in row) for row in grid))
    np.save(folder / "map.npy", grid)
    from PIL import Image

    Image.fromarray(((1 - grid) * 255).astype(np.uint8)).save(folder / "map.png")
    rows = ["".join("@" if v else "." for v in row) for row in grid]
    (folder / "map.map").write_text(
        f"type octile\nheight {len(rows)}\nwidth {len(rows[0])}\nmap\n" + "\n".join(rows)
    )
    return grid
