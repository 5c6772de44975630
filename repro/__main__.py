"""``python -m repro``: the command line of ``repro.cli``."""

from repro.cli import console, main, stages

__all__ = ["console", "main", "stages"]

if __name__ == "__main__":
    console()
