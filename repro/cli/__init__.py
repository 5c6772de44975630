"""Command line: ``repro <stage>`` (``python -m repro <stage>``), a thin shell over one function a stage.

Each group of stages is one module here, each stage's options beside its handler: ``data``,
``training``, ``evaluation``, ``planning``, ``benchmarks``. This module holds what they share:
the parser's conventions, the optional-dependency check, and the error contract. Bad input (an
``InputError``) ends with one line on stderr and exit code 2; any other exception is a bug and
shows its traceback. Each stage imports its modules when it runs, so that ``plan`` with a
``.tflite`` model and the data stages never load TensorFlow.
"""

from __future__ import annotations

import argparse
import errno
import importlib
import importlib.util
import math
import os
import re
import sys

from repro.config import OPENVINO_PRECISIONS, RUNTIMES, SYMMETRY_COUNTS, VIEW_READINGS
from repro.core.choose import DEFAULT_READING
from repro.files import InputError, OptionError

os.environ.setdefault("TF_CPP_MIN_LOG_LEVEL", "2")  # TensorFlow's start-up chatter hides real output

GROUPS = (
    "data",
    "training",
    "evaluation",
    "planning",
    "benchmarks",
    "robot",
)  # modules of repro.cli, in --help order

DESCRIPTION = (
    "Command line: repro <stage> (or python -m repro <stage>), a thin shell over one function per stage."
)


NUMBER = r"\s*(-?[0-9]+(?:\.[0-9]*)?)\s*"


def point(text: str) -> tuple:
    """``ROW,COL`` in ASCII digits (``int()`` alone would read ``9_0`` as 90), or ``X,Y`` in
    metres with ``--world`` (decimals allowed; ``cell_points`` refuses them as cells)."""
    match = re.fullmatch(NUMBER + "," + NUMBER + f"(?:,{NUMBER})?", text)
    if match is None:
        raise argparse.ArgumentTypeError(
            f"expected ROW,COL in digits (Z,ROW,COL on a 3-D map; X,Y in metres with --world), got {text!r}"
        )
    return tuple(float(v) if "." in v else int(v) for v in match.groups() if v is not None)


def cell_points(points, option: str) -> list:
    """Points given as cells: integers only (a decimal is a point in metres, for --world)."""
    for p in points or []:
        if any(isinstance(v, float) for v in p):
            shown = ",".join(f"{v:g}" for v in p)
            raise InputError(f"{option} {shown}: a cell is ROW,COL in digits; metres X,Y need --world")
    return points


def finite(text: str) -> float:
    """A number option: finite, never ``inf`` or ``nan`` (``float()`` takes both; a weight of
    ``inf`` trained NaN weights, issue 66)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return value


def nonempty(text: str) -> str:
    if not text:
        raise argparse.ArgumentTypeError("expected a file name, got an empty one")
    return text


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


def reconstruction_options(p: argparse.ArgumentParser) -> None:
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
        help="views of the map: 1 the paper's, 4 quarter turns, 8 turns and mirrors (not in the paper)",
    )
    p.add_argument(
        "--views",
        choices=VIEW_READINGS,
        default=None,
        help="how several views are read (with --symmetries 4 or 8; default "
        f"{DEFAULT_READING}): best, the shortest legal path of each view's own walk and "
        "the average's (in windows mode: of each view's whole plan and the averaged plan; --json "
        "names the winner); mean, the averaged output walked once",
    )


def views_option(args) -> str:
    """``--views`` as given, else the default reading; given with one view it reads nothing, so
    it is refused in one line, not ignored (issue 66)."""
    if args.views is not None and args.symmetries == 1:
        raise InputError(f"--views {args.views} reads several views: give --symmetries 4 or 8 with it")
    return args.views or DEFAULT_READING


def runtime_arguments(p: argparse.ArgumentParser) -> None:
    """How a ``.tflite`` file runs (``repro.api.open_predictor``), shared by evaluate and plan."""
    p.add_argument("--threads", type=int, default=1, help="runtime threads for a .tflite model")
    p.add_argument(
        "--runtime",
        choices=RUNTIMES,
        default="auto",
        help="for a .tflite model: LiteRT, or OpenVINO (an extra; not in the paper); auto: a shipped "
        "model's map of its own size from its int8 file on LiteRT where the CPU has VNNI and no AMX; "
        "OpenVINO in bf16 for a float file where it is installed and the CPU has bfloat16 units; "
        "else LiteRT",
    )
    p.add_argument(
        "--precision",
        choices=OPENVINO_PRECISIONS,
        default="auto",
        help="OpenVINO's arithmetic: f32, or bf16 on a CPU with bfloat16 units; auto: bf16 where "
        "there are, else f32 (an int8 file runs as it is)",
    )


def runtime_options(args) -> dict:
    return {"threads": args.threads, "runtime": args.runtime, "precision": args.precision}


class _Formatter(argparse.HelpFormatter):
    """Each option's default after its help, where it has one worth saying."""

    def _get_help_string(self, action):
        text = action.help or ""
        if action.default in (None, False, argparse.SUPPRESS) or "default" in text or action.required:
            return text
        return f"{text} (default: %(default)s)"


