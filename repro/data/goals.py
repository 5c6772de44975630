"""One start, several goals: the journal version's other direction (not in this paper).

Kulvicius et al.'s journal version (Frontiers in Neurorobotics 14, 2021) plans "from a single
source to multiple end-points or vice versa" with the network trained on single paths. Its
one-to-many test reads a many-to-one multi-path set (section 2.2: three corner starts, the centre
goal) in reverse: the centre is the one start and the three corners are the goals. ``GoalSet``
holds such a set; ``reversed_set`` reads any multi-path ``Dataset`` so, the authors' released
set (``authors_goals``) and our generated one alike.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from repro.data import authors
from repro.data.dataset import Dataset


@dataclass(frozen=True)
class GoalSet:
    """maps (M,n,n), one start per map (M,2), goals (M,k,2), the A* optimum to each goal (M,k)."""

    maps: np.ndarray
    starts: np.ndarray
    goals: np.ndarray
    lengths: np.ndarray
    source: str

    def __len__(self) -> int:
        return len(self.maps)

    def subset(self, index) -> GoalSet:
        arrays = (self.maps, self.starts, self.goals, self.lengths)
        return GoalSet(*(a[index] for a in arrays), source=self.source)


def reversed_set(data: Dataset, source: str | None = None) -> GoalSet:
    """``data`` read in reverse: its goal is the start, its starts are the goals.

    The lengths carry over: a step is legal both ways under every movement rule and costs the
    same both ways, so the optimum from the goal to a start is the optimum from that start to
    the goal (a test checks it against A* run the other way).
    """
    return GoalSet(
        data.maps,
        data.goals.copy(),
        data.starts.copy(),
        data.lengths.copy(),
        f"{source or data.manifest.get('source', 'a multi-path set')}, read in reverse",
    )


def authors_goals(directory=authors.AUTHORS_DIR, limit: int | None = None) -> GoalSet:
    """The authors' released 15x15 multi-path maps, from their centre to their three corners."""
    goals = reversed_set(authors.multi_set(directory))
    return goals.subset(slice(0, limit)) if limit else goals
