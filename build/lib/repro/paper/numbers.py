"""The numbers printed in the paper's figures (NOTES.md), for side-by-side tables.

These are the paper's values, not ours: every number of ours comes from ``repro.paper.evaluate``.
"""

from __future__ import annotations

# SINGLE[trained][tested] = (SR %, OP % within successes, LR of non-optimal paths)
SINGLE = {
    10: {10: (99.9, 97.5, 1.09), 15: (99.6, 89.1, 1.12), 20: (98.4, 72.1, 1.23)},
    15: {10: (99.9, 96.7, 1.09), 15: (99.3, 91.4, 1.08), 20: (98.6, 83.8, 1.09)},
    20: {10: (99.8, 98.1, 1.06), 15: (100.0, 94.2, 1.05), 20: (99.5, 89.8, 1.05)},
}

# MULTI[searched paths] = (>=1 found %, >=2 found %, 3 found %, OP %, LR); None where not defined
MULTI = {
    1: (99.4, None, None, 92.8, 1.08),
    2: (99.7, 85.7, None, 85.6, 1.12),
    3: (100.0, 96.4, 65.4, 82.7, 1.18),
}

# The journal version's abstract (Frontiers in Neurorobotics 2021): two / three paths all found.
JOURNAL_MULTI = {2: 96.4, 3: 83.9}

RUNTIME_CROSSING_STEPS = 30  # the A* and FCN fits cross at about 30 steps (20x20, GPU)
PAPER_HARDWARE = "Xeon Silver 4114 CPU, GTX 1080 GPU; A* in Python 3.6"
