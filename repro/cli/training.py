"""Training stages (section 2.3): train, ship a finished run, export TFLite files.

Each stage's options and its handler side by side; the handler is a thin shell over one
function of the pipeline.
"""

from __future__ import annotations

import sys

from repro.cli import finite, stage
from repro.config import NETWORKS_3D, OURS, PAPER, PRECISIONS
from repro.files import InputError

NETWORKS = ("fcn", *NETWORKS_3D)  # repro.nn.model.NETWORKS, named here without loading TensorFlow


def _train(args) -> int:
    from repro.nn import record, train

    if not 0 <= args.seed <= 2**32 - args.runs:  # Keras seeds are 32-bit; run r uses seed + r
        raise InputError(f"--seed must be 0 to {2**32 - args.runs} for {args.runs} runs, got {args.seed}")
    if args.pause_after is not None and args.pause_after < 0:
        raise InputError(f"--pause-after must be 0 or more minutes, got {args.pause_after}")

    from repro.nn.cluster import join_cluster

    if join_cluster(args.workers, args.worker_index) is not None:  # several machines (issue 68)
        from repro.nn.cluster import train_cluster

        done = train_cluster(args.data, args.out, epochs=args.epochs, seed=args.seed, init=args.init)
        print(
            f"{args.out}: {len(done['history'])} epochs on {done['workers']} workers, best val accuracy "
            f"{done['best_val_accuracy']:.5f}"
        )
        return 0
    if args.adopt:
        state = record.adopt_shipped(args.adopt, args.out, args.data)
        print(
            f"{args.out}/run_0: {args.adopt} as run 0 (best epoch {state['best_epoch']} of {state['epoch']})"
        )
        return 0
    options = train.TrainOptions(
        runs=args.runs,
        epochs=args.epochs,
        seed=args.seed,
        resume=args.resume,
        verbose=args.verbose,
        precision=train.auto_precision() if args.precision == "auto" else args.precision,
        only_run=args.only_run,
        network=args.network,
        init=args.init,
        path_weight=args.path_weight,
        pause_after=None if args.pause_after is None else 60 * args.pause_after,
        score_maps=args.score_maps,
        plateau=args.plateau,
    )
    summary = train.train(args.data, args.out, options)
    if not summary["finished"]:
        print(f"runs {summary['waiting_for']} have not finished; the best of {args.runs} waits for them")
        return 0
    print(
        f"best run {summary['best_run']} of {summary['best_of']}: "
        f"val_accuracy {summary['best_val_accuracy']:.5f} -> {args.out}/{summary['model']}"
    )
    return 0


def _ship(args) -> int:
    from repro.nn.ship import ship

    record = ship(args.run, args.out, name=args.name, calibration=args.calibration)
    print(
        f"shipped {len(record['files'])} files, best run {record['best_run']} of {record['best_of_runs']}, "
        f"val_accuracy {record['best_val_accuracy']:.5f}"
    )
    return 0


def _export(args) -> int:
    from repro.nn.ship import check_exports, reexport, reexport_all

    if (args.model is None) == (not args.all):
        raise InputError("give --model FILE, or --all for every shipped model in --out")
    if args.check and not args.all:
        raise InputError("--check compares every shipped model: give it with --all")
    if args.missing and (not args.all or args.check):
        raise InputError("--missing adds what the shipped models lack: give it with --all, without --check")
    if args.all and (args.data or args.size):
        raise InputError(
            "--all re-exports each model on its own recorded dataset and size: no --data or --size"
        )
    out = args.out or ("export" if args.all else None)
    if out is None:
        raise InputError("give --out FOLDER for the exported files")
    if args.check:
        rows = check_exports(out, maps=args.maps, calibration=args.calibration)
        for row in rows:
            if row["identical"]:
                detail = "identical bytes"
            elif "same_paths" not in row:
                detail = "not shipped (repro export --all --missing adds it)"
            else:
                detail = (
                    f"same paths {100 * row['same_paths']:.1f} %, "
                    f"max output difference {row['max_abs_difference']:.2e}"
                )
            print(f"{row['file']}: {detail}: {'within tolerance' if row['within'] else 'OUT OF TOLERANCE'}")
        return 0 if all(row["within"] for row in rows) else 1
    if args.all:
        files = reexport_all(out, calibration=args.calibration, missing=args.missing)
    else:
        files = reexport(args.model, out, size=args.size, data=args.data, calibration=args.calibration)
    for path in files:
        print(f"wrote {path} ({path.stat().st_size / 1e6:.2f} MB)")
    return 0


