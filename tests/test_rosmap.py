"""ROS map_server maps and world coordinates (issue 44): hand-checked pixels, both directions."""

from __future__ import annotations

import json

import numpy as np
import pytest
from plan_cli import run

from repro.core.world import MapGeometry, occupancy_grid
from repro.data.mapio import read_map
from repro.data.rosmap import read_yaml
from repro.files import InputError

pytest.importorskip("yaml", reason="PyYAML is the maps extra (the Makefile's .venv installs it)")


def write_map(folder, pixels, image_mode="L", **meta) -> str:
    from PIL import Image

    Image.fromarray(np.asarray(pixels, np.uint8), image_mode).save(folder / "m.png")
    fields = {"image": "m.png", "resolution": 0.05, "origin": "[-1.0, 2.0, 0.0]", **meta}
    (folder / "m.yaml").write_text("".join(f"{k}: {v}\n" for k, v in fields.items()))
    return str(folder / "m.yaml")


# Hand-checked grey levels against the default thresholds (occupied 0.65, free 0.196):
# p = (255 - x) / 255. 254 -> 0.004 free; 205 -> 0.196 (just over 0.19608 > 0.196) unknown;
# 100 -> 0.608 unknown; 89 -> 0.651 occupied; 0 -> 1.0 occupied.
GREYS = [[254, 205, 100, 89, 0]]


def test_trinary_maps_read_by_map_servers_thresholds(tmp_path):
    ros = read_yaml(write_map(tmp_path, GREYS))
    assert ros.values.tolist() == [[0, -1, -1, 100, 100]]
    assert ros.grid.tolist() == [[0, 1, 1, 1, 1]] and ros.unknown.tolist() == [
        [False, True, True, False, False]
    ]
    free = read_yaml(write_map(tmp_path, GREYS), unknown="free")
    assert free.grid.tolist() == [[0, 0, 0, 1, 1]]


def test_negate_reads_white_as_occupied(tmp_path):
    ros = read_yaml(write_map(tmp_path, GREYS, negate=1))  # p = x / 255: 254 -> 0.996, 0 -> 0
    assert ros.values.tolist() == [[100, 100, -1, -1, 0]]


def test_thresholds_come_from_the_yaml(tmp_path):
    ros = read_yaml(write_map(tmp_path, GREYS, occupied_thresh=0.5, free_thresh=0.3))
    assert ros.values.tolist() == [[0, 0, 100, 100, 100]]  # 205 -> 0.196 free, 100 -> 0.608 occupied


def test_scale_mode_grades_between_the_thresholds_and_alpha_is_unknown(tmp_path):
    rgba = np.zeros((1, 3, 4), np.uint8)
    rgba[0, :, :3] = [[254] * 3, [100] * 3, [100] * 3]
    rgba[0, :, 3] = [255, 255, 0]
    ros = read_yaml(write_map(tmp_path, rgba, "RGBA", mode="scale"))
    # nav2's factor 100: p = 155 / 255 = 0.6078, (0.6078 - 0.196) / 0.454 = 0.907, x 100 -> 91
    assert ros.values.tolist() == [[0, 91, -1]]
    assert ros.grid.tolist() == [[0, 1, 1]]  # 91 >= 65: occupied; transparent: unknown


@pytest.mark.parametrize("suffix", [".png", ".pgm"])
def test_a_16_bit_picture_is_scaled_by_its_white_level_not_clipped(tmp_path, suffix):
    # grey 10280 of 65535 is 40 of 255: p = 215 / 255 = 0.843, occupied; 65535 is white, free
    levels = np.array([[10280, 65535, 10280]], ">u2")
    if suffix == ".png":
        from PIL import Image

        Image.fromarray(levels.astype(np.uint16)).save(tmp_path / "m.png")
    else:
        (tmp_path / "m.pgm").write_bytes(b"P5\n3 1\n65535\n" + levels.tobytes())
    (tmp_path / "m.yaml").write_text(f"image: m{suffix}\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\n")
    assert read_yaml(tmp_path / "m.yaml").values.tolist() == [[100, 0, 100]]


def test_raw_mode_takes_the_value_and_unknown_past_100(tmp_path):
    ros = read_yaml(write_map(tmp_path, [[0, 64, 65, 100, 101, 255]], mode="raw"))
    assert ros.values.tolist() == [[0, 64, 65, 100, -1, -1]]
    assert ros.grid.tolist() == [[0, 0, 1, 1, 1, 1]]


