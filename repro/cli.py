"""The argument parser of ``python -m repro``: one sub-command per pipeline stage.

Kept apart from the stage handlers in ``__main__`` so that the options of every stage read as one
list. Usage errors print one line and exit 2.
"""

from __future__ import annotations

import argparse
import sys

from repro.bench import BENCHMARKS
from repro.config import GENERATORS, MAX_STARTS, MODES, OURS, PAPER, PRECISIONS, SPLITS, SYMMETRY_COUNTS

DESCRIPTION = (
    "Command line: repro <stage> (or python -m repro <stage>), a thin shell over one function per stage."
)


def _point(text: str) -> tuple[int, int]:
    try:
        row, col = (int(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected ROW,COL, got {text!r}") from None
    return row, col


def _nonempty(text: str) -> str:
    if not text:
        raise argparse.ArgumentTypeError("expected a file name, got an empty one")
    return text


class _Once(argparse.Action):
    """An option given at most once: a second value is refused, not silently taken."""

    def __call__(self, parser, namespace, values, option_string=None):
        if getattr(namespace, self.dest, None) is not None:
            parser.error(f"{option_string} given twice; give it once")
        setattr(namespace, self.dest, values)


def joined_negative_points(argv: list[str]) -> list[str]:
    """``--start -1,0`` as ``--start=-1,0``: argparse would take ``-1,0`` for an option."""
    out, i = [], 0
    while i < len(argv):
        if argv[i] in ("--start", "--goal") and i + 1 < len(argv) and argv[i + 1][:2].lstrip("-").isdigit():
            out.append(f"{argv[i]}={argv[i + 1]}")
            i += 2
        else:
            out.append(argv[i])
            i += 1
    return out


class _Parser(argparse.ArgumentParser):
    """argparse's own errors exit 2 too, with one line instead of the usage text."""

    def error(self, message):
        self.exit(2, f"error: {message}\n")


def _reconstruction_options(p: argparse.ArgumentParser) -> None:
    """The options of section 2.4's reconstruction, shared by evaluate and plan."""
    clean = p.add_mutually_exclusive_group()
    clean.add_argument("--cleanup", action="store_true", help="the authors' loop and zig-zag removal")
    clean.add_argument(
        "--join-cleanup",
        action="store_true",
        help="the same removal only near where the two walks meet (not in the paper; not with --repredict)",
    )
    p.add_argument(
        "--repredict",
        type=int,
        default=0,
        metavar="K",
        help="re-predict from where a walk got stuck, up to K rounds (not in the paper)",
    )
    p.add_argument(
        "--symmetries",
        type=int,
        choices=SYMMETRY_COUNTS,
        default=1,
        help="views of the map averaged before the walk: 1 the paper's, 4 quarter turns, "
        "8 turns and mirrors (not in the paper)",
    )


class _Formatter(argparse.HelpFormatter):
    """Each option's default after its help, where it has one worth saying."""

    def _get_help_string(self, action):
        text = action.help or ""
        if action.default in (None, False, argparse.SUPPRESS) or "default" in text or action.required:
            return text
        return f"{text} (default: %(default)s)"


def _stage(sub, name: str, text: str, epilog: str) -> argparse.ArgumentParser:
    """One stage's parser: its line in the stage list, that line atop its --help, defaults shown."""
    return sub.add_parser(
        name,
        help=text,
        description=text[0].upper() + text[1:] + ".",
        epilog=epilog,
        formatter_class=_Formatter,
    )


def parser() -> argparse.ArgumentParser:
    from repro import __version__

    top = _Parser(prog="repro", description=DESCRIPTION)
    top.add_argument("--version", action="version", version=f"repro {__version__}")
    sub = top.add_subparsers(dest="stage", required=True, parser_class=_Parser)

    p = _stage(
        sub,
        "data",
        "generate a dataset (section 2.2)",
        "Example: python -m repro data --size 10 --samples 30000 --out data/single_10.npz",
    )
    p.add_argument("--size", type=int, required=True, help="map side n")
    p.add_argument("--samples", type=int, default=PAPER.samples, help="maps to draw")
    p.add_argument("--seed", type=int, default=None, help="default: the paper dataset's seed for --size")
    p.add_argument("--out", required=True, help="output .npz; a .json manifest is written beside it")
    p.add_argument("--multi", action="store_true", help="fixed corner starts and centre goal")
    p.add_argument("--workers", type=int, default=None, help="processes (default: every core)")
    p.add_argument(
        "--max-starts",
        type=int,
        default=1,
        help=f"1..K random starts per map, K <= {MAX_STARTS}; the target is the union of their paths "
        "(section 4; not in the paper)",
    )
    p.add_argument(
        "--generator",
        choices=GENERATORS,
        default="text",
        help="text: i.i.d. p_o=0.6 as section 2.2 says; released: fitted to the authors' maps",
    )

    p = _stage(
        sub,
        "train",
        "train the FCN (section 2.3)",
        "Example: python -m repro train --data data/single_10.npz --out runs/fcn_10 --runs 5 --resume",
    )
    p.add_argument("--data", required=True, help="dataset .npz")
    p.add_argument("--out", required=True, help="run directory")
    p.add_argument("--runs", type=int, default=PAPER.runs, help="independent runs; the best is kept")
    p.add_argument(
        "--epochs", type=int, default=OURS.max_epochs, help="epoch cap (early stopping normally ends first)"
    )
    p.add_argument("--seed", type=int, default=0, help="seed of the first run; run r uses seed + r")
    p.add_argument("--resume", action="store_true", help="continue killed runs, skip finished ones")
    p.add_argument(
        "--only-run",
        type=int,
        default=None,
        help="train run R alone (seed + R); the best of --runs is written once every run has finished",
    )
    p.add_argument(
        "--pause-after",
        type=float,
        default=None,
        metavar="MINUTES",
        help="after this many minutes, stop at the first epoch that is the run's best (resumable; "
        "its checkpoint.keras and state.json alone carry it)",
    )
    p.add_argument(
        "--verbose",
        type=int,
        default=1 if sys.stdout is not None and sys.stdout.isatty() else 2,
        help="Keras: 1 a progress bar, 2 a line per epoch",
    )
    p.add_argument(
        "--precision",
        choices=PRECISIONS,
        default=None,
        help="arithmetic of the hidden layers (default: float32 for a new run, a resumed run keeps its own); "
        "mixed_bfloat16 is our choice for CPUs with bfloat16 units, recorded per epoch in state.json",
    )

    p = _stage(
        sub,
        "evaluate",
        "score one model on one dataset (section 2.5)",
        "Example: python -m repro evaluate --model export/fcn_15.keras "
        "--data data/authors/maze_15x15_multi.npz",
    )
    p.add_argument("--model", required=True, help="a .keras model, or a .tflite file (run by LiteRT)")
    p.add_argument(
        "--data",
        required=True,
        help="dataset .npz (single or multi-path), or one of the authors' sets in data/authors/",
    )
    p.add_argument(
        "--split",
        choices=SPLITS,
        default=None,
        help="score only this split (default: the whole file)",
    )
    p.add_argument("--limit", type=int, default=None, help="score only the first N maps (of the split)")
    _reconstruction_options(p)

    p = _stage(
        sub,
        "export",
        "TFLite float32 / float16 / int8 for LiteRT",
        "Example: python -m repro export --model export/fcn_20.keras --out /tmp/tflite",
    )
    p.add_argument("--model", required=True, help="a .keras model")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument(
        "--size", type=int, default=None, help="map side n (default: from the training record or name)"
    )
    p.add_argument(
        "--data",
        default=None,
        help="dataset whose train maps calibrate int8 (default: a shipped model's own, else generated maps)",
    )
    p.add_argument("--calibration", type=int, default=OURS.calibration_maps, help="calibration maps for int8")

    p = _stage(
        sub,
        "plan",
        "the network's paths on your own map",
        "Cells are ROW,COL from 0 at the top left. An image map: one pixel a cell, brightness below "
        "half (8- or 16-bit) or a transparent pixel an obstacle. Exit codes: 0 every path found, "
        "1 some path not found or unreachable, 2 bad input. "
        "Example: repro plan --map tests/maps/rooms.txt --start 0,0 --goal 5,4 "
        "--compare",
    )
    p.add_argument(
        "--map",
        required=True,
        help="text grid (0/1 or ./#), image (dark = obstacle), .map, .npy; "
        "- reads a text or .map grid from stdin",
    )
    p.add_argument("--threads", type=int, default=1, help="LiteRT threads for a .tflite model")
    p.add_argument(
        "--start", type=_point, action="append", help="ROW,COL (repeatable; required without --scen)"
    )
    p.add_argument("--goal", type=_point, action=_Once, help="ROW,COL (required without --scen)")
    p.add_argument(
        "--scen",
        default=None,
        help="a MovingAI .scen file: plan each of its tasks and compare with its listed optimal length",
    )
    p.add_argument(
        "--corner-rule",
        choices=("paper", "none"),
        default="paper",
        help="diagonal steps: paper (refused only between two diagonal obstacles) or none "
        "(no corner cutting, as MovingAI lists its optima)",
    )
    p.add_argument(
        "--model",
        default=None,
        help=".keras or .tflite (default: the shipped float32 .tflite of the nearest size)",
    )
    p.add_argument(
        "--mode",
        choices=MODES,
        default="auto",
        help="single: the paper's one pass; windows: a coarse route and windows the network sees whole "
        "(not in the paper); auto: windows where the map's larger side passes --window",
    )
    p.add_argument(
        "--window",
        type=int,
        default=None,
        help=f"window side for --mode windows (default {OURS.window}, or the side a fixed-size model takes)",
    )
    _reconstruction_options(p)
    p.add_argument("--fallback", choices=("astar",), default=None, help="A* for paths the network misses")
    p.add_argument("--compare", action="store_true", help="add the A* optimum and the length ratio")
    p.add_argument("--png", type=_nonempty, default=None, help="write a picture of the result")
    p.add_argument("--json", action="store_true", help="machine-readable output instead of the drawing")

    p = _stage(
        sub,
        "mapstats",
        "statistics of datasets and of the authors' sets",
        "Example: python -m repro mapstats data/authors/maze_10x10_figures.npz data/single_10.npz",
    )
    p.add_argument("files", nargs="+", help="dataset .npz files or data/authors/*.npz")

    p = _stage(
        sub,
        "fit-released",
        "refit the released-style generator on the authors' maps",
        "Example: python -m repro fit-released",
    )
    # Path defaults live with their modules (None = theirs), so the parser loads no data layer.
    p.add_argument("--authors", default=None, help="folder of the authors' packed sets (data/authors)")
    p.add_argument("--out", default=None, help="the fit file (repro/data/released_fit.json)")

    p = _stage(
        sub,
        "authors",
        "pack the authors' test sets from the workspace into data/authors",
        "Example: python -m repro authors --paper-data ../shared/paper-data",
    )
    p.add_argument("--paper-data", default="../shared/paper-data", help="the workspace's paper-data folder")
    p.add_argument("--out", default=None, help="default: data/authors")

    p = _stage(
        sub,
        "ship",
        "copy a finished run's model to export/ with TFLite and manifest",
        "Example: python -m repro ship --run runs/fcn_10 --name fcn_10",
    )
    p.add_argument("--run", required=True, help="a training output folder with summary.json")
    p.add_argument("--out", default="export", help="the folder of shipped models")
    p.add_argument("--name", default=None, help="shipped name (default: fcn_{n})")
    p.add_argument("--calibration", type=int, default=OURS.calibration_maps, help="calibration maps for int8")

    p = _stage(
        sub, "bench", "benchmarks that print figures", "Example: python -m repro bench latency --repeats 200"
    )
    p.add_argument("what", choices=BENCHMARKS, help="which benchmark")
    p.add_argument("--size", type=int, default=10, help="training: map side n")
    p.add_argument("--samples", type=int, default=4096, help="training: samples; parity: test maps per model")
    p.add_argument("--repeats", type=int, default=200, help="latency: maps timed per size")
    p.add_argument(
        "--maps",
        type=int,
        default=None,
        help="scale: maps per family and size (default: repro.bench.scale.default_maps)",
    )
    p.add_argument("--sizes", default="32,48,64,128,256", help="scale: map sides, comma-separated")
    p.add_argument("--models", default="export", help="the folder of shipped models (parity, latency)")
    p.add_argument(
        "--micro-maps", type=int, default=100, help="parity: maps run under TFLite Micro per model (0: none)"
    )
    p.add_argument("--out", default=None, help="also write the table to this Markdown file")

    p = _stage(
        sub,
        "paper",
        "every table and figure of section 3 from the shipped models",
        "Example: python -m repro paper --reproduction REPRODUCTION.md",
    )
    p.add_argument("--models", default="export", help="folder with fcn_{10,15,20}.keras")
    p.add_argument("--out", default="results", help="output folder of tables, results.json and figures")
    p.add_argument("--limit", type=int, default=None, help="maps per test set (a quick smoke run)")
    p.add_argument(
        "--reproduction", default=None, help="also rewrite the results block of this Markdown file"
    )
    return top
