"""The exit search of the windows (``repro.core.windows``, step 4): where the windows
along the network's coarse route find no way, stations found by a search, each leg drawn by the
network in its window. numpy only.

A maze's corridors are narrower than a pooled block and its one route has no second way round,
so no coarse map within the window keeps it (README, "Maps of any size"). The search does not
pool: it floods a box round each station (a flood, not a plan: it says which cells a path inside
the box reaches, not the path) and takes as the next stations the cells on the box's edge next
to a free cell that no flood has reached yet, the ones nearest the goal first, until a box holds
the goal. A free cell next to a flooded one lies inside that flood's box (so it is flooded too)
or just past the box's edge, beside a station taken there (or within two steps of one, which
its own box reaches): the floods spread to every cell a path reaches, so where a path joins
the ends the search finds a chain of stations, and where none does it says so. The box reaches
a third of the window from its station, so the window of each leg (centred between its ends)
holds its whole box and a path the network can walk. A leg that no view of the network walks is
searched again with boxes half the size, ``WindowsConfig.search_levels`` times, never with legs under two
steps: a leg of one step needs no network, and the path would be the search's.
"""

from __future__ import annotations

import heapq

from repro.core.astar import reachable
from repro.core.budget import check
from repro.core.grid import Movement, Point, neighbours
from repro.core.windows.config import Level
from repro.core.windows.geometry import octile
from repro.core.windows.passes import WindowRun, box, window_paths


def search_chain(grid, start: Point, goal: Point, reach: int, movement: Movement) -> list | None:
    """A chain from ``start`` to ``goal``, each station on the edge of the box of side
    ``2 * reach + 1`` round the one before (the last: ``goal``, inside it); None where none joins."""
    rows, cols = grid.shape
    blocked = grid.tolist()
    parent, flooded = {start: None}, set()
    heap = [(octile(start, goal), 0.0, start)]
    while heap:
        check()  # the plan's time budget (repro.core.budget): a big map's search is long
        _, cost, here = heapq.heappop(heap)
        r0, c0 = max(0, here[0] - reach), max(0, here[1] - reach)
        r1, c1 = min(rows, here[0] + reach + 1), min(cols, here[1] + reach + 1)
        inside = {
            (r + r0, c + c0)
            for r, c in reachable(grid[r0:r1, c0:c1], (here[0] - r0, here[1] - c0), movement=movement)
        }
        flooded |= inside
        if goal in inside:
            chain = [here]
            while parent[chain[-1]] is not None:
                chain.append(parent[chain[-1]])
            return chain[::-1] + ([goal] if here != goal else [])
        claimed = set()
        edge = [
            (r, c)
            for r, c in inside
            if (r == r0 > 0) or (r == r1 - 1 < rows - 1) or (c == c0 > 0) or (c == c1 - 1 < cols - 1)
        ]
        for cell in sorted(edge, key=lambda cell: (octile(cell, goal), cell)):
            out = [
                step
                for step, _ in neighbours(blocked, cell, movement)
                if not (r0 <= step[0] < r1 and c0 <= step[1] < c1) and step not in flooded
            ]
            # A station already taken reaches these cells through its own box (two orthogonal
            # steps from a cell beside it): one station per opening, not one per cell.
            if cell in parent or not out or all(step in claimed for step in out):
                continue
            parent[cell] = here
            for r, c in out:
                claimed.update(((r, c), (r - 1, c), (r + 1, c), (r, c - 1), (r, c + 1)))
            step_cost = cost + octile(here, cell)
            heapq.heappush(heap, (step_cost + octile(cell, goal), step_cost, cell))
    return None


def searched_path(run: WindowRun, grid, start: Point, goal: Point) -> list | None:
    """The joined walks of the network along a chain of ``stations`` (legs no view walks
    searched again with smaller boxes), not yet finished; None where no chain joins the ends."""
    reach = run.config.search_reach(run.window)
    chain = search_chain(grid, start, goal, reach, run.movement)
    if chain is None:
        return None
    walked = {}  # (a, b) -> the network's walk, or the finer chain that replaces the leg
    pending = list(zip(chain, chain[1:]))
    levels = run.config.search_levels
    for level in range(levels + 1):
        legs = [(box(grid.shape, a, b, run.window), a, b) for a, b in pending]
        failed = []
        for leg, path in zip(pending, window_paths(run, grid, legs, Level.TOP), strict=True):
            if path is None:
                failed.append(leg)
            else:
                walked[leg] = ("walk", path)
        if not failed:
            break
        reach //= 2
        if level == levels or reach < 2:
            return None  # a leg shorter than two steps would be the search's path, not the network's
        pending = []
        for a, b in failed:
            finer = search_chain(grid, a, b, reach, run.movement)
            if finer is None:  # cannot happen: a leg's ends are joined within its box
                return None
            walked[(a, b)] = ("chain", finer)
            pending += list(zip(finer, finer[1:]))
    return _joined(walked, chain)


def _joined(walked: dict, chain: list) -> list:
    """The walks of ``chain``'s legs end to end, each leg replaced by its finer chain where it has one."""
    path = [chain[0]]
    for leg in zip(chain, chain[1:]):
        kind, value = walked[leg]
        path += (value if kind == "walk" else _joined(walked, value))[1:]
    return path