def stage(sub, name: str, text: str, epilog: str) -> argparse.ArgumentParser:
    """One stage's parser: its line in the stage list, that line atop its --help, defaults shown."""
    return sub.add_parser(
        name,
        help=text,
        description=text[0].upper() + text[1:] + ".",
        epilog=epilog,
        formatter_class=_Formatter,
    )


def cleanup_option(args):
    """--cleanup (whole path), --join-cleanup (near the join only) or neither (the paper)."""
    from repro.core.reconstruct import Cleanup

    return Cleanup.JOIN if args.join_cleanup else Cleanup.parse(bool(args.cleanup))  # checked by PlanOptions


def parser() -> argparse.ArgumentParser:
    from repro import __version__

    top = _Parser(prog="repro", description=DESCRIPTION)
    top.add_argument("--version", action="version", version=f"repro {__version__}")
    sub = top.add_subparsers(dest="stage", required=True, parser_class=_Parser)
    for group in GROUPS:
        importlib.import_module(f"repro.cli.{group}").add(sub)
    return top


def stages() -> dict:
    """Every stage's name and handler, as the parser holds them."""
    choices = parser()._subparsers._group_actions[0].choices
    return {name: sub.get_default("handler") for name, sub in choices.items()}


# Stages that load TensorFlow; its C++ start-up log lines ignore TF_CPP_MIN_LOG_LEVEL.
TENSORFLOW_STAGES = {"train", "export", "paper", "ship", "bench", "runs"}

# The optional modules of each extra in pyproject.toml: the base install (numpy, LiteRT) plans
# with .tflite files; everything else says which extra to install, before any output.
EXTRAS = {
    "pipeline": ("tensorflow", "keras", "scipy", "matplotlib", "PIL", "tqdm"),
    "micro": ("tflite_micro",),
    "bench": ("tcod",),
    "maps": ("yaml", "PIL"),
    "ros": ("rclpy",),
}


def _installed(module: str) -> bool:
    if module in sys.modules:
        return sys.modules[module] is not None  # None: blocked, as a test blocks it
    return importlib.util.find_spec(module) is not None


def _needed(args) -> list[tuple[str, str]]:
    """(module, what needs it) for this command."""
    keras_model = str(getattr(args, "model", None) or "").endswith(".keras")
    if args.stage == "plan":
        from repro.data.mapio import IMAGE_SUFFIXES

        needs = [("matplotlib", "--png")] if args.png else []
        if str(args.map).lower().endswith(IMAGE_SUFFIXES):
            needs.append(("PIL", "a picture map"))
        if str(args.map).lower().endswith((".yaml", ".yml")):
            needs += [("yaml", "a ROS YAML map"), ("PIL", "a ROS YAML map")]
        return needs + (
            [("tensorflow", "a .keras model"), ("keras", "a .keras model")] if keras_model else []
        )
    if args.stage == "ros":
        return [("rclpy", "repro ros")]
    what = f"the {args.stage} stage"
    if args.stage == "evaluate":
        modules = ("scipy", "tqdm", *(("tensorflow", "keras") if keras_model else ()))
        return [(m, what) for m in modules]
    needs = [(m, what) for m in EXTRAS["pipeline"]]
    if keras_backend() != "tensorflow":  # repro.nn.backend: training alone runs on another one
        if args.stage != "train":
            raise InputError(
                f"KERAS_BACKEND={keras_backend()} serves repro train alone; {what} runs on TensorFlow"
            )
        needs = [(keras_backend() if m == "tensorflow" else m, why) for m, why in needs]
    if args.stage == "bench" and args.what == "parity":
        needs.append(("tflite_micro", "bench parity"))
    if args.stage == "bench" and args.what == "latency":
        needs.append(("tcod", "bench latency"))
    return needs