def test_colour_is_the_mean_of_the_channels(tmp_path):
    rgb = np.array([[[255, 255, 0], [0, 0, 255]]], np.uint8)  # means 170 (p 0.333) and 85 (p 0.667)
    assert read_yaml(write_map(tmp_path, rgb, "RGB")).values.tolist() == [[-1, 100]]


@pytest.mark.parametrize(
    "meta, message",
    [
        ({"origin": "[0.0, 0.0, 0.5]"}, "rotated by yaw 0.5"),
        ({"mode": "binary"}, "mode must be one of trinary, scale, raw"),
        ({"resolution": 0}, "positive number of metres"),
        ({"free_thresh": 0.8}, "free_thresh < occupied_thresh"),
        ({"image": "missing.png"}, "does not exist"),
        ({"image": "null"}, "image must be a picture's file name, got None"),
        ({"image": "5"}, "image must be a picture's file name, got 5"),
        ({"image": "[a, b]"}, "image must be a picture's file name"),
        ({"image": "sub"}, "is a directory, not a picture"),
        ({"image": "/dev/zero"}, "is not a regular file"),
        ({"negate": 0.5}, "negate is 0 or 1, got 0.5"),
        ({"resolution": "true"}, "resolution must be a number, got True"),
        ({"occupied_thresh": "high"}, "occupied_thresh must be a number"),
        ({"origin": "[0.0, 0.0]"}, r"origin is \[x, y, yaw\]"),
        ({"resolution": ".nan"}, "resolution must be a finite number"),
        ({"resolution": "1e"}, "resolution must be a number, got '1e'"),
    ],
)
def test_a_yaml_map_it_cannot_read_faithfully_is_one_line(tmp_path, meta, message):
    (tmp_path / "sub").mkdir()
    with pytest.raises(InputError, match=message):
        read_yaml(write_map(tmp_path, GREYS, **meta))


def test_a_picture_past_pillows_safe_size_is_one_line(tmp_path, monkeypatch):
    from PIL import Image

    path = write_map(tmp_path, [[255] * 40] * 40)
    monkeypatch.setattr(Image, "MAX_IMAGE_PIXELS", 100)  # 1600 pixels: past twice the limit
    with pytest.raises(InputError, match="more pixels than Pillow reads safely"):
        read_yaml(path)


def test_cells_and_metres_convert_both_ways():
    g = MapGeometry(0.05, -1.0, 2.0, rows=4, cols=6)
    # Row 0 is the top: its centre lies 3.5 cells above the origin.
    assert g.to_world((0, 0)) == pytest.approx((-0.975, 2.175))
    assert g.to_world((3, 5)) == pytest.approx((-0.725, 2.025))
    for row in range(4):
        for col in range(6):
            assert g.to_cell(*g.to_world((row, col))) == (row, col)
    assert g.to_cell(-1.0, 2.0) == (3, 0)  # the origin corner is the bottom-left cell's
    with pytest.raises(InputError, match="lies off the map"):
        g.to_cell(-1.01, 2.0)


def test_occupancy_rule_is_shared_by_the_reader_and_the_node():
    grid, unknown = occupancy_grid(np.array([[0, 64, 65, 100, -1]]))
    assert grid.tolist() == [[0, 0, 1, 1, 1]] and unknown.tolist() == [[False] * 4 + [True]]
    grid, _ = occupancy_grid(np.array([[0, 64, 65, 100, -1]]), occupied=90, unknown="free")
    assert grid.tolist() == [[0, 0, 0, 1, 0]]


