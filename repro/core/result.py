"""What the planner returns (``repro.core.planner``): each start's path with its source and
section 2.5's measures against A* (length, ratio, optimal), and the plan's one JSON schema.
numpy only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from repro.core.astar import path_length
from repro.core.metrics import is_optimal


@dataclass
class PathResult:
    start: tuple[int, int]
    path: list | None  # the returned path, None when not found
    source: str | None  # "fcn", "astar" (fallback), "trivial" (start is the goal) or None
    astar_length: float | None = None  # the optimum, when compared or needed for the fallback
    goal: tuple[int, int] | None = None  # this path's goal (the plan's goal unless several were given)
    unreachable: bool = False  # no path at all joins start and goal (A* or a flood said so)
    searched: bool = False  # windows: the network's walks between stations of the exit search
    reason: str | None = None  # why the network gave no path: past the time budget, or cancelled
    view: int | str | None = None  # the chosen reading's winner: a view's index or "mean" (repro.core.choose)
    # windows: where the path's route came from, "graph" (the map's true distances), "pooled"
    # (the network's plan on the pooled map), "search" (the exit search) or "window" (the map
    # within one window); None in the single pass and where no path was found
    route: str | None = None

    @property
    def found(self) -> bool:
        return self.path is not None

    @property
    def length(self) -> float | None:
        return path_length(self.path) if self.path else None

    @property
    def ratio(self) -> float | None:
        if self.path is None or not self.astar_length:
            return None
        return self.length / self.astar_length

    @property
    def optimal(self) -> bool | None:
        """As long as A*'s path (``repro.core.metrics.is_optimal``); None where A* did not run."""
        if self.astar_length is None or math.isinf(self.astar_length):
            return None
        return bool(is_optimal(self.length if self.found else math.inf, self.astar_length))


@dataclass(kw_only=True)
class PlanResult:
    grid: np.ndarray
    goal: tuple[int, int] | None  # the one goal; None where several were given (``goals``)
    paths: list[PathResult]  # in the order of the starts; by length, shortest first, for several goals
    prediction: np.ndarray
    model: str
    model_sha256: str | None = None
    # "predict" (network), "graph" (the windows' route graph built by this call), "reconstruct"
    # (the rest), "total"
    seconds: dict = field(default_factory=dict)
    mode: str = "single"  # "single" (section 2.4's one pass) or "windows"
    passes: int = 1  # network passes, re-prediction and windows included; a batch of views counts once
    symmetries: int = 1  # views of the map in each pass
    views: str | None = None  # how they were read: "best" or "mean" (repro.core.choose); None: one view
    goals: list = field(default_factory=list)  # every goal, as given
    runtime: str | None = None  # the predictor's: "litert", "openvino", "keras", ...
    precision: str | None = None  # its arithmetic: "f32", "bf16", "int8"
    geometry: object | None = None  # repro.core.world.MapGeometry where the map has one (a ROS map)
    unknown_cells: int | None = None  # a ROS map's unknown cells, planned as ``unknown_as``
    unknown_as: str | None = None

    def __post_init__(self):
        for p in self.paths:
            p.goal = p.goal or self.goal
        self.goals = self.goals or [self.goal]

    @property
    def complete(self) -> bool:
        return all(p.found for p in self.paths)

    @property
    def unreachable(self) -> list:
        """The starts (one goal) or goals (several) that no path joins to the other end."""
        return [p.goal if len(self.goals) > 1 else p.start for p in self.paths if p.unreachable]

    @property
    def nearest_goal(self) -> tuple[int, int] | None:
        """The goal the shortest found path reaches (the journal's "which goal first")."""
        found = [p for p in self.paths if p.found]
        return min(found, key=lambda p: p.length).goal if found else None

    def to_json(self) -> dict:
        """One schema in every mode (README: "plan --json")."""
        return {
            "model": self.model,
            "model_sha256": self.model_sha256,
            "runtime": self.runtime,
            "precision": self.precision,
            "mode": self.mode,
            "passes": self.passes,
            "symmetries": self.symmetries,
            "views": self.views,
            "seconds": self.seconds,
            "shape": list(self.grid.shape),
            "goal": list(self.goal) if self.goal else None,
            "goals": [list(g) for g in self.goals],
            "nearest_goal": list(self.nearest_goal) if self.nearest_goal else None,
            "complete": self.complete,
            "paths": [
                {
                    "start": list(p.start),
                    "goal": list(p.goal),
                    "found": p.found,
                    "source": p.source,
                    "length": p.length,
                    "steps": len(p.path) - 1 if p.path else None,
                    "astar_length": None
                    if p.astar_length is None or math.isinf(p.astar_length)
                    else p.astar_length,
                    "ratio": p.ratio,
                    "optimal": p.optimal,
                    "unreachable": p.unreachable,
                    "searched": p.searched,
                    "route": p.route,
                    "view": p.view,
                    "reason": p.reason,
                    "path": [list(c) for c in p.path] if p.path else None,
                    **(
                        {"path_world": self.geometry.path_to_world(p.path) if p.path else None}
                        if self.geometry is not None
                        else {}
                    ),
                }
                for p in self.paths
            ],
            **self._world_json(),
        }

    def _world_json(self) -> dict:
        """Where the map has a geometry: the frame (cell centres in metres) and the unknown cells."""
        if self.geometry is None:
            return {}
        g = self.geometry
        return {
            "frame": {"resolution": g.resolution, "origin": [g.origin_x, g.origin_y]},
            "unknown_cells": self.unknown_cells,
            "unknown_as": self.unknown_as,
        }
