"""ROS ``map_server`` maps (not in the paper): a YAML file beside a PGM or PNG picture.

The YAML names ``image`` (relative to the YAML file), ``resolution``, ``origin`` [x, y, yaw],
``negate``, ``occupied_thresh``, ``free_thresh`` and ``mode`` (trinary, scale or raw). The
picture is read by map_server's own rule: grey as the mean of the colour channels x (0-255),
p = (255 - x) / 255 (x / 255 with ``negate: 1``), then by mode:

- trinary (the default): occupied (100) where p > occupied_thresh, free (0) where
  p < free_thresh, unknown (-1) between;
- scale: the same ends, 100 (p - free) / (occupied - free) between, rounded, unknown where
  transparent (nav2's map_io; ROS 1's map_server used 99);
- raw: the value x itself, unknown past 100.

The occupancy values become the grid by ``repro.core.world.occupancy_grid``: occupied from 65
(map_server's default threshold), unknown cells obstacles unless asked otherwise. A rotated
map (non-zero yaw) is refused. PyYAML parses the YAML (the ``maps`` extra).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from repro.core.world import MapGeometry, check_yaw, occupancy_grid
from repro.files import InputError

MODES = ("trinary", "scale", "raw")
DEFAULTS = {"negate": 0, "occupied_thresh": 0.65, "free_thresh": 0.196, "mode": "trinary"}


@dataclass(frozen=True)
class RosMap:
    """A map_server map: occupancy values (image order), the 0/1 grid, its geometry."""

    values: np.ndarray  # int16: 0-100, -1 unknown
    grid: np.ndarray
    unknown: np.ndarray  # bool: the unknown cells
    unknown_as: str
    geometry: MapGeometry


def image_of(path) -> Path | None:
    """The picture a map_server YAML file names, resolved beside it; None where the YAML names
    none it can read (``read_yaml`` says why when the map is read)."""
    path = Path(path)
    try:
        image = Path(_metadata(path)["image"])
    except (InputError, KeyError, TypeError):
        return None
    return image if image.is_absolute() else path.parent / image


def read_yaml(path, unknown: str = "obstacle") -> RosMap:
    """A map_server YAML file and its picture, by map_server's rule (the module docstring)."""
    path = Path(path)
    meta = _metadata(path)
    image_path = Path(meta["image"])
    if not image_path.is_absolute():
        image_path = path.parent / image_path
    if image_path.is_dir():
        raise InputError(f"{path}: its image {image_path} is a directory, not a picture")
    if image_path.exists() and not image_path.is_file():
        raise InputError(f"{path}: its image {image_path} is not a regular file (a pipe or a device)")
    if not image_path.is_file():
        raise InputError(f"{path}: its image {image_path} does not exist")
    grey, alpha = _pixels(image_path)
    values = occupancy_values(grey, alpha, meta)
    grid, unknown_cells = occupancy_grid(values, unknown=unknown)
    origin = meta["origin"]
    geometry = MapGeometry(meta["resolution"], origin[0], origin[1], *grid.shape)
    return RosMap(values, grid, unknown_cells, unknown, geometry)


def occupancy_values(grey: np.ndarray, alpha: np.ndarray | None, meta: dict) -> np.ndarray:
    """map_server's occupancy value of each pixel (grey, the mean of its colour, and alpha, 0-255)."""
    if meta["mode"] == "raw":
        values = grey.round().astype(np.int16)
        values[values > 100] = -1
        return values
    if meta["mode"] == "trinary" and alpha is not None:
        # map_server averages every channel, alpha too, in trinary mode (nav2's map_io and ROS
        # 1's image_loader read each pixel as R, G, B and alpha, a grey picture's grey thrice), so
        # a transparent white pixel reads as grey and an opaque black one as a wall (issue 66)
        grey = (3 * grey + alpha) / 4
    p = grey / 255.0 if meta["negate"] else (255.0 - grey) / 255.0
    occupied, free = meta["occupied_thresh"], meta["free_thresh"]
    values = np.full(grey.shape, -1, np.int16)
    if meta["mode"] == "scale":
        between = np.rint(100.0 * (p - free) / (occupied - free)).astype(np.int16)  # nav2's factor
        values = np.where((p >= free) & (p <= occupied), between, values)
    values[p > occupied] = 100
    values[p < free] = 0
    if meta["mode"] == "scale" and alpha is not None:
        values[alpha < 255] = -1
    return values


