"""Maps past the network's reach (not in the paper: our choices): a coarse route, then windows.

Section 2.3's network sees 43 cells (20 convolutions of 3x3 and the 3x3 head) and learnt on maps
of at most 20 x 20; on larger maps its single pass breaks (issue 18's table). Here every pass
stays within a ``window`` x ``window`` map, the size it learnt on, and section 2.4's walk reads
each pass. This docstring is the one place the algorithm is told; its steps are this package's
modules, run in this order by ``plan.plan_level`` on each level of the map, every setting read
from one ``WindowsConfig`` (``config``) passed down:

0. **One shared pass** (``shared``). A map within one window: one pass for every start; the
   other views of the window (``symmetries``) for the starts not walked; then, with no corner
   cutting, each stuck view's walk by the paper's rule with its corners rounded
   (``round_corners``). On the caller's map the finishing's lines follow (and, with several
   starts, its second sweep: the network learnt one start a map).
1. **Route** (``route``). It says which way round the large obstacles to go. By default
   (``route="graph"``) from the map's true distances (``abstract``, ``graph_search``: HPA*'s
   abstract graph, the map cut into clusters of ``cluster`` cells with entrances on their
   borders and exact distances between them, built once a map and kept, ``GraphCache``); the
   search on it, refined inside the clusters and pulled straight, is the route cell by cell. A
   start the graph finds cut off from the goal is answered at once, no pass spent. Else
   (``route="pooled"``, or where the graph finds none) the **coarse route** (``coarse``): the
   map pooled by a factor (a coarse cell is blocked where ``coarse_blocked_share`` of its cells
   is, unless a passage crosses it: ``coarse_keeps_corridors``), planned by these same steps at
   the coarse level (``Level``), recursively.
2. **Stations** (``stations``, where ``batched``). Window goals fixed in advance along the
   route, each the cell nearest its point of the route that the window joins to the one before
   (``station_spacing`` cells apart on the coarse route; on the graph route as far along it as
   one window holds the stretch, ``graph_station_spacing``); the windows round each pair are
   walked as one batch per view, and the walks joined. From a leg no view walks, the receding
   window takes over.
3. **Receding window** (``receding``). From where the path is now, the pass's goal is the free
   cell nearest the point ``reach`` cells on along the route (the window less its ``margin``);
   the walk's first ``commit`` steps are kept. A failed walk tries the next ``tries`` nearest
   free cells, then half the lookahead (and a walk ``slack`` longer than the straight line
   tries nearer); where all fail, that coarse cell is blocked and the route planned again, at
   most ``replans`` times.
4. **Exit search** (``search``, ``tiles``, where ``search``). Where no window finds a way (a
   maze), the stations come from a search instead of the route: the map, cut into tiles a
   third of the window a side, is labelled once into each tile's components, and the shortest
   walk through the graph of components gives a station where it enters each one; the network
   walks each leg in its window, and a leg no view walks is searched again inside its window
   with tiles half the size (``search_levels``).
5. **Finishing** (``finishing``, ``geometry``). Each joined path's loops are cut; a second sweep
   of windows along it keeps each new walk that is shorter (``tighten``; on the graph route
   only where the walks are longer than the route by ``graph_tighten``); stretches become
   straight lines where legal and shorter (``straighten``); the path is validated. With no
   corner cutting the steps above plan by the paper's rule, the one the network learnt, and the
   path's corner-cutting diagonals are rounded after (``learnt_rule``).

Every step lies inside one window, where the walk keeps to legal moves, so the joined path is
legal on the whole map. One window's pass and the "each view, then the rounded walk" order of
every step are ``passes``. Window maps smaller than the window are padded with obstacles, so a
fixed-size model file works as well as a resizable one. numpy only: it runs beside LiteRT.
"""

from repro.core.windows.config import DEFAULT_WINDOW, Level, WindowsConfig
from repro.core.windows.plan import WindowPlan, choose_mode, plan_windows

__all__ = ["DEFAULT_WINDOW", "Level", "WindowPlan", "WindowsConfig", "choose_mode", "plan_windows"]
