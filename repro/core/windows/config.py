"""The windows planner's settings, one frozen record passed down (not in the paper: our choices).

``WindowsConfig`` is a field of ``repro.core.planner.PlanOptions``; ``plan_windows`` hands it to
``WindowRun``, and every step reads its settings there. The distances derived from the window
are its properties, computed in one place. ``Level`` tells the caller's map from a coarse one.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from enum import Enum

from repro.core.predictor import DEFAULT_WINDOW  # where a model's window is read; re-exported
from repro.files import InputError, OptionError

__all__ = ["DEFAULT_WINDOW", "Level", "ROUTES", "WindowsConfig"]
# route: by the map's true distances (repro.core.windows.abstract), or the network's own plan on
# the pooled map (repro.core.windows.coarse)
ROUTES = ("graph", "pooled")


class Level(Enum):
    """Which map a step works on: the caller's, or a coarse one planned for its route. Only the
    caller's map keeps outputs, gets the finishing's lines and the exit search."""

    TOP = "top"
    COARSE = "coarse"


@dataclass(frozen=True)
class WindowsConfig:
    """Every setting of ``repro.core.windows`` (its ``__init__`` tells the algorithm they steer)."""

    window: int | None = None  # window side; None: the predictor's (its sidecar's, or DEFAULT_WINDOW)
    margin: int = 2  # cells kept between each pass's goal and its window's far edge
    commit: int = 8  # receding window: steps of each pass's walk kept before the next pass
    slack: float = 0.05  # receding window: a walk this much longer than the straight line tries nearer
    symmetries: tuple = (0, 4, 2, 6)  # views of a window tried in turn (repro.core.views.turn)
    tries: int = 3  # receding window: free cells tried near each pass's goal before a shorter lookahead
    replans: int = 3  # receding window: coarse routes planned again per path when every window fails
    tighten: bool = True  # finishing: a second sweep of windows along the path, kept where shorter
    straighten: bool = True  # finishing: stretches replaced by straight lines where legal and shorter
    batched: bool = True  # stations: window goals fixed along the coarse route, their windows one batch
    station_spacing: int = 9  # stations: cells between those goals, so each window has room round its leg
    search: bool = True  # exit search: where the windows find no way (repro.core.windows.search)
    search_levels: int = 1  # exit search: a leg no view walks searched again with tiles half the size
    # with no corner cutting, a stuck walk read by the paper's rule, its corners rounded (passes)
    round_corners: bool = True
    # with no corner cutting, the windows plan by the paper's rule and round the corners after
    learnt_rule: bool = True
    # the route: "graph", by the map's true distances (repro.core.windows.abstract, HPA*'s
    # abstract graph, built once a map); "pooled", the network's own route on the pooled map
    route: str = "graph"
    cluster: int | None = None  # graph route: the clusters' side; None: abstract.cluster_side(window)
    # graph route: cells between stations (None: a pass's reach), and the finishing's second sweep
    # only where the joined walks are longer than the route itself by more than this share (0:
    # always; inf: never). Its stations lie on a route by true distances, so fewer, longer legs
    # do as well, and where the walks follow it the sweep finds nothing shorter (a development
    # run on Boston_0_256: the same mean ratio at under half the passes)
    graph_station_spacing: int | None = None
    graph_tighten: float = 0.01
    coarse_factor_max: int = 4  # coarse route: cells a side pooled into one coarse cell, per level
    coarse_blocked_share: float = 0.5  # coarse route: a coarse cell is blocked where this share is
    # coarse route: ... unless a passage of free cells crosses it, where the share alone cuts the route
    coarse_keeps_corridors: bool = True

    def __post_init__(self):
        if self.window is not None and self.window < self.min_window:
            raise OptionError(
                "window",
                f"must be at least {self.min_window} cells (a pass's goal keeps "
                f"{self.margin} cells to each edge), got {self.window}",
            )
        if self.margin < 0 or self.commit < 1 or self.tries < 1 or self.replans < 0:
            raise InputError("windows: margin >= 0, commit >= 1, tries >= 1 and replans >= 0")
        if not self.symmetries:
            raise InputError("windows: at least one view of a window (symmetries)")
        if self.route not in ROUTES:
            raise InputError(f"windows: route must be 'graph' or 'pooled', got {self.route!r}")
        if self.cluster is not None and not (isinstance(self.cluster, int) and self.cluster >= 2):
            raise InputError(
                f"windows: the cluster side must be a whole number of at least 2, got {self.cluster!r}"
            )

    @property
    def min_window(self) -> int:
        """The smallest window a pass can use: its goal keeps ``margin`` cells to each edge."""
        return 2 * self.margin + 1

    def reach(self, window: int) -> int:
        """How far ahead a pass's goal may lie from where it starts: the window less its margin
        (the receding window's lookahead and the second sweep's stretches)."""
        return window - 1 - self.margin

    def spacing(self, window: int, by_graph: bool = False) -> int:
        """The cells between stations: ``station_spacing`` (on a graph route
        ``graph_station_spacing``, else the reach), within the reach of one window."""
        if by_graph:
            return min(self.graph_station_spacing or self.reach(window), self.reach(window))
        return min(self.station_spacing, self.reach(window))

    def search_tile(self, window: int) -> int:
        """The exit search's tile side: a third of the window, and small enough that the window
        of a leg, centred between its ends, holds the leg's tile and the step out of it."""
        return max(1, min((window - 1) // 3, (window - 3) // 2))

    def changed(self) -> dict:
        """The settings that differ from the defaults (what a benchmark row states)."""
        default = WindowsConfig()
        return {
            f.name: getattr(self, f.name)
            for f in fields(self)
            if getattr(self, f.name) != getattr(default, f.name)
        }