def _metadata(path: Path) -> dict:
    import yaml  # the maps extra: loads only for a YAML map

    try:
        meta = yaml.safe_load(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as error:
        raise InputError(f"map file {path} cannot be read: {error}") from None
    except yaml.YAMLError as error:
        raise InputError(f"{path} is not YAML: {str(error).splitlines()[0]}") from None
    if not isinstance(meta, dict):
        raise InputError(f"{path}: a map_server YAML file is a mapping with image, resolution, origin")
    missing = [key for key in ("image", "resolution", "origin") if key not in meta]
    if missing:
        raise InputError(f"{path}: a map_server YAML file needs {', '.join(missing)}")
    meta = {**DEFAULTS, **meta}
    if not isinstance(meta["image"], str) or not meta["image"]:
        raise InputError(f"{path}: image must be a picture's file name, got {meta['image']!r}")
    for key in ("resolution", "occupied_thresh", "free_thresh"):
        meta[key] = _number(path, key, meta[key])
    if meta["negate"] not in (0, 1) or isinstance(meta["negate"], float) and not meta["negate"].is_integer():
        raise InputError(f"{path}: negate is 0 or 1, got {meta['negate']!r}")
    meta["negate"] = int(meta["negate"])
    if not isinstance(meta["origin"], list) or len(meta["origin"]) != 3:
        raise InputError(f"{path}: origin is [x, y, yaw], got {meta['origin']!r}")
    origin = [_number(path, "origin", v) for v in meta["origin"]]
    check_yaw(origin[2], str(path))
    meta["origin"] = origin
    if meta["mode"] not in MODES:
        raise InputError(f"{path}: mode must be one of {', '.join(MODES)}, got {meta['mode']!r}")
    if not 0 <= meta["free_thresh"] < meta["occupied_thresh"] <= 1:
        raise InputError(f"{path}: thresholds must satisfy 0 <= free_thresh < occupied_thresh <= 1")
    return meta


# A number as map_server's yaml-cpp reads one (a C++ stream's double): PyYAML reads YAML 1.1,
# where "5e-2" (no dot) and "+2" are strings, yaml-cpp reads them as numbers (issue 66).
CPP_DOUBLE = re.compile(r"[+-]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?")


def _number(path: Path, key: str, value) -> float:
    """A YAML number as map_server reads it (YAML's true and false are no numbers here, nor is
    anything not finite), or one line naming the key."""
    if isinstance(value, str) and CPP_DOUBLE.fullmatch(value.strip()):
        value = float(value.strip())
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise InputError(f"{path}: {key} must be a number, got {value!r}")
    if not math.isfinite(value):
        raise InputError(f"{path}: {key} must be a finite number, got {value!r}")
    return float(value)


def _pixels(path: Path) -> tuple[np.ndarray, np.ndarray | None]:
    """Grey (the mean of the colour channels, 0-255) and alpha (0-255, None where the picture
    has none: an alpha band, or a palette's or a grey picture's transparent colour)."""
    from PIL import Image, UnidentifiedImageError

    try:
        with Image.open(path) as image:
            image.load()
            if image.mode.startswith("I;16") or (image.mode == "I" and image.format == "PPM"):
                # 16-bit grey: Pillow holds a PNG's or a PGM's levels on 0-65535 (a PGM's maxval
                # scaled to it); convert() would clip them to 0-255, so every dark wall turned
                # white. Scaled by the white level instead, Netpbm's rule.
                return np.asarray(image, dtype=np.float64) * 255.0 / 65535.0, None
            has_alpha = "A" in image.getbands() or "transparency" in image.info
            mode = "RGBA" if has_alpha else "RGB"
            pixels = np.asarray(image.convert(mode), dtype=np.float64)
    except Image.DecompressionBombError:
        limit = Image.MAX_IMAGE_PIXELS
        raise InputError(f"map image {path} has more pixels than Pillow reads safely ({limit:,})") from None
    except (UnidentifiedImageError, OSError, SyntaxError):
        raise InputError(f"map image {path} is not a readable picture") from None
    grey = pixels[..., :3].mean(axis=2)
    return grey, (pixels[..., 3] if has_alpha else None)
