"""The main job (``make paper``): every table and figure of section 3 from the shipped models.

It regenerates the test splits from their seeds (sample i depends on (seed, i) alone, so the
2000 test maps are drawn without the 28000 before them), reads the authors' own test sets from
``data/authors/``, scores each shipped ``fcn_{n}.keras`` once per set (``Scorer``), and writes
``results/results.json``, ``results/tables.md`` and the figures.
"""

from __future__ import annotations

import json
import platform
import sys
from pathlib import Path

from repro.config import OURS, PAPER
from repro.core.cpu import describe
from repro.data import authors, goals
from repro.data.dataset import multi_set, test_split
from repro.data.mapstats import map_statistics
from repro.files import InputError, atomic_write_bytes, read_json
from repro.files import json_ready as clean
from repro.nn.backend import hardware
from repro.paper import beyond, evaluate, joins, plots, symmetric, three_d
from repro.paper.authors10 import AUTHORS_NETWORK, authors_ten, figure_maps
from repro.paper.cells import CELLS
from repro.paper.goals import one_to_many
from repro.paper.report import tables_markdown, update_readme, update_reproduction
from repro.paper.scoring import Scorer
from repro.registry import FAMILIES_3D, GENERAL, family_of_file, find


def shipped_models(models_dir: Path) -> dict[int, Path]:
    """The paper's three models (section 2.3) that ``models_dir`` holds, by map size."""
    return {n: model.keras for n in PAPER.sizes if (model := find(models_dir, n))}


PARTS = ("paper", "beyond")  # make paper: the paper's tables and figures; make beyond: the rest


def run_paper(
    models_dir="export",
    out_dir="results",
    limit: int | None = None,
    authors_dir=authors.AUTHORS_DIR,
    reproduction=None,
    readme=None,
    parts=PARTS,
) -> dict:
    """Evaluate every shipped model and write tables and figures; ``limit`` maps per set (tests).

    ``parts``: ``"paper"`` the paper's tables and figures (section 3) and the faithful rows;
    ``"beyond"`` the tables beyond it (symmetric views, one start to several goals, the
    released-style comparison, multi-path training and re-prediction, the walk's joins). Each
    part replaces its own keys of ``out_dir/results.json`` and keeps the other's."""
    models_dir, out_dir = Path(models_dir), Path(out_dir)
    if limit is not None and limit < 1:
        raise InputError(f"--limit must be at least 1, got {limit}")
    unknown = [p for p in parts if p not in PARTS]
    if unknown or not parts:
        raise InputError(f"parts of the paper job are {', '.join(PARTS)}, got {', '.join(parts) or 'none'}")
    found = shipped_models(models_dir)
    if not found:
        raise InputError(
            f"no shipped model fcn_{{10,15,20}}.keras in {models_dir}/: train one with `make train`"
        )
    scorer = Scorer(out_dir / CELLS)
    tests = {n: test_split(n, limit=limit) for n in PAPER.sizes}
    multi_size = min(found, key=lambda n: abs(n - PAPER.multi_size))
    released = authors.multi_set(authors_dir)
    multi_sets = {
        "generated": multi_set(limit),
        "released": released.subset(slice(0, limit)) if limit else released,
    }
    previous = out_dir / "results.json"
    results = read_json(previous, "results file of repro paper") if previous.is_file() else {}
    if results.get("limit") != limit or results.get("models_dir") != models_dir.as_posix():
        results = {}  # another run's keys are not this one's
    results.update({"models": {n: str(p) for n, p in found.items()}, "limit": limit})
    results["models_dir"] = models_dir.as_posix()
    manifest = models_dir / "MANIFEST.json"
    if manifest.is_file():
        before = scored_files(results)
        results["manifest"] = json.loads(manifest.read_text())["models"]
        # each part's tables hold the files it scored: make paper alone after a ship leaves the
        # tables of make beyond on the files before (write_tables says so)
        results["scored_files"] = {**before, **dict.fromkeys(parts, _model_files(results["manifest"]))}
    if "paper" in parts:
        results.update(
            _paper_part(scorer, found, tests, multi_size, multi_sets, models_dir, out_dir, limit, authors_dir)
        )
    if "beyond" in parts:
        results.update(
            _beyond_part(scorer, found, tests, multi_size, multi_sets, models_dir, limit, authors_dir)
        )
    timing = dict(results.get("timing") or {})
    minutes = round(scorer.cells.seconds / 60, 1)  # with the minutes of a run it resumed
    for part in parts:  # what each make target cost, on which CPU (README quotes it)
        timing[part] = {"minutes": minutes if len(parts) == 1 else None, "cpu": describe(), "limit": limit}
        if scorer.cells.read_back:
            timing[part]["resumed_cells"] = scorer.cells.read_back
    results["timing"] = timing
    results["evaluations"] = scorer.evaluations
    results["runs"] = scored_runs(out_dir)
    atomic_write_bytes(
        out_dir / "results.json", (json.dumps(clean(results), indent=2, allow_nan=False) + "\n").encode()
    )
    write_tables(out_dir, reproduction, models_dir, readme, refuse_stale=False)
    scorer.finish()
    return results