def check_extras(args) -> None:
    """One line naming the extra to install where an optional module is missing."""
    for module, what in _needed(args):
        if not _installed(module):
            # the smallest extra that brings it: a picture map needs maps (Pillow), not the pipeline
            extra = min(
                (name for name, modules in EXTRAS.items() if module in modules), key=lambda n: len(EXTRAS[n])
            )
            raise InputError(f'{what} needs {module}, which is not installed: pip install "repro[{extra}]"')


def keras_backend() -> str:
    """The Keras backend ``KERAS_BACKEND`` names (TensorFlow's by default), read before Keras loads."""
    return os.environ.get("KERAS_BACKEND", "tensorflow")


def _quiet_tensorflow_start() -> None:
    """Import TensorFlow and probe its devices with file descriptor 2 pointed at /dev/null.

    Its start-up lines (oneDNN, CUDA probing) would otherwise bury the one-line errors and the
    progress bars this command prints; errors raised later still reach stderr.
    """
    from repro.core.runtime import silenced

    sys.stderr.flush()
    with silenced(2):
        import tensorflow as tf

        tf.config.list_physical_devices("GPU")


def main(argv=None) -> int:
    for name in ("stdout", "stderr"):  # started with >&- or 2>&-: what would be printed goes nowhere
        if getattr(sys, name) is None:
            setattr(sys, name, open(os.devnull, "w"))  # noqa: SIM115 - lives until exit
    args = None
    argv = list(sys.argv[1:] if argv is None else argv)
    ros_args = []  # ROS 2's own arguments, after --ros-args, are rclpy's to read (repro ros)
    if argv[:1] == ["ros"] and "--ros-args" in argv:
        argv, ros_args = argv[: argv.index("--ros-args")], argv[argv.index("--ros-args") :]
    try:
        args = parser().parse_args(joined_negative_points(argv))
        if ros_args:
            args.ros_args = ros_args
    except SystemExit as stop:  # argparse's usage errors (exit 2) and --help (exit 0)
        return int(stop.code or 0)
    except KeyboardInterrupt:  # while the stages' modules load
        print("interrupted", file=sys.stderr)
        return 130
    try:
        check_extras(args)
        keras_model = args.stage in ("plan", "evaluate") and str(args.model).endswith(".keras")
        tensorflow = keras_backend() == "tensorflow"
        if (args.stage in TENSORFLOW_STAGES or keras_model) and tensorflow:  # the default is TFLite
            _quiet_tensorflow_start()
        code = args.handler(args)
        sys.stdout.flush()  # a full disk or a closed pipe shows here, not at interpreter exit
        return code
    except OSError as error:
        if error.errno not in (errno.ENOSPC, errno.EPIPE):
            raise
        sys.stdout = open(os.devnull, "w")  # noqa: SIM115 - lives until exit, so the exit flush cannot fail
        if error.errno == errno.EPIPE:  # the reader left (| head): no error of the user's, as in other tools
            return 128 + 13  # what a shell reports for a command ended by SIGPIPE
        print(f"error: cannot write: {error.strerror}", file=sys.stderr)
        return 2
    except InputError as error:  # the user's input is wrong; anything else is a bug: a traceback
        print(f"error: {error.cli() if isinstance(error, OptionError) else error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        hint = "; rerun the same command with --resume to continue" if args and args.stage == "train" else ""
        print(f"interrupted{hint}", file=sys.stderr)
        return 130
