"""The exit search of the windows (``repro.core.windows``, step 4): where the windows
along the network's coarse route find no way, stations found by a search, each leg drawn by the
network in its window. numpy only.

A maze's corridors are narrower than a pooled block and its one route has no second way round,
so no coarse map within the window keeps it (README, "Maps of any size"). The search does not
pool: it labels the map once, cut into tiles (``repro.core.windows.tiles``), and walks the graph
of the tiles' components, which joins two cells exactly where the map does; where none joins
the ends it says so. Its stations are the cells where that walk enters each component, so two
stations in a row lie in one tile and one step past it, and the window of each leg (centred
between its ends) holds that tile and a path inside it the network can walk
(``WindowsConfig.search_tile``). A leg that no view of the network walks is searched again
inside its window with tiles half the size, its new legs merged no further than those tiles
reach (so none is the failed leg again), ``WindowsConfig.search_levels`` times, never with
tiles under two cells: a leg of one step needs no network, and the path would be the search's.
"""

from __future__ import annotations

from repro.core.grid import Point
from repro.core.windows.config import Level
from repro.core.windows.passes import WindowRun, box, window_paths
from repro.core.windows.tiles import search_chain


def leg_chain(grid, a, b, window: int, tile: int, movement, spacing: int) -> list | None:
    """The search's stations from ``a`` to ``b`` inside the window of their leg (its tiles cut
    from the window's corner), in map cells, as few as ``fewer_stations`` leaves."""
    r0, c0 = box(grid.shape, a, b, window)
    view = grid[r0 : r0 + window, c0 : c0 + window]
    chain = search_chain(view, (a[0] - r0, a[1] - c0), (b[0] - r0, b[1] - c0), tile, movement)
    if chain is None:
        return None
    chain = [(r + r0, c + c0) for r, c in chain]
    return fewer_stations(grid.shape, chain, window, spacing, tile, origin=(r0, c0))


def fewer_stations(shape, chain: list, window: int, spacing: int, tile: int, origin=(0, 0)) -> list:
    """``chain`` less the stations a longer leg can skip. A leg of the search's chain runs inside
    the tile of its first station and one step past it (``repro.core.windows.tiles``), so legs
    merged into one are joined inside its window where that window holds each of their tiles
    and steps; a merged leg also stays within ``spacing`` cells (a pass's reach). The network
    then walks fewer, longer legs, as it does along a route. No flood: rectangles only.
    ``origin``: the cell the tiles were cut from."""

    def leg_rect(a, b):  # the tile of ``a`` and ``b`` beside it, as (top, left, bottom, right)
        top = (a[0] - origin[0]) // tile * tile + origin[0]
        left = (a[1] - origin[1]) // tile * tile + origin[1]
        bottom, right = min(top + tile, shape[0]) - 1, min(left + tile, shape[1]) - 1
        return min(top, b[0]), min(left, b[1]), max(bottom, b[0]), max(right, b[1])

    def holds(rect, a, b):
        r0, c0 = box(shape, a, b, window)
        return r0 <= rect[0] and c0 <= rect[1] and rect[2] < r0 + window and rect[3] < c0 + window

    kept, rect = [chain[0]], None
    for previous, station in zip(chain, chain[1:]):
        leg = leg_rect(previous, station)
        here = kept[-1]
        merged = (
            leg
            if rect is None
            else (min(rect[0], leg[0]), min(rect[1], leg[1]), max(rect[2], leg[2]), max(rect[3], leg[3]))
        )
        near = max(abs(station[0] - here[0]), abs(station[1] - here[1])) <= spacing
        if here == previous or (near and holds(merged, here, station)):
            rect = merged
        else:
            kept.append(previous)
            rect = leg
    return kept + [chain[-1]] if len(chain) > 1 else kept


def searched_path(run: WindowRun, grid, start: Point, goal: Point) -> list | None:
    """The joined walks of the network along a chain of ``stations`` (legs no view walks
    searched again with smaller tiles), not yet finished; None where no chain joins the ends."""
    tile = run.config.search_tile(run.window)
    chain = search_chain(grid, start, goal, tile, run.movement)
    if chain is None:
        return None
    chain = fewer_stations(grid.shape, chain, run.window, run.config.reach(run.window), tile)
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
        tile //= 2
        if level == levels or tile < 2:
            return None  # a leg shorter than two steps would be the search's path, not the network's
        pending = []
        for a, b in failed:
            # merged no further than the finer tiles reach, so that its legs are new ones: merged
            # as far as a window reaches, the finer chain was mostly the failed leg again (issue 65)
            finer = leg_chain(grid, a, b, run.window, tile, run.movement, tile)
            if finer is None or finer == [a, b]:  # no new leg to walk (a chain: always joined)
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
