"""Data stages (section 2.2): generate a dataset, statistics of map sets, the authors' sets.

Each stage's options and its handler side by side; the handler is a thin shell over one
function of the pipeline.
"""

from __future__ import annotations

from pathlib import Path

from repro.cli import stage
from repro.config import DIMS, GENERATORS, MAX_STARTS, PAPER, TIE_BREAKS
from repro.files import InputError


def _data(args) -> int:
    from repro.data import dataset

    dataset.check_dataset_path(args.out)  # before the work, so a bad name loses nothing
    if args.seed is not None and args.seed < 0:
        raise InputError(f"--seed must be 0 or more, got {args.seed}")
    if args.seed is None:
        args.seed = dataset.default_seed(args.size, args.multi, args.generator, args.max_starts, args.dims)
    built = dataset.build(
        args.size,
        args.samples,
        args.seed,
        multi=args.multi,
        workers=args.workers,
        generator=args.generator,
        max_starts=args.max_starts,
        tie_break=args.tie_break,
        dims=args.dims,
    )
    manifest = dataset.save(built, args.out)
    print(
        f"wrote {args.out}: {manifest['samples']} maps {'x'.join([str(args.size)] * args.dims)}, "
        f"obstacle density {manifest['obstacle_density']:.4f}, "
        f"mean path length {manifest['path_length_mean']:.3f}"
    )
    return 0


def _mapstats(args) -> int:
    from repro.data.authors import read_any
    from repro.data.mapstats import map_statistics
    from repro.paper.maptable import statistics_table

    columns = {}
    for name in args.files:
        data = read_any(name)
        columns[Path(name).name] = map_statistics(data.maps, data.lengths, data.starts, data.goals)
    print(statistics_table(columns))
    return 0


def _fit_released(args) -> int:
    from repro.data.authors import AUTHORS_DIR
    from repro.data.corridors import FIT_SAMPLES
    from repro.data.fit import write_fit
    from repro.data.released import FIT_FILE

    draws = FIT_SAMPLES if args.draws is None else args.draws
    if draws < 1:
        raise InputError(f"--draws must be a positive count, got {draws}")
    out = args.out or FIT_FILE
    table = write_fit(args.authors or AUTHORS_DIR, out, draws=draws)
    weights = table["corridors"]
    print(
        f"fitted on {table['multi']['maps']} multi-path and {table['single']['maps']} single-path maps, "
        f"corridor weights on {weights['drawn_samples']} released-style draws "
        f"(the matched generator keeps {weights['acceptance']:.0%} of them) -> {out}"
    )
    return 0


def _authors(args) -> int:
    from repro.data.authors import AUTHORS_DIR, pack

    for path in pack(args.paper_data, args.out or AUTHORS_DIR):
        print(f"wrote {path} ({path.stat().st_size / 1e3:.0f} kB)")
    return 0


def add(sub) -> None:
    p = stage(
        sub,
        "data",
        "generate a dataset (section 2.2)",
        "Example: repro data --size 10 --samples 30000 --out data/single_10.npz",
    )
    p.add_argument("--size", type=int, required=True, help="map side n")
    p.add_argument(
        "--dims",
        type=int,
        choices=DIMS,
        default=2,
        help="2: section 2.2's maps; 3: the release's n x n x n maps of columns standing on the floor",
    )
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
        help="text: i.i.d. p_o=0.6 as section 2.2 says; released: fitted to the authors' maps; matched: "
        "released, its loops and near ties matched to theirs too; general: the general model's mixture",
    )
    p.add_argument(
        "--tie-break",
        choices=TIE_BREAKS,
        default=PAPER.tie_break,
        help="A*'s choice among equally short target paths: the authors' release's (the default: "
        "cells in order of path cost, ties to the smaller row, column) or ours (toward the goal "
        "first: the rule of the sets make data builds for the other shipped models)",
    )
    p.set_defaults(handler=_data)
    p = stage(
        sub,
        "mapstats",
        "statistics of datasets and of the authors' sets",
        "Example: repro mapstats data/authors/maze_10x10_figures.npz data/single_10.npz",
    )
    p.add_argument("files", nargs="+", help="dataset .npz files or data/authors/*.npz")
    p.set_defaults(handler=_mapstats)
    p = stage(
        sub,
        "fit-released",
        "refit the released-style generator on the authors' maps",
        "Example: repro fit-released",
    )
    # Path defaults live with their modules (None = theirs), so the parser loads no data layer.
    p.add_argument("--authors", default=None, help="folder of the authors' packed sets (data/authors)")
    p.add_argument("--out", default=None, help="the fit file (repro/data/released_fit.json)")
    p.add_argument(
        "--draws",
        type=int,
        default=None,
        help="released-style samples the matched generator's corridor weights are fitted on (4000)",
    )
    p.set_defaults(handler=_fit_released)
    p = stage(
        sub,
        "authors",
        "pack the authors' test sets from the workspace into data/authors",
        "Example: repro authors --paper-data ../shared/paper-data",
    )
    p.add_argument("--paper-data", default="../shared/paper-data", help="the workspace's paper-data folder")
    p.add_argument("--out", default=None, help="default: data/authors")
    p.set_defaults(handler=_authors)
