"""The maps ``plan`` reads: text, numbers, images, ``.npy``, MovingAI maps and scenario files."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest

from repro.core.astar import astar, path_length
from tests.plan_cli import ROOT_MAPS, run, write_formats

WALLS = np.array([[0, 0, 0, 0], [1, 1, 1, 0], [0, 0, 0, 0]], np.uint8)


@pytest.mark.parametrize("name", ["map.txt", "binary.txt", "map.npy", "map.png", "map.map"])
def test_every_map_format_reads_the_same_grid(tmp_path, name):
    from repro.data.mapio import read_map

    grid = write_formats(tmp_path)
    assert (read_map(tmp_path / name) == grid).all()


def test_the_shipped_rooms_map_reads_and_has_its_hand_counted_optimum():
    from repro.data.mapio import read_map

    grid = read_map(ROOT_MAPS / "rooms.txt")
    assert grid.shape == (10, 10) and grid[5, 4] == 0
    # (9,0) -> (9,1) -> (9,2) -> (9,3) -> (8,4) -> (7,4)... hand count: 3 straight, then a diagonal
    # to (8,4), up to (7,4), diagonal to (6,5), diagonal to (5,4): 4 + 3 * sqrt(2) = 8.243
    assert path_length(astar(grid, (9, 0), (5, 4))) == pytest.approx(4 + 3 * 2**0.5)


@pytest.mark.parametrize("mode", ["I;16", "P", "LA", "RGBA", "RGB", "1", "CMYK"])
def test_an_image_map_is_read_by_its_real_brightness_in_every_mode(tmp_path, mode):
    from PIL import Image

    from repro.data.mapio import read_map

    light = np.where(WALLS == 1, 0.125, 1.0)  # walls an eighth of white, as a 16-bit 8192 of 65535
    if mode == "I;16":
        image = Image.fromarray((light * 65535).astype(np.uint16))
        assert image.mode == "I;16"
    else:
        image = Image.fromarray((light * 255).astype(np.uint8), "L").convert(mode)
    image.save(tmp_path / "m.png" if mode != "CMYK" else tmp_path / "m.tif")
    assert np.array_equal(read_map(tmp_path / ("m.png" if mode != "CMYK" else "m.tif")), WALLS)


def test_a_transparent_pixel_is_an_obstacle_and_a_float_image_is_refused(tmp_path):
    from PIL import Image

    from repro.data.mapio import read_map
    from repro.files import InputError

    rgba = np.full((3, 4, 4), 255, np.uint8)
    rgba[..., 3][WALLS == 1] = 0  # white but transparent: unknown space
    Image.fromarray(rgba, "RGBA").save(tmp_path / "m.png")
    assert np.array_equal(read_map(tmp_path / "m.png"), WALLS)
    Image.fromarray(np.ones((3, 4), np.float32), "F").save(tmp_path / "f.tif")
    with pytest.raises(InputError, match="floating-point image"):
        read_map(tmp_path / "f.tif")


def test_a_picture_past_pillows_pixel_limit_is_one_line(tmp_path, monkeypatch, capsys):
    from PIL import Image

    Image.fromarray(np.full((20, 20), 255, np.uint8)).save(tmp_path / "big.png")
    monkeypatch.setattr(Image, "MAX_IMAGE_PIXELS", 100)  # 400 pixels: past twice the limit
    code, out, err = run(capsys, "--map", str(tmp_path / "big.png"), "--start", "0,0", "--goal", "19,19")
    assert code == 2 and out == "" and "more pixels than Pillow reads safely (100)" in err


@pytest.mark.parametrize(
    "name, make, message",
    [
        ("fifo.txt", lambda p: os.mkfifo(p), "is not a regular file"),
        ("empty.txt", lambda p: p.write_bytes(b""), "is empty"),
        ("map.npz", lambda p: np.savez(p, grid=np.zeros((3, 3))), "an .npz archive is a dataset"),
        ("map.webp", lambda p: p.write_bytes(b"RIFF"), "WebP is not read"),
        ("renamed.npy", lambda p: p.write_bytes(_npz_bytes()), "is an .npz archive, not one .npy array"),
        ("complex.npy", lambda p: np.save(p, np.zeros((3, 3), complex)), "dtype complex128 is not a grid"),
        ("records.npy", lambda p: np.save(p, np.zeros((3, 3), [("a", "i4")])), "is not a grid of 0 and 1"),
    ],
)
def test_a_map_file_that_is_no_map_says_what_it_is(tmp_path, capsys, name, make, message):
    make(tmp_path / name)
    code, out, err = run(capsys, "--map", str(tmp_path / name), "--start", "0,0", "--goal", "2,2")
    assert code == 2 and out == "" and message in err and len(err.strip().splitlines()) == 1


def _npz_bytes() -> bytes:
    import io

    buffer = io.BytesIO()
    np.savez(buffer, grid=np.zeros((3, 3)))
    return buffer.getvalue()


def test_an_unreadable_image_is_refused(tmp_path, capsys):
    (tmp_path / "broken.png").write_bytes(b"\x89PNG broken")
    code, _, err = run(capsys, "--map", str(tmp_path / "broken.png"), "--start", "0,0", "--goal", "1,1")
    assert code == 2 and "not a readable image" in err


def test_a_scenario_file_plans_every_task_against_its_listed_optimum(tmp_path, capsys):
    (tmp_path / "open.map").write_text("type octile\nheight 10\nwidth 10\nmap\n" + "..........\n" * 10)
    # x, y = column, row; the listed optima are the octile distances
    lines = [
        "version 1",
        "0\topen.map\t10\t10\t0\t0\t9\t9\t12.72792206",
        "0\topen.map\t10\t10\t0\t9\t5\t9\t5.00000000",
    ]
    (tmp_path / "open.map.scen").write_text("\n".join(lines) + "\n")
    argv = [
        "--map",
        str(tmp_path / "open.map"),
        "--scen",
        str(tmp_path / "open.map.scen"),
        "--corner-rule",
        "none",
    ]
    code, out, _ = run(capsys, *argv, "--json")
    summary = json.loads(out)
    assert code == 0 and summary["tasks"] == 2 and summary["found_by_network"] == 2
    assert [t["start"] for t in summary["paths"]] == [[0, 0], [9, 0]] and summary["paths"][1]["goal"] == [
        9,
        5,
    ]
    assert all(t["ratio"] >= 1 - 1e-9 for t in summary["paths"])
    code, out, _ = run(capsys, *argv)
    assert "2 tasks" in out and "found by the network: 2 (100.0 %)" in out
    code, _, err = run(capsys, *argv, "--start", "0,0")
    assert code == 2 and "give no --start" in err
    code, _, err = run(capsys, "--map", str(tmp_path / "open.map"))
    assert code == 2 and "give --start and --goal" in err


def write_open_scenarios(folder, name="open.map", size=(10, 10), separator="\t", field="9"):
    (folder / "open.map").write_text("type octile\nheight 10\nwidth 10\nmap\n" + "..........\n" * 10)
    line = separator.join(["0", name, str(size[0]), str(size[1]), "0", "0", field, "9", "12.72792206"])
    (folder / "open.map.scen").write_text(f"version 1\n{line}\n")
    return ["--map", str(folder / "open.map"), "--scen", str(folder / "open.map.scen")]


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"separator": " "}, "expected 9 (fields are separated by tabs)"),
        ({"field": "9.5"}, "must be integers"),
        ({"name": "other.map"}, "the scenario file is for other.map, not open.map"),
        ({"size": (12, 10)}, "lists maps of 12x10 (width x height), this map is 10x10"),
    ],
)
def test_a_scenario_file_for_another_map_or_with_bad_fields_is_one_line(tmp_path, capsys, kwargs, message):
    code, out, err = run(capsys, *write_open_scenarios(tmp_path, **kwargs))
    assert code == 2 and out == "" and message in err and len(err.strip().splitlines()) == 1


def test_a_scenario_file_plans_by_movingais_rule_and_names_it(tmp_path, capsys):
    argv = write_open_scenarios(tmp_path)
    code, out, _ = run(capsys, *argv)
    assert code == 0 and "corner rule none (as MovingAI's listed optima)" in out and "fallback" not in out
    code, out, _ = run(capsys, *argv, "--corner-rule", "paper", "--fallback", "astar")
    assert "corner rule paper (MovingAI's optima assume none)" in out and "with the astar fallback" in out


def test_text_layers_are_a_3d_map_for_2d_points_too_and_come_on_standard_input(tmp_path, capsys):
    import io

    from repro.data.mapio import read_map
    from tests.plan_cli import run

    layers = "..\n..\n\n#.\n..\n"
    (tmp_path / "l.txt").write_text(layers)
    assert read_map(tmp_path / "l.txt").shape == (2, 2, 2)  # not one tall 4 x 2 map (issue 66)
    code, _, err = run(capsys, "--map", str(tmp_path / "l.txt"), "--start", "0,0", "--goal", "1,1")
    assert code == 2 and "is a 3-D map: give --start and --goal as Z,ROW,COL" in err
    grid = read_map("-", stdin=io.StringIO(layers), dims=3)  # 3D text layers on standard input
    assert grid.shape == (2, 2, 2) and grid[1, 0, 0] == 1
    assert read_map("-", stdin=io.StringIO("..\n\n..\n")).shape == (2, 1, 2)
