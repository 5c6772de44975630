"""Step 0 of the windows (``repro.core.windows``): a map within one window, one shared pass for
every start. numpy only."""

from __future__ import annotations

from repro.core.windows.config import Level
from repro.core.windows.finishing import finish
from repro.core.windows.passes import WindowRun, walk_in_views, window_walk


def shared_pass(run: WindowRun, grid, starts, goal, level: Level) -> list:
    """Each start's path on a map within one window: one pass for all the starts, the views of
    ``config.symmetries`` in turn for those not found, then the rounded walk
    (``walk_in_views``); on the caller's map the finishing's lines, and with several starts its
    second sweep too."""

    def predict(missing, symmetry):  # one pass holds every start not yet walked
        prediction = run.predict(grid, [starts[i] for i in missing], goal, symmetry)
        if level is Level.TOP:
            run.outputs.append(((0, 0), prediction))
        return [prediction] * len(missing)

    def walk(i, prediction, rounded):
        return window_walk(prediction, grid, starts[i], goal, run.movement, rounded, run.config)

    paths = walk_in_views(run, len(starts), predict, walk)
    if level is Level.TOP and (run.config.straighten or run.config.tighten):  # finish() runs each apart
        # The caller's own map fits one window: its walks get the finishing's straight lines
        # too (on open ground the network's walk wanders; a line is legal and shorter). With
        # several starts in the pass, the second sweep too: the network learnt one start a
        # map, and a walk can follow another start's trace; the sweep predicts each alone.
        sweep = len(starts) > 1
        paths = [p and finish(run, grid, p, s, goal, level, sweep=sweep) for p, s in zip(paths, starts)]
    return paths
