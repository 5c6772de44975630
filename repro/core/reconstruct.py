"""Path reconstruction of section 2.4: a greedy bidirectional walk on the network's output, in
2D and in 3D (the journal version's mazes; the release's ``predict_path_conv_3d.py`` walks the
same way in 26-neighbourhoods), written once against ``repro.core.grid.Grid``.

The practical details the text leaves open follow the authors' release (NOTES.md): obstacle
cells are masked out, each walk is bounded by n*m steps, a walk arrives once it is one legal step
from its target, a walk is stuck when no neighbour scores above its own (zeroed) cell, and the
two walks join as soon as one comes within a step of the other. ``Cleanup.PATH`` adds the
authors' loop and zig-zag removal, which the text does not mention.

Every returned path passes ``validate_path``; one that fails counts as not found. numpy only:
this module runs on a device beside LiteRT, without TensorFlow.
"""

from __future__ import annotations

from enum import StrEnum

import numpy as np

from repro.core.grid import Grid, Movement, Point, as_grid, encode, validate_path
from repro.files import InputError, OptionError

__all__ = ["Cleanup", "reconstruct_path", "remove_loops", "validate_path", "walk"]

# Cells either side of the join that ``Cleanup.JOIN`` may shorten (our choice, see cleanup_at_join).
JOIN_WINDOW = 3


class Cleanup(StrEnum):
    """What is removed from a walked path: nothing (the paper), loops and zig-zags on the whole
    path (the authors' release), or the same near the join only (our choice)."""

    NONE = "none"
    PATH = "path"
    JOIN = "join"

    def __bool__(self) -> bool:
        return self is not Cleanup.NONE

    @classmethod
    def parse(cls, value) -> Cleanup:
        """A member from its name, or from the flags ``False`` (none) and ``True`` (the whole path)."""
        if isinstance(value, bool):
            return cls.PATH if value else cls.NONE
        try:
            return cls(value)
        except ValueError:
            names = ", ".join(m.value for m in cls)
            raise InputError(f"clean-up must be one of {names}, got {value!r}") from None


def _meeting(world: Grid, head: int, other: list[int]) -> int | None:
    """Index of the earliest cell of the other walk that ``head`` is on or can step to, if any."""
    for index, cell in enumerate(other):
        if cell == head or world.stepped(head, cell):
            return index
    return None


def _step(values: list[float], world: Grid, here: int) -> int | None:
    """The best legal neighbour, or None when none scores above the walk's own zeroed cell."""
    best, best_value = None, 0.0
    for cell, _ in world.steps(here):
        value = values[cell]
        if value > best_value:
            best, best_value = cell, value
    return best


def walk(prediction: np.ndarray, grid, start: Point, goal: Point, movement=Movement.PAPER):
    """Section 2.4's two greedy walks on one prediction, in 2D or 3D: (joined path or None,
    forward, backward). ``grid``: a map, or a ``Grid`` (then its own movement rule)."""
    world = as_grid(grid, movement)
    # the scores in Grid's padded frame; obstacle cells need no mask: no step enters one
    scores = np.zeros(tuple(s + 2 for s in world.shape))
    scores[(slice(1, -1),) * world.dims] = prediction
    values = scores.ravel().tolist()
    forward, backward = [world.index(start)], [world.index(goal)]

    def cells(*walks):
        return tuple([world.cell(i) for i in w] for w in walks)

    for i in (forward[0], backward[0]):
        values[i] = 0.0
    meet = _meeting(world, forward[0], backward)
    if meet is not None:
        return cells(forward + backward[meet::-1], forward, backward)
    stuck = [False, False]
    for _ in range(world.array.size):
        for side, (path, other) in enumerate(((forward, backward), (backward, forward))):
            if stuck[side]:
                continue
            nxt = _step(values, world, path[-1])
            if nxt is None:
                stuck[side] = True
                continue
            values[nxt] = 0.0  # section 2.4: a visited cell is set to 0
            path.append(nxt)
            meet = _meeting(world, nxt, other)
            if meet is not None:
                if side == 0:  # forward walk reached the backward one
                    return cells(forward + backward[meet::-1], forward, backward)
                return cells(forward[: meet + 1] + backward[::-1], forward, backward)
        if all(stuck):
            break
    return (None, *cells(forward, backward))


def remove_loops(path: list[Point]) -> list[Point]:
    """Cut every cycle: from a cell's first visit jump to its last."""
    last = {cell: i for i, cell in enumerate(path)}
    out, i = [], 0
    while i < len(path):
        out.append(path[i])
        i = last[path[i]] + 1
    return out


def remove_zigzags(path: list[Point], grid, movement=Movement.PAPER) -> list[Point]:
    """Drop each point whose two path neighbours are themselves one legal step apart (``grid``: a
    map, or a ``Grid`` with its own movement rule)."""
    world = as_grid(grid, movement)
    path = list(path)
    changed = True
    while changed:
        changed = False
        i = 1
        while i < len(path) - 1:
            if world.allowed(path[i - 1], path[i + 1]):
                del path[i]
                changed = True
            else:
                i += 1
    return path