def add(sub) -> None:
    p = stage(
        sub,
        "train",
        "train the FCN (section 2.3)",
        "Example: repro train --data data/single_10.npz --out runs/fcn_10 --runs 5 --resume",
    )
    p.add_argument("--data", required=True, help="dataset .npz")
    p.add_argument("--out", required=True, help="run directory")
    p.add_argument("--runs", type=int, default=PAPER.runs, help="independent runs; the best is kept")
    p.add_argument(
        "--epochs", type=int, default=OURS.max_epochs, help="epoch cap (early stopping normally ends first)"
    )
    p.add_argument("--seed", type=int, default=0, help="seed of the first run; run r uses seed + r")
    p.add_argument(
        "--network",
        choices=NETWORKS,
        default=None,
        help="fcn: the paper's 2D network; fcn3d: its 3x3x3 twin as the text describes it (a 3D set's "
        "default); fcn3d_release: the release's 3D widths (1024, 512, 256, 128 first), for a GPU",
    )
    p.add_argument(
        "--init",
        default=None,
        metavar="MODEL",
        help="start each new run from this .keras model's weights (same network: a curriculum, "
        "smaller maps first; a 2D fcn model for a 3D run: its 3x3 kernels inflated to 3x3x3, "
        "e.g. export/fcn_10.keras); not in the paper: our choice",
    )
    p.add_argument(
        "--path-weight",
        type=finite,
        default=None,
        metavar="W",
        help="weight of each path cell in the MSE, 1 elsewhere (default: the paper's plain MSE); "
        "not in the paper: our choice for 3D maps, whose path cells are under 2.5%% of a map",
    )
    p.add_argument(
        "--score-maps",
        type=int,
        default=None,
        metavar="N",
        help="after each epoch, SR, OP and the share within 10%% of the optimum on the set's first N "
        "test maps, one view with and without the authors' clean-up, in the log and state.json "
        "(not in the paper: our choice)",
    )
    p.add_argument(
        "--plateau",
        type=finite,
        default=None,
        metavar="POINTS",
        help="with --score-maps: stop once two successive epochs each gained less than POINTS of "
        "the share within 10%% with the clean-up (not in the paper: issue 68's rule for the 3D run)",
    )
    p.add_argument("--resume", action="store_true", help="continue killed runs, skip finished ones")
    p.add_argument(
        "--only-run",
        type=int,
        default=None,
        help="train run R alone (seed + R); the best of --runs is written once every run has finished",
    )
    p.add_argument(
        "--adopt",
        default=None,
        metavar="MODEL",
        help="record a shipped best-of-one model (its manifest entry) as the finished run 0 of --out",
    )
    p.add_argument(
        "--pause-after",
        type=finite,
        default=None,
        metavar="MINUTES",
        help="after this many minutes of this command (all its runs together), stop at the first "
        "epoch that is the current run's best (resumable; its checkpoint.keras and state.json "
        "alone carry it)",
    )
    p.add_argument(
        "--verbose",
        type=int,
        default=1 if sys.stdout is not None and sys.stdout.isatty() else 2,
        help="Keras: 1 a progress bar, 2 a line per epoch",
    )
    p.add_argument(
        "--precision",
        choices=(*PRECISIONS, "auto"),
        default=None,
        help="arithmetic of the hidden layers (default: float32 for a new run, a resumed run keeps its own); "
        "mixed_bfloat16 is our choice for CPUs with bfloat16 units, recorded per epoch in state.json; "
        "auto: mixed_bfloat16 where this CPU has them (AVX-512 BF16 or AMX), else float32 "
        "(make bench-steps measures both)",
    )
    p.add_argument(
        "--workers",
        default=None,
        help="host:port,host:port,...: train on this cluster under tf.distribute's "
        "MultiWorkerMirroredStrategy, each worker its shard of the set (or set TF_CONFIG); "
        "start the same command on every machine with its --worker-index (repro.nn.cluster)",
    )
    p.add_argument(
        "--worker-index", type=int, default=None, help="this machine's place in --workers (0: the chief)"
    )
    p.set_defaults(handler=_train)
    p = stage(
        sub,
        "ship",
        "copy a finished run's model to export/ with TFLite and manifest",
        "Example: repro ship --run runs/fcn_10 --name fcn_10",
    )
    p.add_argument("--run", required=True, help="a training output folder with summary.json")
    p.add_argument("--out", default="export", help="the folder of shipped models")
    p.add_argument("--name", default=None, help="shipped name (default: fcn_{n})")
    p.add_argument("--calibration", type=int, default=OURS.calibration_maps, help="calibration maps for int8")
    p.set_defaults(handler=_ship)
    p = stage(
        sub,
        "export",
        "TFLite float32 / float16 / int8 for LiteRT",
        "TFLite bytes depend on the CPU that converts them; --all --check compares outputs and paths "
        "with the shipped files instead. Exit codes: 0 done (--check: every file within tolerance), "
        "1 some file out of tolerance, 2 bad input. "
        "Example: repro export --model export/fcn_20.keras --out /tmp/tflite",
    )
    p.add_argument("--model", default=None, help="a .keras model")
    p.add_argument(
        "--all",
        action="store_true",
        help="every model of --out's MANIFEST.json, all or nothing: every dataset checked first, "
        "every file made before any is replaced",
    )
    p.add_argument(
        "--check",
        action="store_true",
        help="with --all: export into a scratch folder and compare with the shipped files (bytes, "
        "else outputs and paths within tolerance); nothing is replaced",
    )
    p.add_argument(
        "--missing",
        action="store_true",
        help="with --all: put in place only the files a model's manifest entry lacks (a variant "
        "added since it shipped); the shipped files keep their bytes",
    )
    p.add_argument("--maps", type=int, default=200, help="--check: test maps compared per file")
    p.add_argument("--out", default=None, help="output folder (--all: the shipped folder, default export)")
    p.add_argument(
        "--size", type=int, default=None, help="map side n (default: from the training record or name)"
    )
    p.add_argument(
        "--data",
        default=None,
        help="dataset whose train maps calibrate int8 (default: a shipped model's own, else generated maps)",
    )
    p.add_argument("--calibration", type=int, default=OURS.calibration_maps, help="calibration maps for int8")
    p.set_defaults(handler=_export)