def _paper_part(
    scorer, found, tests, multi_size, multi_sets, models_dir, out_dir, limit, authors_dir
) -> dict:
    """Section 3's tables and figures, and the faithful rows on the authors' 10x10 maps."""
    results = {"single": {}, "multi": {}, "multi_model": multi_size}
    details = {}
    for trained, path in found.items():
        for tested, data in tests.items():
            outcome = scorer.single(path, f"text {tested}", data)
            results["single"].setdefault(trained, {})[tested] = outcome["summary"]
            details[(trained, tested)] = outcome
    multi_details = {}
    for name, data in multi_sets.items():
        outcome = scorer.multi(found[multi_size], f"multi {name}", data)
        results["multi"][name] = outcome["rows"]
        multi_details[name] = (outcome, data)
    theirs = authors.multi_set(authors_dir, reference="theirs")
    results["released_astar"] = compare_released_astar(theirs.subset(slice(0, limit)) if limit else theirs)
    families = {
        "authors' released": multi_sets["released"],
        "ours, text generator (15x15 test)": tests[15],
        "ours, fitted generator (15x15 test)": test_split(15, "released", limit),
    }
    plots.map_families({name.split(" (")[0]: d.maps for name, d in families.items()}, out_dir / "maps.png")
    # The single-path 10x10 families too: their start/goal placement is what the fit reproduces.
    figures = authors.figure_set(authors_dir)[0]
    families["authors' 10x10 test maps"] = figures.subset(slice(0, limit)) if limit else figures
    families["ours, text generator (10x10 test)"] = tests[10]
    families["ours, fitted generator (10x10 test)"] = test_split(10, "released", limit)
    families["ours, matched generator (10x10 test)"] = test_split(10, "matched", limit)
    results["map_statistics"] = {
        name: map_statistics(d.maps, d.lengths, d.starts, d.goals) for name, d in families.items()
    }
    results["authors_10"] = authors_ten(scorer, models_dir, limit, authors_dir)
    largest = max(PAPER.sizes)
    timing_model = found.get(largest, found[multi_size])
    astar_timing = evaluate.time_astar(tests[largest])
    fcn_seconds = evaluate.time_single_maps(scorer.keras(timing_model), tests[largest])
    device = f"{hardware()} ({platform.machine()}), Keras single-map call"
    results["runtime"] = evaluate.runtime_study(astar_timing, fcn_seconds, device)
    write_figures(out_dir, tests, details, multi_details, results, astar_timing, fcn_seconds)
    results["three_d"] = three_d.evaluate_3d(models_dir, three_d.SIZES_PAPER, limit, scorer.cells)
    return results


