"""Reading maps from files: text grids, images, MovingAI ``.map``/``.scen``, ``.npy``.

Every reader returns an ``(rows, cols)`` uint8 array, 1 = obstacle, or raises ValueError naming
what is wrong with the file. MovingAI conventions (Sturtevant 2012) are in NOTES.md: ``.`` and
``G`` free, ``@ O T`` blocked, ``S`` (swamp) passable, ``W`` (water) blocked for a ground agent.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from repro.files import InputError

# read by Pillow
IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".gif", ".pgm", ".pbm", ".ppm", ".pnm", ".tif", ".tiff")

MOVINGAI_FREE = set(".GS")
MOVINGAI_BLOCKED = set("@OTW")
TEXT_FREE, TEXT_BLOCKED = set("0."), set("1#")


class GridMap(np.ndarray):
    """A map read from a file that places it in the world (a map_server YAML): the 0/1 grid,
    with ``geometry`` (``repro.core.world.MapGeometry``), ``unknown`` (the unknown cells) and
    ``unknown_as`` ("obstacle" or "free"). Any array made from it is a plain grid again."""

    geometry = None
    unknown = None
    unknown_as = None

    def __array_finalize__(self, obj):  # a slice or a copy has no geometry of its own
        pass


YAML_SUFFIXES = (".yaml", ".yml")


def read_map(path, stdin=None, unknown: str = "obstacle", dims: int = 2) -> np.ndarray:
    """Read any supported map file, chosen by its suffix (and header for ``.map``); ``-`` reads
    a text grid or a MovingAI map from ``stdin`` (standard input by default). A map_server YAML
    file gives a ``GridMap``, whose unknown cells are planned as ``unknown`` (obstacle or free).
    ``dims=3``: a 3D map, a (z, row, col) ``.npy`` array or a text file of layers separated by
    blank lines, the floor first (``parse_text_layers``)."""
    if dims == 3:
        return read_map_3d(path, stdin)
    if str(path) == "-":
        return text_map(_stdin_text(stdin), "standard input")
    path = Path(path)
    check_regular_file(path, "map file")
    suffix = path.suffix.lower()
    if suffix in OTHER_SUFFIXES:
        raise InputError(f"map file {path}: {OTHER_SUFFIXES[suffix]}")
    if suffix in YAML_SUFFIXES:
        from repro.data.rosmap import read_yaml

        ros = read_yaml(path, unknown)
        grid = ros.grid.view(GridMap)
        grid.geometry, grid.unknown, grid.unknown_as = ros.geometry, ros.unknown, unknown
    elif suffix == ".npy":
        grid = read_npy(path)
    elif suffix in IMAGE_SUFFIXES:
        grid = read_image(path)
    else:
        text = _read_text(path, "map file")
        grid = parse_movingai(text, path) if suffix == ".map" else text_map(text, path)
    if grid.size == 0:
        raise InputError(f"map file {path}: the map has no cells (shape {grid.shape[0]}x{grid.shape[1]})")
    return grid


def read_map_3d(path, stdin=None) -> np.ndarray:
    """A 3D map from a (z, row, col) ``.npy`` array or a text file of layers (``-``: text layers
    on standard input)."""
    if str(path) == "-":
        grid = parse_text_layers(_stdin_text(stdin), "standard input")
    else:
        path = Path(path)
        check_regular_file(path, "map file")
        two_d = (*YAML_SUFFIXES, *IMAGE_SUFFIXES, ".map")
        if path.suffix.lower() in two_d:  # read as text layers it would fail on its first letter
            raise InputError(
                f"map file {path} is a 2-D map ({path.suffix}); Z,ROW,COL points need a 3-D one "
                "(a (z, row, col) .npy array or text layers)"
            )
        if path.suffix.lower() == ".npy":
            grid = read_npy(path)
        else:
            grid = parse_text_layers(_read_text(path, "map file"), path)
    if grid.ndim != 3:
        raise InputError(f"map file {path} holds a 2-D map; Z,ROW,COL points need a 3-D one")
    return grid


def _stdin_text(stdin=None) -> str:
    stream = stdin or sys.stdin
    if stream is None:  # started with <&-
        raise InputError("--map - reads standard input, which is closed")
    return stream.read().lstrip("\ufeff")


def text_map(text: str, origin) -> np.ndarray:
    """A map in text: a MovingAI map (its ``type`` header), text layers separated by blank lines
    (a 3D map, ``parse_text_layers``: so 2D points on it get the 3D map's one line, issue 66),
    or one text grid."""
    if text.startswith("type "):
        return parse_movingai(text, origin)
    lines = text_lines(text)
    filled = [i for i, line in enumerate(lines) if line.strip(" \t")]
    if filled and any(not lines[i].strip(" \t") for i in range(filled[0], filled[-1])):
        return parse_text_layers(text, origin)  # a blank line between rows: layers
    return parse_text_grid(text, origin)


def parse_text_layers(text: str, origin="text") -> np.ndarray:
    """A 3D map in text: layers of rows as ``parse_text_grid`` reads them, separated by blank
    lines, z = 0 (the floor) first; every layer of the same shape."""
    layers, current = [], []
    for line in [*text_lines(text), ""]:
        if line.strip(" \t"):
            current.append(line)
        elif current:
            layers.append(parse_text_grid("\n".join(current), origin))
            current = []
    if not layers:
        raise InputError(f"{origin}: the map is empty")
    shapes = {layer.shape for layer in layers}
    if len(shapes) > 1:
        shown = ", ".join("x".join(map(str, s)) for s in sorted(shapes))
        raise InputError(f"{origin}: the layers differ in shape ({shown}); each is one z of a 3-D map")
    return np.stack(layers)


# Formats a user may try that are not maps here, and what to do instead.
OTHER_SUFFIXES = {
    ".npz": "an .npz archive is a dataset, not a map: save one 2-D array with numpy.save as .npy",
    ".webp": "WebP is not read: convert the picture to .png",
    ".svg": "a vector drawing is not read: rasterize it to .png, one pixel a cell",
}


def check_regular_file(path: Path, what: str) -> None:
    """Refuse, in words that say what it is, a path that is not a regular readable file."""
    if path.is_dir():
        raise InputError(f"{what} {path} is a directory")
    if not path.exists():
        raise InputError(f"{what} {path} does not exist")
    if not path.is_file():
        raise InputError(f"{what} {path} is not a regular file (a pipe or a device)")
    if path.stat().st_size == 0:
        raise InputError(f"{what} {path} is empty")


def _read_text(path: Path, what: str) -> str:
    try:
        return path.read_text(encoding="utf-8-sig")  # a byte-order mark is not a map cell
    except UnicodeDecodeError:
        raise InputError(f"{what} {path} is not text") from None
    except OSError as error:
        raise InputError(f"{what} {path} cannot be read: {error.strerror}") from None


def text_lines(text: str) -> list[str]:
    """Lines ended by ``\n`` (``\r\n`` too) only: ``str.splitlines`` would also end a line at
    ``\v``, ``\f``, U+0085 or U+2028, which are no line ends in a map file."""
    return [line.removesuffix("\r") for line in text.split("\n")]


def parse_text_grid(text: str, origin="text") -> np.ndarray:
    """Rows of ``0``/``1`` or ``.``/``#``; spaces between cells are allowed, blank lines skipped.
    Errors name the line and the column of the file, as an editor counts them."""
    lines = [(number, line) for number, line in enumerate(text_lines(text), start=1) if line.strip(" \t")]
    if not lines:
        raise InputError(f"{origin}: the map is empty")
    cells = [[(c, ch) for c, ch in enumerate(line, start=1) if ch not in " \t"] for _, line in lines]
    width, first = len(cells[0]), lines[0][0]
    grid = np.zeros((len(lines), width), dtype=np.uint8)
    for r, ((number, _), row) in enumerate(zip(lines, cells)):
        if len(row) != width:
            raise InputError(
                f"{origin}: line {number} has {len(row)} cells, line {first} has {width} (ragged rows)"
            )
        _fill(grid[r], row, TEXT_BLOCKED, TEXT_FREE, origin, f"line {number}")
    return grid


def _fill(out: np.ndarray, row, blocked, free, origin, where: str) -> None:
    """One row of (column, character) pairs into ``out``, 1 where blocked; unknown ones refused."""
    for i, (column, ch) in enumerate(row):
        if ch in blocked:
            out[i] = 1
        elif ch not in free:
            raise InputError(f"{origin}: unknown character {ch!r} at {where}, column {column}")


def parse_movingai(text: str, origin="map") -> np.ndarray:
    """A MovingAI ``.map``: ``type``, ``height``, ``width``, ``map``, then the rows."""
    lines = text_lines(text)
    header = {}
    for i, line in enumerate(lines):
        if line.strip() == "map":
            body = lines[i + 1 :]
            break
        key, _, value = line.partition(" ")
        header[key] = value.strip()
    else:
        raise InputError(f"{origin}: MovingAI map has no 'map' line")
    try:
        height, width = int(header["height"]), int(header["width"])
    except (KeyError, ValueError):
        raise InputError(f"{origin}: MovingAI map needs integer 'height' and 'width' lines") from None
    body = [row for row in body if row.strip()]
    if len(body) != height:
        raise InputError(f"{origin}: header says height {height}, found {len(body)} rows")
    grid = np.zeros((height, width), dtype=np.uint8)
    for r, row in enumerate(body):
        if len(row) != width:
            raise InputError(f"{origin}: map row {r + 1} has {len(row)} cells, header says width {width}")
        _fill(grid[r], enumerate(row, start=1), MOVINGAI_BLOCKED, MOVINGAI_FREE, origin, f"map row {r + 1}")
    return grid


def read_image(path: Path, threshold: float = 0.5) -> np.ndarray:
    """A picture, one pixel a cell, by its real brightness (0 black to 1 white): below
    ``threshold`` an obstacle. 8- and 16-bit grey, palette, RGB and CMYK are read as their
    brightness; a transparent pixel (alpha below half) is an obstacle, as unknown space is on a
    robot's map. Float images are refused: their scale is not known."""
    from PIL import Image, UnidentifiedImageError  # Pillow loads only for picture maps

    try:
        with Image.open(path) as image:
            frames = getattr(image, "n_frames", 1)
            if frames > 1:
                raise InputError(f"map file {path} holds {frames} pictures (frames or pages); a map is one")
            image.load()
            brightness, alpha = _brightness(image)
    except Image.DecompressionBombError:
        limit = Image.MAX_IMAGE_PIXELS
        raise InputError(f"map file {path} has more pixels than Pillow reads safely ({limit:,})") from None
    except (UnidentifiedImageError, OSError, SyntaxError):
        raise InputError(f"map file {path} is not a readable image") from None
    blocked = brightness < threshold
    if alpha is not None:
        blocked |= alpha < 0.5
    return blocked.astype(np.uint8)


def _brightness(image) -> tuple[np.ndarray, np.ndarray | None]:
    """(brightness, alpha or None), each 0..1, of a Pillow image in any mode it can hold."""
    if image.mode in ("I;16", "I;16L", "I;16B", "I;16N"):  # 16-bit grey (PNG's only deeper grey)
        return np.asarray(image, dtype=np.float64) / 65535.0, None
    if image.mode == "I":  # 32-bit integers (TIFF): white is the smallest usual level that holds them
        values = np.asarray(image, dtype=np.float64)
        white = next((level for level in (255.0, 65535.0, 2.0**32 - 1) if values.max() <= level), None)
        if white is None or values.min() < 0:
            raise InputError(f"map file {image.filename}: integer pixels outside 0..2^32-1")
        return values / white, None
    if image.mode == "F":
        raise InputError(f"map file {image.filename}: a floating-point image has no known white level")
    has_alpha = "A" in image.getbands() or "transparency" in image.info
    if has_alpha:
        rgba = np.asarray(image.convert("RGBA"), dtype=np.float64) / 255.0
        grey = np.asarray(image.convert("RGBA").convert("L"), dtype=np.float64) / 255.0
        return grey, rgba[..., 3]
    return np.asarray(image.convert("L"), dtype=np.float64) / 255.0, None


def read_npy(path: Path) -> np.ndarray:
    try:
        array = np.load(path, allow_pickle=False)
    except (ValueError, OSError, EOFError):
        raise InputError(f"map file {path} is not a readable .npy array") from None
    if not isinstance(array, np.ndarray):  # an .npz archive under a .npy name
        array.close()
        raise InputError(f"map file {path} is an .npz archive, not one .npy array")
    if array.dtype.kind not in "biuf":  # structured, complex, strings, objects: no 0/1 grid
        raise InputError(f"map file {path}: dtype {array.dtype} is not a grid of 0 and 1 numbers")
    if array.ndim not in (2, 3):
        shape = "x".join(str(v) for v in array.shape) or "a scalar"
        raise InputError(f"map file {path}: array must be 2-D (or 3-D: z, row, col), got shape {shape}")
    if not np.isin(array, (0, 1)).all():
        raise InputError(f"map file {path}: array must hold only 0 (free) and 1 (obstacle)")
    return array.astype(np.uint8)


@dataclass(frozen=True)
class Scenario:
    """One MovingAI ``.scen`` line, converted to (row, col) points."""

    bucket: int
    map_name: str
    start: tuple[int, int]
    goal: tuple[int, int]
    optimal_length: float


@dataclass(frozen=True)
class ScenarioFile:
    """A MovingAI ``.scen`` file: its tasks, and the map name and size each one names."""

    tasks: list
    map_names: set
    sizes: set  # (width, height) as the file lists them


def read_scenarios(path) -> ScenarioFile:
    """A MovingAI ``.scen`` file; its coordinates are (x, y) = (column, row)."""
    path = Path(path)
    check_regular_file(path, "scenario file")
    lines = text_lines(_read_text(path, "scenario file"))
    if not lines or not lines[0].startswith("version"):
        raise InputError(f"{path}: a .scen file starts with a 'version' line")
    if lines[0].split()[1:] not in (["1"], ["1.0"]):
        raise InputError(f"{path}: only MovingAI's version 1 is read, the file says {lines[0].strip()!r}")
    tasks, names, sizes = [], set(), set()
    for number, line in enumerate(lines[1:], start=2):
        if not line.strip():
            continue
        fields = line.split("\t")
        if len(fields) != 9:
            hint = " (fields are separated by tabs)" if len(line.split()) == 9 else ""
            raise InputError(
                f"{path}: line {number} has {len(fields)} tab-separated fields, expected 9{hint}"
            )
        bucket, name, width, height, sx, sy, gx, gy, optimal = fields
        try:
            numbers = [int(v) for v in (bucket, width, height, sx, sy, gx, gy)]
            length = float(optimal)
        except ValueError:
            raise InputError(
                f"{path}: line {number}: bucket, size and cells must be integers, the length a number"
            ) from None
        bucket, width, height, sx, sy, gx, gy = numbers
        if not (math.isfinite(length) and (length > 0 or (length == 0 and (sx, sy) == (gx, gy)))):
            raise InputError(
                f"{path}: line {number}: the listed optimal length must be a positive number "
                f"(0 only where start and goal are one cell), got {optimal.strip()!r}"
            )
        tasks.append(Scenario(bucket, name, (sy, sx), (gy, gx), length))
        names.add(Path(name).name)
        sizes.add((width, height))
    return ScenarioFile(tasks, names, sizes)


def check_scenarios(scenarios: ScenarioFile, map_path, grid: np.ndarray) -> list:
    """The tasks, where the file names this map and its size; else one line saying what differs."""
    rows, cols = grid.shape
    if scenarios.sizes and scenarios.sizes != {(cols, rows)}:
        listed = ", ".join(f"{w}x{h}" for w, h in sorted(scenarios.sizes))
        raise InputError(
            f"the scenario file lists maps of {listed} (width x height), this map is {cols}x{rows}"
        )
    name = Path(str(map_path)).name
    if str(map_path) != "-" and scenarios.map_names and name not in scenarios.map_names:
        raise InputError(f"the scenario file is for {', '.join(sorted(scenarios.map_names))}, not {name}")
    return scenarios.tasks
