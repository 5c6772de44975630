"""A* over a small graph (not in the paper: our choice): the one search of the windows' graphs,
the exit search's tile components (``repro.core.windows.tiles``) and the route graph's entrances
(``repro.core.windows.abstract``). numpy-free; the plan's budget is checked at every node."""

from __future__ import annotations

import heapq
import math

from repro.core.budget import check


def graph_search(first, last, edges, estimate) -> dict | None:
    """The cheapest way from node ``first`` to node ``last``: each reached node's
    ``(cost, previous node, the edge's label)``, or None where ``last`` is not reached.
    ``edges(node)`` gives ``(next node, step cost, label)`` of its edges; ``estimate(node)``
    a lower bound of its cost on to ``last`` (A*'s heuristic; consistent, so a node once taken
    is settled)."""
    reached = {first: (0.0, None, None)}
    heap = [(estimate(first), 0.0, first)]
    done = set()
    while heap:
        check()
        _, so_far, here = heapq.heappop(heap)
        if here in done:
            continue
        if here == last:
            return reached
        done.add(here)
        for other, step, label in edges(here):
            cost = so_far + step
            if cost < reached.get(other, (math.inf,))[0] - 1e-12:
                reached[other] = (cost, here, label)
                heapq.heappush(heap, (cost + estimate(other), cost, other))
    return None


def walked_back(reached: dict, last) -> list:
    """The (node, label) pairs of the way to ``last``, from the first node on (its label None)."""
    out, node = [], last
    while node is not None:
        _, previous, label = reached[node]
        out.append((node, label))
        node = previous
    return out[::-1]