def _beyond_part(scorer, found, tests, multi_size, multi_sets, models_dir, limit, authors_dir) -> dict:
    """The tables beyond the paper (``make beyond``)."""
    results = {}
    figures_data, _, network_output = figure_maps(limit, authors_dir)
    results["authors_views"] = symmetric.authors_views(scorer, models_dir, figures_data)
    results["views"] = {
        "views": symmetric.VIEWS,
        "timed_maps": symmetric.TIMED_MAPS,
        "single": symmetric.single_views(scorer, found, tests),
        "multi": symmetric.multi_views(scorer, models_dir, multi_sets),
    }
    goal_sets = {
        "generated": goals.reversed_set(multi_sets["generated"], "our generated multi-path test set"),
        "released": goals.reversed_set(multi_sets["released"]),
    }
    results["goals"] = one_to_many(scorer, models_dir, goal_sets)
    results["released_comparison"] = beyond.released_comparison(scorer, models_dir, tests, multi_sets, limit)
    results["beyond"] = beyond.beyond_the_paper(
        scorer, models_dir, multi_sets, tests[PAPER.multi_size], limit
    )
    # the join study reads every cell walked by the paper's walk alone: the paper's own cells too
    for path in found.values():
        for tested, data in tests.items():
            scorer.single(path, f"text {tested}", data)
    for name, data in multi_sets.items():
        scorer.multi(found[multi_size], f"multi {name}", data)
    authors_ten(scorer, models_dir, limit, authors_dir)
    if three_d.SIZES_BEYOND:
        results["three_d_beyond"] = three_d.evaluate_3d(models_dir, three_d.SIZES_BEYOND, limit, scorer.cells)
    results["joins"] = joins.join_study(
        [
            (f"{AUTHORS_NETWORK} on the authors' 10x10 figure maps", figures_data, network_output, 1),
            *scorer.walked(),
        ]
    )
    return results


def scored_runs(out_dir: Path) -> dict:
    """The best-of-five records ``repro runs`` left in ``out_dir`` (``runs_<name>.json``), by name."""
    return {
        path.stem.removeprefix("runs_"): read_json(path, "runs record of repro runs")
        for path in sorted(Path(out_dir).glob("runs_*.json"))
    }


def write_tables(out_dir, reproduction=None, models_dir=None, readme=None, refuse_stale=True) -> None:
    """``tables.md`` (and the block of ``reproduction``) drawn from ``out_dir/results.json``.

    The runs records ``repro runs`` wrote since, and the manifest's training record where the
    scored files are unchanged (``current_manifest``), go into results.json too, so that it keeps
    what its tables show. A part of the job whose scored files were shipped over since
    (``stale_parts``) is refused, or with ``refuse_stale=False`` (the job that has just scored the
    other part) named in a warning on stderr.
    """
    out_dir = Path(out_dir)
    path = out_dir / "results.json"
    saved = read_json(path, "results file of repro paper")
    folder = Path(models_dir or saved.get("models_dir", "export"))
    manifest = current_manifest(saved.get("manifest"), folder, path)
    recorded, stale = stale_parts(saved, folder)
    if stale:
        message = "; ".join(
            f"the tables of make {part} were scored with other files of {', '.join(names)}: run `make {part}`"
            for part, names in stale.items()
        )
        if refuse_stale:
            raise InputError(message)
        print(f"warning: {message}", file=sys.stderr)
    results = {**saved, "runs": scored_runs(out_dir), **({"scored_files": recorded} if recorded else {})}
    if manifest is not None:
        results["manifest"] = manifest
    if results != saved:
        atomic_write_bytes(path, (json.dumps(clean(results), indent=2, allow_nan=False) + "\n").encode())
    atomic_write_bytes(out_dir / "tables.md", tables_markdown(results).encode())
    if reproduction:
        update_reproduction(reproduction, results, out_dir.name)
    if readme:
        update_readme(readme, results)


# Families no table of the paper scores (beyond the paper; make bench-scale scores them): shipping
# one changes the training record the tables list, not a score.
UNSCORED = (GENERAL,)


def current_manifest(scored: dict | None, models_dir: Path, results_path: Path) -> dict | None:
    """The shipped models' training record as the manifest has it now, where their files are the
    ones scored.

    A best of more runs whose best is the shipped network rewrites only its manifest entry (runs,
    epochs; ``repro ship`` keeps the files), so the tables may show the new record with nothing
    scored again. A file changed, or a model added or gone, leaves the scores stale: refused,
    except for the families the paper job never scores (``UNSCORED``).
    """
    path = models_dir / "MANIFEST.json"
    if scored is None or not path.is_file():
        return scored
    now = read_json(path, "manifest")["models"]
    changed = sorted(set(scored) ^ set(now))
    changed += sorted(n for n in set(scored) & set(now) if not _kept(_networks(scored[n]), _networks(now[n])))
    changed = [name for name in changed if family_of_file(name) not in UNSCORED]
    if changed:
        raise InputError(
            f"{', '.join(changed)} in {path} changed since {results_path} was scored: "
            "run `make paper` to score the shipped models again"
        )
    return now