def rounded_corners(path: list[Point], grid: np.ndarray) -> list[Point]:
    """``path`` (legal by the paper's rule) with each diagonal step past an obstacle's corner
    replaced by the two orthogonal steps round it, through its free side cell: legal with no
    corner cutting (``Movement.NONE``). The paper's rule keeps one side of every diagonal free."""
    out = [path[0]]
    for a, b in zip(path, path[1:]):
        sides = ((a[0], b[1]), (b[0], a[1]))
        if a[0] != b[0] and a[1] != b[1] and any(grid[s] for s in sides):
            out.append(next(s for s in sides if not grid[s]))
        out.append(b)
    return remove_loops(out)


def join_position(path: list[Point], forward: list[Point]) -> int:
    """Index in ``path`` of the forward walk's last cell: where the backward part begins after it."""
    index = 0
    while index < min(len(path), len(forward)) and path[index] == forward[index]:
        index += 1
    return index - 1


def cleanup_at_join(
    path: list[Point], join: int, grid, window: int = JOIN_WINDOW, movement=Movement.PAPER
) -> list[Point]:
    """The authors' loop and zig-zag removal on the ``window`` cells either side of the join only.

    Not in the paper (an option): where the two walks meet, each head may have stepped past a
    cell and back (section 2.4 zeroes visited cells, so a greedy head zig-zags along a thick
    ridge of the output), and the join keeps that detour. The ends of the window stay, so the
    rest of the path is the paper's walk unchanged.
    """
    low, high = max(0, join - window), min(len(path), join + window + 2)
    middle = remove_zigzags(remove_loops(path[low:high]), grid, movement)
    return path[:low] + middle + path[high:]


def _repredicted(world: Grid, start, goal, prediction, predictor, rounds: int):
    """Section 4's proposal: where both walks stick, predict again between their two ends.

    The stuck forward end becomes the start and the backward end the goal of a new forward
    pass; its path is spliced between the two walks. Up to ``rounds`` passes. A walk often
    sticks in a dead end that the new path then leaves the way it came, so the splice cuts the
    cycles it creates: a path visits each cell once (unspliced paths are left as the paper has them).
    """
    path, forward, backward = walk(prediction, world, start, goal)
    if path is not None or rounds <= 0:
        return path
    head, tail = forward[-1], backward[-1]
    output = predictor(encode(world.array, [head], tail)[None])[0]
    middle = _repredicted(world, head, tail, output, predictor, rounds - 1)
    if middle is None:
        return None
    return remove_loops(forward[:-1] + middle + backward[::-1][1:])


def check_reconstruction(cleanup, repredict: int) -> Cleanup:
    """The clean-up parsed, and the rules of the two options checked: the one place they are
    (``PlanOptions`` and ``reconstruct_path`` call it; the CLI only names the flags)."""
    cleanup = Cleanup.parse(cleanup)
    if repredict < 0:
        raise OptionError("repredict", f"must be 0 or more rounds, got {repredict}")
    if cleanup is Cleanup.JOIN and repredict:
        raise InputError("--join-cleanup works on the single pass of section 2.4, not with --repredict")
    return cleanup


def reconstruct_path(
    prediction,
    grid,
    start,
    goal,
    *,
    cleanup: Cleanup = Cleanup.NONE,
    repredict: int = 0,
    predictor=None,
    movement=Movement.PAPER,
) -> list[Point] | None:
    """A valid path from ``start`` to ``goal`` read off ``prediction``, or None (not found).

    ``cleanup``: a ``Cleanup`` (``Cleanup.JOIN`` not with re-prediction). ``repredict=K``
    with a ``predictor`` (``repro.core.predictor``: a batch of encoded maps to outputs) retries
    a broken walk up to K times with a new prediction between the stuck ends (not in the paper).
    ``movement`` is the diagonal rule every step obeys: the paper's, or ``"none"`` (no corner
    cutting, as MovingAI scores its maps). ``grid`` is a 2D or 3D map, or a ``Grid`` built once
    (then its own movement rule): every piece of the reading is the same in both dimensions.
    """
    world = as_grid(grid, movement)
    prediction = np.asarray(prediction, dtype=np.float64).reshape(world.shape)
    start, goal = tuple(int(v) for v in start), tuple(int(v) for v in goal)
    cleanup = check_reconstruction(cleanup, repredict)
    if repredict and predictor is None:
        raise InputError("repredict needs a predictor")
    if cleanup is Cleanup.JOIN:
        path, forward, _ = walk(prediction, world, start, goal)
        if path is not None:
            path = cleanup_at_join(path, join_position(path, forward), world)
    else:
        path = _repredicted(world, start, goal, prediction, predictor, repredict)
        if path is not None and cleanup:
            path = remove_zigzags(remove_loops(path), world)
    if path is None:
        return None
    return path if world.valid(path, start, goal) else None
