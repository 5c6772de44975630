"""Dataset files (section 2.2): format, splits, determinism, integrity, the released set."""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest
from oracle import dijkstra_costs

from repro.config import MAX_STARTS, PAPER
from repro.core.astar import astar, path_length
from repro.core.grid import path_map
from repro.data import authors, dataset
from repro.data.grids import forbidden_windows
from repro.files import InputError
from tests.conftest import ROOT


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    built = dataset.build(10, 60, seed=5, workers=1)
    path = tmp_path_factory.mktemp("data") / "small.npz"
    dataset.save(built, path)
    return path


def test_file_has_the_documented_arrays_and_no_pickles(small):
    with np.load(small, allow_pickle=False) as archive:
        assert sorted(archive.files) == sorted(dataset.ARRAYS)
        assert archive["maps"].dtype == np.uint8 and archive["maps"].shape == (60, 10, 10)
        assert archive["starts"].shape == (60, 1, 2) and archive["goals"].shape == (60, 2)
        assert archive["paths"].dtype == np.uint8 and archive["paths"].shape == (60, 1, 10, 10)
        assert archive["lengths"].dtype == np.float64 and archive["lengths"].shape == (60, 1)


def test_samples_obey_the_generator_rules(small):
    data = dataset.load(small)
    for i in range(len(data)):
        grid, start, goal = data.maps[i], tuple(data.starts[i, 0]), tuple(data.goals[i])
        assert not forbidden_windows(grid).any()
        assert start != goal and math.dist(start, goal) >= 5
        assert grid[start] == 0 and grid[goal] == 0
        cost = dijkstra_costs(grid, start)[goal]
        assert data.lengths[i, 0] == pytest.approx(cost)
        on_path = data.paths[i, 0]
        assert on_path[start] == 1 and on_path[goal] == 1 and not (on_path & grid).any()


def test_manifest_records_seed_density_and_hash(small):
    manifest = json.loads(dataset.manifest_path(small).read_text())
    data = dataset.load(small)
    assert manifest["seed"] == 5 and manifest["samples"] == 60
    assert manifest["obstacle_density"] == pytest.approx(data.maps.mean())
    assert manifest["sha256"] == dataset.sha256_file(small)
    assert manifest["splits"] == {"train": [0, 52], "validation": [52, 56], "test": [56, 60]}


def test_paper_split_is_26000_2000_2000():
    assert dataset.split_bounds(30000) == {
        "train": (0, 26000),
        "validation": (26000, 28000),
        "test": (28000, 30000),
    }


def test_same_seed_gives_identical_bytes_whatever_the_workers(tmp_path):
    one, two = tmp_path / "one.npz", tmp_path / "two.npz"
    dataset.save(dataset.build(10, 40, seed=9, workers=1), one)
    dataset.save(dataset.build(10, 40, seed=9, workers=2), two)
    assert one.read_bytes() == two.read_bytes()
    other = tmp_path / "other.npz"
    dataset.save(dataset.build(10, 40, seed=10, workers=1), other)
    assert other.read_bytes() != one.read_bytes()


def test_a_subset_of_indices_reproduces_the_same_samples():
    whole = dataset.build(10, 30, seed=4, workers=1)
    tail = dataset.build(10, 30, seed=4, workers=1, indices=range(20, 30))
    assert (tail.maps == whole.maps[20:]).all() and (tail.goals == whole.goals[20:]).all()


def test_loader_rejects_a_changed_file(small, tmp_path):
    copy = tmp_path / "copy.npz"
    data = bytearray(small.read_bytes())
    data[-40] ^= 0xFF
    copy.write_bytes(bytes(data))
    dataset.manifest_path(copy).write_text(dataset.manifest_path(small).read_text())
    with pytest.raises(ValueError, match="sha256"):
        dataset.load(copy)


def test_loader_rejects_a_truncated_file(small, tmp_path):
    copy = tmp_path / "cut.npz"
    copy.write_bytes(small.read_bytes()[:500])
    with pytest.raises(ValueError, match="truncated"):
        dataset.load(copy, verify=False)


def test_loader_rejects_a_missing_file_or_manifest(tmp_path, small):
    with pytest.raises(ValueError, match="does not exist"):
        dataset.load(tmp_path / "nothing.npz")
    bare = tmp_path / "bare.npz"
    bare.write_bytes(small.read_bytes())
    with pytest.raises(ValueError, match="manifest"):
        dataset.load(bare)


def test_save_leaves_no_temporary_files(tmp_path):
    dataset.save(dataset.build(10, 5, seed=1, workers=1), tmp_path / "d.npz")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d.json", "d.npz"]


