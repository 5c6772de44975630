"""One-shot path planning with a fully convolutional network (Kulvicius et al., arXiv 2004.00568).

The Python API: ``from repro import plan, read_map, Planner, PlanOptions, open_predictor``.
Each name loads its module on first use, so ``import repro`` stays light.
"""

__version__ = "0.1.0"

_API = {
    "plan": "repro.api",
    "open_predictor": "repro.api",
    "default_model": "repro.api",
    "read_map": "repro.data.mapio",
    "Planner": "repro.core.planner",
    "PlanOptions": "repro.core.planner",
    "PlanResult": "repro.core.result",
    "Cleanup": "repro.core.reconstruct",
}
__all__ = ["__version__", *_API]


def __getattr__(name: str):
    if name not in _API:
        raise AttributeError(f"module 'repro' has no attribute {name!r}")
    import importlib

    return getattr(importlib.import_module(_API[name]), name)