def test_plan_reads_a_yaml_map_and_answers_in_metres(tmp_path, capsys):
    pixels = np.full((4, 6), 254, np.uint8)
    pixels[1, 2], pixels[2, 3] = 0, 205  # an obstacle and an unknown cell
    yaml_map = write_map(tmp_path, pixels)
    assert read_map(yaml_map).geometry == MapGeometry(0.05, -1.0, 2.0, 4, 6)
    argv = ["--map", yaml_map, "--runtime", "litert", "--json", "--fallback", "astar"]
    code, out, _ = run(capsys, *argv, "--start", "0,0", "--goal", "3,5")
    record = json.loads(out)
    with capsys.disabled():  # what pytest -s shows of the JSON
        print(json.dumps({k: record[k] for k in ("frame", "unknown_cells", "unknown_as")}))
        print(json.dumps(record["paths"][0]["path_world"]))
    path = record["paths"][0]
    assert code == 0 and record["unknown_cells"] == 1 and record["unknown_as"] == "obstacle"
    assert path["path_world"][0] == pytest.approx([-0.975, 2.175])
    assert path["path_world"][-1] == pytest.approx([-0.725, 2.025])
    assert [2, 3] not in path["path"]  # unknown: an obstacle
    code, out, _ = run(capsys, *argv, "--world", "--start=-0.97,2.17", "--goal=-0.72,2.03")
    assert code == 0 and json.loads(out)["paths"][0]["path"] == path["path"]
    code, _, err = run(capsys, "--map", yaml_map, "--start", "0.5,1", "--goal", "3,5")
    assert code == 2 and "metres X,Y need --world" in err
    code, _, err = run(capsys, "--map", yaml_map, "--world", "--start", "9.0,9.0", "--goal=-0.72,2.03")
    assert code == 2 and "lies off the map" in err


def test_png_onto_the_picture_a_yaml_map_names_is_refused_before_any_work(tmp_path, capsys):
    yaml_path = write_map(tmp_path, [[255] * 6] * 4)
    before = (tmp_path / "m.png").read_bytes()
    argv = ["--map", yaml_path, "--start", "0,0", "--goal", "3,5", "--png", str(tmp_path / "m.png")]
    code, _, err = run(capsys, *argv)
    assert code == 2 and "is the map's picture file" in err
    assert (tmp_path / "m.png").read_bytes() == before


def test_trinary_mode_averages_alpha_into_the_colour_as_map_server_does(tmp_path):
    # RGBA: (255, 255, 255, 0) -> mean 191.25, p = 0.25: unknown; opaque white: free;
    # (0, 0, 0, 0) -> mean 0: occupied. Grey + alpha (255, 0) -> mean 127.5, p = 0.5: unknown.
    rgba = np.array([[[255, 255, 255, 0], [255, 255, 255, 255], [0, 0, 0, 0]]], np.uint8)
    assert read_yaml(write_map(tmp_path, rgba, "RGBA")).values.tolist() == [[-1, 0, 100]]
    grey_alpha = np.array([[[255, 0], [255, 255]]], np.uint8)
    assert read_yaml(write_map(tmp_path, grey_alpha, "LA")).values.tolist() == [[-1, 0]]
    # by hand, map_io's (R + G + B + A) / 4 of a grey pixel, (3 grey + alpha) / 4 (issue 66):
    # (0, 255) an opaque black wall: 63.75, p = 0.75, occupied; (255, 100): 216.25, p = 0.152,
    # free (the half-and-half rule read both as unknown, p = 0.5 and 0.304)
    walls = np.array([[[0, 255], [255, 100]]], np.uint8)
    assert read_yaml(write_map(tmp_path, walls, "LA")).values.tolist() == [[100, 0]]
    # a palette picture with a transparent colour: that colour's alpha is 0
    from PIL import Image

    palette = Image.new("P", (2, 1))
    palette.putpalette([0, 0, 0, 255, 255, 255] + [0] * 762)
    palette.putdata([0, 1])
    palette.info["transparency"] = 1  # white is transparent: (765 + 0) / 4 = 191.25, unknown
    palette.save(tmp_path / "p.png", transparency=1)
    (tmp_path / "p.yaml").write_text("image: p.png\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\n")
    assert read_yaml(str(tmp_path / "p.yaml")).values.tolist() == [[100, -1]]


@pytest.mark.parametrize(
    "written, read", [("5e-2", 0.05), ("1E3", 1000.0), (".5", 0.5), ("+2", 2.0), ("2.", 2.0)]
)
def test_yaml_numbers_are_read_as_map_servers_yaml_cpp_reads_them(tmp_path, written, read):
    # PyYAML (YAML 1.1) takes "5e-2" and "+2" for strings; yaml-cpp, map_server's, for numbers
    assert read_yaml(write_map(tmp_path, GREYS, resolution=written)).geometry.resolution == read
