# make mutation's survivors that no test can kill, each with why it stands (issue 65). A
# survivor of a real rule wants a test instead; repro/bench/mutation.py lists any survivor
# missing here as "not explained". Keys are mutmut's mutant names.
repro.core.astar.x_astar_search__mutmut_61: >-
  The insertion count starting at 1, not 0: it orders entries only against itself, and every
  order is kept (equivalent).
repro.core.astar.x_astar_search__mutmut_106: >-
  The insertion count stepping by 2: still increasing, the same first-in, first-out order
  (equivalent).
repro.core.astar.x_astar_search__mutmut_62: >-
  The first heap entry's f as None: it is alone on the heap and popped before any comparison
  (equivalent).
repro.core.astar.x_astar_search__mutmut_69: >-
  "found" starting as None, not False: both are false (equivalent).
repro.core.astar.x_astar_search__mutmut_83: >-
  The clock read every 4097 expanded cells, not 4096: only the spacing of the budget's checks
  moves, which no path or count shows (tests/test_rules.py counts the reads of a 9996-cell
  search: 2 either way).
repro.core.astar.x__uniform_cost__mutmut_23: >-
  The clock read every 4097 expanded cells, not 4096 (as in the search above).
repro.core.astar.x_astar_search__mutmut_90: >-
  "<=" for "<" against a known cost less the tolerance: they differ only where two route costs
  differ by exactly the tolerance, which sums of 1 and sqrt 2 never do (equivalent).
repro.core.astar.x__uniform_cost__mutmut_37: >-
  "<=" for "<" against a known cost less the tolerance (as in the search above).
repro.core.astar.x__uniform_cost__mutmut_13: >-
  The source's heap entry at cost 1: it is alone on the heap (equivalent).
repro.core.astar.x__uniform_cost__mutmut_32: >-
  The memo of lengths bypassed: each packed count's length computed afresh, the same value
  (equivalent: only speed).
repro.core.astar.x__uniform_cost__mutmut_33: >-
  The memo of lengths looked up under None: never found, each length computed afresh
  (equivalent: only speed).
repro.core.choose.x_unbeatable__mutmut_4: >-
  "<" for "<=" against the open grid's distance plus the tolerance: a path's length equals that
  sum exactly never (equivalent).
repro.core.choose.x_chosen_path__mutmut_23: >-
  "<=" for "<" against the best length less the tolerance (equivalent, as in A*).
repro.core.choose.x_chosen_path__mutmut_26: >-
  "<" for "<=" against the bound, the open grid's distance plus the tolerance (equivalent).
repro.core.choose.x_chosen_plans__mutmut_30: >-
  The first view's plan kept as "" until set, not None: "" or the plan is the plan
  (equivalent).
repro.core.choose.x_chosen_plans__mutmut_33: >-
  "<" for "<=" against each end's bound, the open grid's distance plus the tolerance
  (equivalent).
repro.core.choose.x_chosen_plans__mutmut_36: >-
  zip's strict check dropped: the lengths and the bounds are made from the same ends, always
  as many (equivalent).
repro.core.choose.x_chosen_plans__mutmut_39: >-
  zip's strict check dropped (as above).
repro.core.choose.x_chosen_plans__mutmut_40: >-
  zip's strict check dropped (as above).
repro.core.choose.x_chosen_plans__mutmut_55: >-
  "break" for "continue" after the averaged plan: it is the last candidate, so both end the
  loop (equivalent).
repro.core.reconstruct.x_walk__mutmut_48: >-
  The first meeting's slice of the backward walk reversed the other way: before either walk
  steps it holds the goal alone, and every slice of it is [goal] (equivalent).
repro.core.reconstruct.x_walk__mutmut_49: >-
  The first meeting's slice taken every second cell: the backward walk holds the goal alone
  (equivalent).
repro.core.reconstruct.x_walk__mutmut_66: >-
  A stuck walk not marked stuck (None): it is tried again each round and stays stuck, since
  the other walk only zeroes cells; the walks end by their bound with the same result
  (equivalent: only time).
repro.core.reconstruct.x_walk__mutmut_67: >-
  A stuck walk not marked stuck (False): as above (equivalent: only time).
repro.core.reconstruct.x_walk__mutmut_68: >-
  "break" for "continue" once a walk sticks: the other walk loses that round's step and takes
  it the next round, the same steps in the same order (equivalent).
repro.core.reconstruct.x_remove_zigzags__mutmut_10: >-
  "changed" reset to None, not False: both are false (equivalent).
repro.core.reconstruct.x_join_position__mutmut_2: >-
  The comparison starting at the second cell: a joined path always begins with the forward
  walk's first cell, so the first comparison always holds (equivalent).
repro.core.reconstruct.x_reconstruct_path__mutmut_10: >-
  The output not cast to float64 here: the walk copies it into a float64 array anyway
  (equivalent).
repro.core.reconstruct.x_reconstruct_path__mutmut_12: >-
  The output not cast to float64 here (as above).
repro.core.grid.x_encode__mutmut_18: >-
  The goal cells not cast to int64: they are checked integer points already (equivalent).
repro.core.grid.x_encode__mutmut_20: >-
  The goal cells not cast to int64 (as above).
repro.core.grid.x_encode__mutmut_22: >-
  reshape(-2, ...) for reshape(-1, ...): numpy reads any negative size as "the rest"
  (equivalent).
repro.core.grid.x_encode_batch__mutmut_24: >-
  reshape(..., -2, ...) for reshape(..., -1, ...): as above (equivalent).
repro.core.grid.x_encode_batch__mutmut_28: >-
  A padding point told by its column, not its row: a padding point is (-1, -1), both negative
  (equivalent).