def test_multi_samples_have_three_reachable_corner_starts():
    data = dataset.build(15, 4, seed=2, multi=True, workers=1)
    assert data.starts.shape == (4, 3, 2)
    assert (data.starts[0] == [(0, 0), (14, 0), (0, 14)]).all() and (data.goals == (7, 7)).all()
    assert np.isfinite(data.lengths).all()


def test_released_set_reads_into_the_same_structure():
    data = authors.multi_set()
    assert data.maps.shape == (1000, 15, 15) and data.paths.shape == (1000, 3, 15, 15)
    assert 0.30 < data.maps.mean() < 0.36  # NOTES.md: about 33% obstacles
    assert not any(forbidden_windows(m).any() for m in data.maps)
    assert np.isfinite(data.lengths).all()


def test_our_astar_is_never_longer_than_the_authors():
    data = authors.multi_set(reference="theirs")
    longer_theirs = 0
    for i in range(len(data)):
        for k in range(3):
            start, goal = tuple(data.starts[i, k]), tuple(data.goals[i])
            ours = path_length(astar(data.maps[i], start, goal))
            assert ours <= data.lengths[i, k] + 1e-9
            longer_theirs += ours < data.lengths[i, k] - 1e-9
    # NOTES.md: their A* is not always optimal, on a small share of maps.
    assert longer_theirs < 0.05 * 3 * len(data)


def test_mixed_sets_have_one_to_three_starts_and_a_union_target():
    from repro.nn.train import arrays

    data = dataset.build(15, 60, seed=8, workers=1, max_starts=3)
    used = (data.starts[:, :, 0] >= 0).sum(axis=1)
    assert set(used) == {1, 2, 3}
    for i in range(len(data)):
        goal = tuple(data.goals[i])
        for k in range(used[i]):
            start = tuple(data.starts[i, k])
            assert math.dist(start, goal) >= 5
            assert data.lengths[i, k] == pytest.approx(dijkstra_costs(data.maps[i], start)[goal])
        assert not data.paths[i, used[i] :].any() and np.isnan(data.lengths[i, used[i] :]).all()
    x, y = arrays(data)
    assert (x[..., 1].sum(axis=(1, 2)) == used).all()
    assert (y[..., 0] == data.paths.max(axis=1)).all()


def test_figure_maps_read_as_a_single_path_set_with_the_authors_output():
    data, output = authors.figure_set()
    assert data.maps.shape == (1000, 10, 10) and data.starts.shape == (1000, 1, 2)
    assert output.shape == (1000, 10, 10) and np.isnan(output[0][tuple(data.starts[0, 0])])
    # The README's facts: every pair at least 5 apart; 1986 of 2000 ground truths are optimal.
    assert (np.hypot(*(data.starts[:, 0] - data.goals).T) >= 5).all()
    ours = np.array(
        [path_length(astar(m, tuple(s[0]), tuple(g))) for m, s, g in zip(data.maps, data.starts, data.goals)]
    )
    assert (ours <= data.lengths[:, 0] + 1e-9).all() and (ours < data.lengths[:, 0] - 1e-9).sum() < 20


@pytest.mark.parametrize("multi", [False, True])
def test_the_authors_tie_break_changes_only_the_target_among_equal_paths(multi):
    kind = {"multi": True, "generator": "text"} if multi else {"generator": "released"}
    ours = dataset.build(10, 40, seed=3, workers=1, tie_break="ours", **kind)
    theirs = dataset.build(10, 40, seed=3, workers=1, **kind)  # the default (issue 47)
    assert ours.manifest["tie_break"] == "ours" and theirs.manifest["tie_break"] == "authors"
    for name in ("maps", "starts", "goals"):
        assert np.array_equal(getattr(ours, name), getattr(theirs, name))
    assert np.allclose(ours.lengths, theirs.lengths)
    assert not np.array_equal(ours.paths, theirs.paths)
    for i in range(len(theirs)):  # each target is the rule's own A* path
        goal = tuple(theirs.goals[i])
        for k, start in enumerate(theirs.starts[i]):
            path = astar(theirs.maps[i], tuple(start), goal, tie_break="authors")
            assert np.array_equal(theirs.paths[i, k], path_map((10, 10), path))
    with pytest.raises(InputError, match="--tie-break must be one of ours, authors"):
        dataset.build(10, 4, seed=3, workers=1, tie_break="fifo")


def test_repro_data_draws_the_authors_targets_unless_told_ours():
    from repro.cli import parser

    args = ["data", "--size", "10", "--samples", "1", "--out", "x.npz"]
    assert PAPER.tie_break == "authors" and parser().parse_args(args).tie_break == "authors"
    assert parser().parse_args([*args, "--tie-break", "ours"]).tie_break == "ours"


