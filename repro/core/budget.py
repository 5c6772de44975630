"""A plan's time budget and its cancellation (issue 55; not in the paper): nothing waits unbounded.

``Budget`` is checked between the planner's network passes (``Budgeted``, around its predictor)
and between the exit search's floods (``check``, through the plan's context), so a plan past
its seconds, or cancelled from another thread (a node told to stop), ends at the next pass. The
planner then answers with its fallback's path (A*) where one is asked for, else no path, and
says why; a cancelled plan answers at once, no path and no A* (the node is stopping). numpy only.
"""

from __future__ import annotations

import contextlib
import contextvars
import threading
import time

import numpy as np

from repro.core.predictor import Layer

# Not in the paper: our choice (issue 55). Seconds a plan may take by default (the API, repro plan
# and the ROS node); past them the planner answers with its fallback (A*) or no path, and says why.
DEFAULT_BUDGET = 60.0


CANCELLED = "cancelled"  # the reason of a cancelled plan: it runs no fallback either


class OverBudget(Exception):
    """Raised at the first check past the deadline, or once cancelled; its text says which."""


class Budget:
    """``seconds`` from now (None: no deadline), and an optional ``cancel`` event."""

    def __init__(self, seconds: float | None = None, cancel: threading.Event | None = None):
        self.seconds, self.cancel = seconds, cancel
        self.deadline = None if seconds is None else time.monotonic() + seconds

    def check(self) -> None:
        if self.cancel is not None and self.cancel.is_set():
            raise OverBudget(CANCELLED)
        if self.deadline is not None and time.monotonic() > self.deadline:
            raise OverBudget(f"past the time budget of {self.seconds:g} s")


_CURRENT: contextvars.ContextVar[Budget | None] = contextvars.ContextVar("budget", default=None)


@contextlib.contextmanager
def running(budget: Budget):
    """``budget`` is the one ``check`` sees in this thread until the block ends."""
    token = _CURRENT.set(budget)
    try:
        yield budget
    finally:
        _CURRENT.reset(token)


def check() -> None:
    """The current plan's budget checked (nothing where no plan set one)."""
    budget = _CURRENT.get()
    if budget is not None:
        budget.check()


class Budgeted(Layer):
    """Another predictor whose every call first checks the current budget."""

    def __call__(self, x: np.ndarray) -> np.ndarray:
        check()
        return self.inner(x)
