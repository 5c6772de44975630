"""``python -m repro``: the command line of ``repro.cli``.

Nothing heavy is imported before the ``try`` below: a Ctrl-C while the command line loads its
modules ends with one line and exit 130, as it does once a stage runs.
"""

import sys


def main(argv=None) -> int:
    """``repro.cli.main``; a Ctrl-C while it loads is exit 130 and one line, no traceback."""
    try:
        from repro.cli import main as cli_main

        return cli_main(argv)
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


def stages() -> dict:
    from repro.cli import stages as cli_stages

    return cli_stages()


def console() -> None:
    """The ``repro`` command a ``pip install`` puts on the PATH."""
    sys.exit(main())


__all__ = ["console", "main", "stages"]

if __name__ == "__main__":
    console()