def scored_files(saved: dict) -> dict:
    """Each part's scored model files, by model (``results.json``'s ``scored_files``); a results
    file written before that record existed reads as its ``manifest``'s, for every part it timed."""
    if "scored_files" in saved:
        return dict(saved["scored_files"])
    if not saved.get("manifest"):
        return {}
    return dict.fromkeys(saved.get("timing") or {}, _model_files(saved["manifest"]))


def stale_parts(saved: dict, models_dir: Path) -> tuple[dict, dict]:
    """Each part's scored files (``scored_files``) and the parts whose files the manifest in
    ``models_dir`` has shipped over since, with the models that changed (``UNSCORED`` aside)."""
    recorded = scored_files(saved)
    path = models_dir / "MANIFEST.json"
    if not recorded or not path.is_file():
        return recorded, {}
    now = _model_files(read_json(path, "manifest")["models"])
    stale = {}
    for part, files in recorded.items():
        changed = sorted(
            n for n in set(files) | set(now) if n not in files or n not in now or not _kept(files[n], now[n])
        )
        ignored = (*UNSCORED, *unscored_3d(part))
        if changed := [name for name in changed if family_of_file(name) not in ignored]:
            stale[part] = changed
    return recorded, stale


def unscored_3d(part: str) -> tuple[str, ...]:
    """The 3D families where ``part`` scores no 3D size (``repro.paper.three_d``'s sizes)."""
    sizes = three_d.SIZES_PAPER if part == "paper" else three_d.SIZES_BEYOND
    return () if sizes else tuple(FAMILIES_3D.values())


def _model_files(models: dict) -> dict:
    """``_networks`` of every entry of a manifest's ``models``, by model."""
    return {name: _networks(entry) for name, entry in models.items()}


def _kept(scored: dict, now: dict) -> bool:
    """Whether every file scored is shipped still with the same sha256. A file added since (a new
    variant, ``repro export --all --missing``) was not scored and changes no score."""
    return all(now.get(name) == digest for name, digest in scored.items())


def _networks(entry: dict) -> dict:
    """A manifest entry's model files and their sha256: the sidecar JSON files aside, whose
    planning record may be rewritten with the networks unchanged (``repro.nn.ship.refresh_planning``)."""
    return {name: digest for name, digest in entry["files"].items() if not name.endswith(".json")}


def compare_released_astar(released) -> dict:
    """Our A* against the authors' paths on their released maps (NOTES.md: theirs is not always optimal)."""
    ours = authors.optimum_lengths(released.maps, released.starts, released.goals)
    excess = released.lengths - ours
    return {
        "paths": int(excess.size),
        "ours_longer": int((excess < -OURS.length_tolerance).sum()),
        "theirs_longer": int((excess > OURS.length_tolerance).sum()),
        "maps_affected": int((excess > OURS.length_tolerance).any(axis=1).sum()),
        "max_excess": float(excess.max()),
    }


def write_figures(out_dir: Path, tests, details, multi_details, results, astar_timing, fcn_seconds) -> None:
    rows = [(f"{n}x{n}", details[(n, n)], tests[n], 1) for n in PAPER.sizes if (n, n) in details]
    plots.example_figure(rows, out_dir / "examples_single.png")
    trained = sorted(results["single"])
    series = {f"trained {t}x{t}": [results["single"][t][n] for n in PAPER.sizes] for t in trained}
    plots.bar_chart(
        [f"test {n}x{n}" for n in PAPER.sizes], series, out_dir / "bars_single.png", "Single paths"
    )
    multi_series = {
        name: [results["multi"][name][k] for k in sorted(results["multi"][name])] for name in results["multi"]
    }
    plots.bar_chart(
        ["1 path", "2 paths", "3 paths"], multi_series, out_dir / "bars_multi.png", "Multiple paths"
    )
    for name, (outcome, data) in multi_details.items():
        rows = [(f"{k} path(s)", outcome["details"][k], data, k) for k in sorted(outcome["details"])]
        plots.example_figure(rows, out_dir / f"examples_multi_{name}.png")
    plots.runtime_figure(
        astar_timing["steps"],
        astar_timing["seconds"],
        fcn_seconds,
        results["runtime"],
        out_dir / "runtime.png",
    )
