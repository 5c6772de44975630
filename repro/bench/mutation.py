"""``make mutation`` (issue 65): do the tests catch a wrong rule? The rule modules (the moves and
the corner rule, the grid, A*, the walk and its clean-ups, the chosen reading) mutated one small
change at a time by mutmut (the ``mutation`` extra, pinned), each mutant run against the tests
that cover it (``[tool.mutmut]`` in pyproject.toml), and the killed share written with every
survivor beside why it stands (``tests/mutation_explained.yaml``: a change that behaves the same,
say, or one no test can see without timing). A figure, not part of make test.
"""

from __future__ import annotations

import subprocess
import sys
import tomllib
from pathlib import Path

import yaml

from repro.files import InputError

MUTMUT = "mutmut==3.8.1"  # pyproject's mutation extra
EXPLAINED = Path("tests/mutation_explained.yaml")


def mutmut(*args: str, check: bool = True) -> str:
    command = [sys.executable, "-m", "mutmut", *args]
    try:
        done = subprocess.run(command, capture_output=True, text=True, check=check)
    except FileNotFoundError:
        raise InputError(f'make mutation needs mutmut: pip install "repro[mutation]" ({MUTMUT})') from None
    return done.stdout


def outcomes() -> dict[str, str]:
    """Each mutant's name and outcome (killed, survived, timeout, ...) from mutmut's results."""
    found = {}
    for line in mutmut("results", "--all", "true").splitlines():
        name, _, outcome = line.strip().rpartition(": ")
        if name:
            found[name] = outcome
    return found


def change(name: str) -> str:
    """A mutant's change as its removed and added lines, in one line each."""
    diff = mutmut("show", name, check=False).splitlines()
    lines = [d[1:].strip() for d in diff if d[:1] in "-+" and d[:2] not in ("--", "++")]
    return " → ".join(f"`{line}`" for line in lines[:2])


def run(args) -> str:
    from repro.paper.tables import markdown_table

    subprocess.run([sys.executable, "-m", "mutmut", "run"], check=False, capture_output=True)
    found = outcomes()
    if not found:
        raise InputError("mutmut ran no mutant: see pyproject.toml's [tool.mutmut]")
    explained = yaml.safe_load(EXPLAINED.read_text()) if EXPLAINED.is_file() else {}
    settings = tomllib.loads(Path("pyproject.toml").read_text())["tool"]["mutmut"]
    # a mutant whose tests ran past their limit looped for ever: the tests caught it too
    killed = sum(o in ("killed", "timeout") for o in found.values())
    looped = sum(o == "timeout" for o in found.values())
    survivors = sorted(n for n, o in found.items() if o not in ("killed", "timeout"))
    rows = [[f"`{n}`", found[n], change(n), explained.get(n, "**not explained**")] for n in survivors]
    share = 100.0 * killed / len(found)
    modules = ", ".join(f"`{m}`" for m in settings["only_mutate"])
    tests = ", ".join(f"`{t}`" for t in settings["pytest_add_cli_args_test_selection"])
    text = (
        f"{share:.1f}% of mutants killed ({killed} of {len(found)}: {killed - looped} failed a test, "
        f"{looped} looped past the tests' time limit) by {MUTMUT} on {modules}, each run against "
        f"{tests}. Error messages are left unmutated (the CLI's and the API's tests check their "
        f"words). Every survivor, with why it stands:\n\n"
    )
    return text + markdown_table(["mutant", "outcome", "change", "why it stands"], rows)
