"""Maps of a robot (not in the paper): occupancy values, and cells in metres of the map frame.

A ROS map (a ``map_server`` YAML file, or a live ``nav_msgs/OccupancyGrid``) gives each cell an
occupancy value, 0 free to 100 occupied and -1 unknown, and the grid a resolution and an origin.
``occupancy_grid`` turns the values into this project's 0/1 grid by one rule, the same for the
YAML reader (``repro.data.rosmap``) and the ROS node (``repro.ros``); ``MapGeometry`` turns
cells into metres and back. Image row 0 is the top of the map; the origin is the bottom-left
corner of the bottom-left cell, as map_server reads it. numpy only: the node runs on a device.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from repro.files import InputError

UNKNOWN_AS = ("obstacle", "free")  # what an unknown cell is planned as; obstacle by default
OCCUPIED_PERCENT = 65  # map_server's default occupied_thresh (0.65), as an occupancy value


def occupancy_grid(values: np.ndarray, occupied: int = OCCUPIED_PERCENT, unknown: str = "obstacle"):
    """(grid, unknown cells) of occupancy ``values`` in image order: 1 where a value is at least
    ``occupied`` (0-100), and where it is unknown (-1, or past 100) unless ``unknown="free"``."""
    if unknown not in UNKNOWN_AS:
        raise InputError(f"unknown cells are planned as one of {', '.join(UNKNOWN_AS)}, got {unknown!r}")
    if not 0 <= occupied <= 100:
        raise InputError(f"the occupied threshold is an occupancy value 0-100, got {occupied}")
    values = np.asarray(values, dtype=np.int16)
    unknown_cells = (values < 0) | (values > 100)
    grid = (values >= occupied) & ~unknown_cells
    if unknown == "obstacle":
        grid |= unknown_cells
    return grid.astype(np.uint8), unknown_cells


@dataclass(frozen=True)
class MapGeometry:
    """Where a map's cells lie in metres: ``resolution`` a cell, ``origin`` the (x, y) of the
    bottom-left corner of the bottom-left cell, ``rows`` to count rows from the top."""

    resolution: float
    origin_x: float
    origin_y: float
    rows: int
    cols: int

    def __post_init__(self):
        if not (math.isfinite(self.resolution) and self.resolution > 0):
            raise InputError(f"a map's resolution is a positive number of metres, got {self.resolution}")
        if not (math.isfinite(self.origin_x) and math.isfinite(self.origin_y)):
            raise InputError(f"a map's origin is finite, got ({self.origin_x}, {self.origin_y})")

    def to_world(self, cell) -> tuple[float, float]:
        """The centre of cell (row, col) in metres: x = ox + (col + 0.5) res,
        y = oy + (rows - 1 - row + 0.5) res."""
        row, col = cell
        return (
            self.origin_x + (col + 0.5) * self.resolution,
            self.origin_y + (self.rows - 1 - row + 0.5) * self.resolution,
        )

    def to_cell(self, x: float, y: float, name: str = "point") -> tuple[int, int]:
        """The cell (row, col) holding the point (x, y) in metres, refused off the map."""
        if not (math.isfinite(x) and math.isfinite(y)):
            raise InputError(f"{name} ({x}, {y}) is not a finite point in metres")
        col = math.floor((x - self.origin_x) / self.resolution)
        from_bottom = math.floor((y - self.origin_y) / self.resolution)
        row = self.rows - 1 - from_bottom
        if not (0 <= row < self.rows and 0 <= col < self.cols):
            width, height = self.cols * self.resolution, self.rows * self.resolution
            raise InputError(
                f"{name} ({x:g}, {y:g}) m lies off the map: x {self.origin_x:g} to "
                f"{self.origin_x + width:g}, y {self.origin_y:g} to {self.origin_y + height:g}"
            )
        return row, col

    def path_to_world(self, path) -> list[list[float]]:
        return [list(self.to_world(cell)) for cell in path]


def check_yaw(yaw: float, origin: str) -> None:
    """A rotated map is refused: its cells would not be axis-aligned in the map frame."""
    if not math.isfinite(yaw) or abs(yaw) > 1e-9:
        raise InputError(f"{origin}: a map rotated by yaw {yaw:g} is not read; rotate the image instead")


def yaw_of(x: float, y: float, z: float, w: float) -> float:
    """The rotation about z of a quaternion (a ROS pose's orientation)."""
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def headings(points) -> list[float]:
    """Each (x, y) point's yaw toward the next one, in radians; the last keeps the one before's
    (a single point: 0). What a controller follows along a path, as nav2's planners give it."""
    yaws = [math.atan2(b[1] - a[1], b[0] - a[0]) for a, b in zip(points, points[1:])]
    return yaws + yaws[-1:] if yaws else [0.0] * len(points)