def test_make_data_rebuilds_each_set_with_the_tie_break_its_model_was_trained_on():
    """The sets of the models shipped before the authors' rule became the default keep ours
    (their manifests' sha256); the sets named for the authors' rule say it."""
    text = (ROOT / "Makefile").read_text()
    rules = re.findall(r"^(data/\S+\.npz):.*\n\t(.*repro data.*)$", text, flags=re.MULTILINE)
    assert len(rules) == 9  # the paper's two rules, data-extra's four, the experiment's two, 3D's
    assert "OURS_TIES := --tie-break ours" in text and dataset.MAKE_DATA_TIE_BREAK == "ours"
    for target, recipe in rules:
        # issue 56's 3D set came after the choice: the authors' rule, as the release draws it
        expected = "--tie-break authors" if "authors" in target or "3d" in target else "$(OURS_TIES)"
        assert expected in recipe, target
    extra = re.search(r"^data-extra:(.*(?:\\\n.*)*)", text, flags=re.MULTILINE).group(1)
    assert "data/released_authors_10.npz" in extra  # the calibration set of the next fcn_10_released


def test_the_authors_tie_break_draws_their_own_paths_on_their_multi_path_set():
    data = authors.multi_set(reference="theirs")
    ours, theirs = (authors.tie_break_agreement(data, rule) for rule in ("ours", "authors"))
    share = theirs["matched"] / theirs["optimal"]
    print(
        f"authors' multi-path set: the authors' rule draws their path on {theirs['matched']} of "
        f"{theirs['optimal']} optimal paths ({100 * share:.1f} %), ours on {ours['matched']}; "
        f"{theirs['tied']} have several shortest paths ({theirs['tied_matched']} drawn alike)"
    )
    assert share >= 0.98  # issue 47: at least 98 % where theirs is optimal
    assert ours["matched"] / ours["optimal"] < 0.5  # the rule matters: ours draws another path
    assert 0.75 < theirs["tied"] / theirs["optimal"] < 0.85  # NOTES.md: 80 % of the maps are tied


@pytest.mark.parametrize("name, message", [("x.json", "ends in .npz"), ("x.npz/", "directory")])
def test_dataset_names_that_would_lose_data_are_refused(tmp_path, name, message):
    (tmp_path / "x.npz").mkdir()
    with pytest.raises(InputError, match=message):
        dataset.check_dataset_path(tmp_path / name)


def test_start_counts_and_workers_out_of_range_are_refused():
    for bad in ({"max_starts": 0}, {"max_starts": MAX_STARTS + 1}, {"workers": -1}):
        with pytest.raises(InputError):
            dataset.build(10, 2, seed=1, **bad)


@pytest.mark.parametrize(
    "change, message",
    [
        (lambda d: d.starts.__setitem__((0, 0), (10, 3)), "a start (10, 3) lies outside the 10x10 grid"),
        (lambda d: d.goals.__setitem__(1, (-2, 0)), "a goal (-2, 0) lies outside the 10x10 grid"),
    ],
)
def test_a_dataset_with_points_off_its_grid_is_refused_by_every_stage(tmp_path, capsys, change, message):
    from repro.__main__ import main

    data = dataset.build(10, 6, seed=2, workers=1)
    change(data)
    path = tmp_path / "bad.npz"
    dataset.save(data, path)
    for argv in (["mapstats", str(path)], ["train", "--data", str(path), "--out", str(tmp_path / "r")]):
        assert main(argv) == 2
        assert message in capsys.readouterr().err
    assert not (tmp_path / "r").exists()


def test_an_empty_dataset_or_a_garbage_archive_is_one_line(tmp_path, capsys):
    from repro.__main__ import main

    empty = dataset.build(10, 1, seed=2, workers=1).subset(slice(0, 0))
    dataset.save(empty, tmp_path / "empty.npz")
    assert main(["mapstats", str(tmp_path / "empty.npz")]) == 2
    assert "holds no maps" in capsys.readouterr().err
    import json

    from repro.files import sha256_file

    np.savez(tmp_path / "junk.npz", things=np.array([object()], dtype=object))
    (tmp_path / "junk.json").write_text(json.dumps({"sha256": sha256_file(tmp_path / "junk.npz")}))
    assert main(["mapstats", str(tmp_path / "junk.npz")]) == 2
    err = capsys.readouterr().err
    assert "not a dataset" in err and "allow_pickle" not in err and len(err.strip().splitlines()) == 1
