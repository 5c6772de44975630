"""mkdocs hooks: the CLI reference generated from the argparse parsers, and results/'s figures.

The reference page holds a marker that ``on_page_markdown`` replaces with every stage's options
and defaults as ``repro.cli.parser()`` has them, so the page cannot drift from the code; the
pictures in ``results/`` join the site's files so that pages can show them.
"""

from __future__ import annotations

import argparse
import re
from pathlib import Path

from mkdocs.structure.files import File

ROOT = Path(__file__).resolve().parents[1]
MARKER = "<!-- cli-reference -->"


def on_files(files, config):
    for picture in sorted((ROOT / "results").glob("*.png")):
        files.append(
            File(f"results/{picture.name}", str(ROOT), config["site_dir"], config["use_directory_urls"])
        )
    return files


SNIPPET = re.compile(r'^--8<-- "(results/[^"]+\.md)"$', re.MULTILINE)


def on_page_markdown(markdown, page, config, files):
    # an included results file opens with its own "#" title: demoted below the page's own
    # headings, or the page's contents would list only its first section
    markdown = SNIPPET.sub(lambda m: demoted((ROOT / m.group(1)).read_text()), markdown)
    if MARKER not in markdown:
        return markdown
    return markdown.replace(MARKER, cli_reference())


def demoted(text: str) -> str:
    """Every ATX heading of ``text`` two levels down (``#`` becomes ``###``), code blocks aside."""
    out, fenced = [], False
    for line in text.splitlines():
        fenced ^= line.startswith("```")
        out.append("##" + line if not fenced and re.match(r"#{1,4} ", line) else line)
    return "\n".join(out)


def cli_reference() -> str:
    """Each stage of ``repro`` with its one-line purpose and a table of its options."""
    from repro.cli import parser

    top = parser()
    stages = top._subparsers._group_actions[0]
    helps = {action.dest: action.help for action in stages._choices_actions}
    out = []
    for name, sub in stages.choices.items():
        purpose = helps.get(name) or ""  # its first letter up, the rest as written (ROS 2, FCN, LiteRT)
        out += [f"## `repro {name}`", "", purpose[:1].upper() + purpose[1:] + ".", ""]
        rows = []
        for action in sub._actions:
            if isinstance(action, argparse._HelpAction):
                continue
            flags = ", ".join(f"`{o}`" for o in action.option_strings) or f"`{action.dest}`"
            if action.choices:
                flags += " {" + ", ".join(str(c) for c in action.choices) + "}"
            default = "" if action.default in (None, False, argparse.SUPPRESS) else f"`{action.default}`"
            if action.required and action.nargs not in ("*", "?", argparse.REMAINDER):
                default = "required"
            text = (action.help or "").replace("|", "\\|").replace("\n", " ")
            rows.append(f"| {flags} | {default} | {text} |")
        if rows:
            out += ["| option | default | meaning |", "|---|---|---|", *rows, ""]
        if sub.epilog:
            out += [sub.epilog.replace("\n", " "), ""]
    return "\n".join(out)
