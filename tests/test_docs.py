"""The docs site (issue 46): it builds strictly, and its prose quotes only figures the code wrote."""

from __future__ import annotations

import os
import re
import subprocess
import sys

import pytest

from tests.conftest import ROOT

pytest.importorskip("mkdocs", reason="the docs extra (the Makefile's .venv installs it)")


def test_the_site_builds_strictly_with_the_cli_reference_generated(tmp_path):
    env = {**os.environ, "NO_MKDOCS_2_WARNING": "1"}
    command = [sys.executable, "-m", "mkdocs", "build", "--strict", "--quiet", "--site-dir", str(tmp_path)]
    done = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, env=env, timeout=240)
    assert done.returncode == 0, done.stdout + done.stderr
    cli = (tmp_path / "cli" / "index.html").read_text()
    for option in ("--tie-break", "--unknown", "--world", "--ros-args"):  # from the parsers themselves
        assert option in cli, option
    assert (tmp_path / "results" / "examples_single.png").is_file()
    # issue 55: names keep their capitals, hooks.py stays out of the site, and the included
    # results files' titles sit below the benchmarks page's own (one h1: the page's)
    assert "ROS 2" in cli and "ros 2" not in cli and not (tmp_path / "hooks.py").exists()
    assert "<td><code>ros_args</code></td>\n<td>required</td>" not in cli
    assert (tmp_path / "benchmarks" / "index.html").read_text().count("<h1") == 1


def test_the_readme_stays_short_and_its_headline_table_is_the_one_make_paper_writes():
    from repro.files import read_json
    from repro.paper.faithful import headline_table
    from repro.paper.report import HEADLINE_BEGIN, HEADLINE_END

    text = (ROOT / "README.md").read_text()
    assert len(text.splitlines()) <= 150
    block = text.split(HEADLINE_BEGIN, 1)[1].split(HEADLINE_END, 1)[0].strip()
    assert block == headline_table(read_json(ROOT / "results" / "results.json", "results")).strip()


# A figure: a number with a decimal point, as results are written. Versions and the paper's
# section numbers are not figures; nor is what a code block or an included file shows.
FIGURE = re.compile(r"(?<![\w.])\d+\.\d+(?![\w.])")
NOT_FIGURES = re.compile(r"(?:Python|TensorFlow|section|sections|Keras|version|v)\s*$", re.I)


def _prose(text: str) -> str:
    text = re.sub(r"```.*?```", "", text, flags=re.S)  # code blocks: commands and their output
    text = re.sub(r"`[^`]*`", "", text)  # inline code: names, options, values typed by the user
    text = re.sub(r"<!-- BEGIN HEADLINE.*?END HEADLINE -->", "", text, flags=re.S)  # generated
    return text


def _figures_written_by_the_code() -> str:
    files = [
        *sorted((ROOT / "results").glob("*.md")),
        ROOT / "REPRODUCTION.md",
        ROOT / "results" / "results.json",
    ]
    return "\n".join(f.read_text() for f in files)


@pytest.mark.parametrize("page", ["README.md", *sorted(p.name for p in (ROOT / "docs").glob("*.md"))])
def test_every_figure_in_the_prose_is_one_the_code_printed(page):
    path = ROOT / page if page == "README.md" else ROOT / "docs" / page
    prose = _prose(path.read_text())
    written = _figures_written_by_the_code()
    missing = []
    for match in FIGURE.finditer(prose):
        before = prose[max(0, match.start() - 12) : match.start()]
        if NOT_FIGURES.search(before) or re.match(r"\d+\.\d+-\d", prose[match.start() :]):
            continue  # a version, a section, or a section range such as 2.2-2.5
        if match.group() not in written:
            missing.append(match.group())
    assert not missing, f"{page} quotes figures no results file holds: {sorted(set(missing))}"


def test_every_module_path_the_docs_and_docstrings_name_exists():
    # issue 55: seven paths went stale when the windows moved into repro/core/windows/
    texts = [
        ROOT / "README.md",
        ROOT / "REPRODUCTION.md",
        *(ROOT / "docs").glob("*.md"),
        *(ROOT / "repro").rglob("*.py"),
    ]
    named = {m for path in texts for m in re.findall(r"repro/[A-Za-z0-9_/]+\.py", path.read_text())}
    assert named and sorted(p for p in named if not (ROOT / p).is_file()) == []
