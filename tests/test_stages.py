"""The data-side stages through ``python -m repro``'s ``main``: data, mapstats, fit-released, authors."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from conftest import shared_path

from repro.__main__ import main
from repro.data import authors, dataset, released


def test_data_writes_a_dataset_and_its_manifest(tmp_path, capsys):
    out = tmp_path / "d.npz"
    argv = ["data", "--size", "10", "--samples", "12", "--out", str(out), "--workers", "1"]
    assert main(argv) == 0
    assert "wrote" in capsys.readouterr().out and len(dataset.load(out)) == 12
    assert json.loads(out.with_suffix(".json").read_text())["seed"] == 10  # the paper set's seed


def test_data_refuses_a_name_its_manifest_would_overwrite_before_any_work(tmp_path, capsys):
    out = tmp_path / "x.json"
    assert main(["data", "--size", "10", "--samples", "12", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "ends in .npz" in err[0] and not out.exists()


def test_mapstats_compares_the_authors_maps_with_a_generated_set(tmp_path, capsys):
    generated = tmp_path / "released_10.npz"
    dataset.save(dataset.build(10, 50, seed=3, generator="released", workers=1), generated)
    assert main(["mapstats", str(authors.AUTHORS_DIR / authors.FIGURES_FILE), str(generated)]) == 0
    table = capsys.readouterr().out
    row = next(line for line in table.splitlines() if line.startswith("| start on border"))
    theirs = row.split("|")[2].strip()
    assert theirs == "0.64 / 0.18"  # the README of the figure maps: 64% on the border, 19% corner
    assert "| A* path length <7 / 7-9" in table
    # issue 47's figures for the authors' maps: cycle rank 18.8, 6.5% with a second corridor within 20%
    assert "| free-cell cycle rank (4-connected) | 18.83 |" in table
    assert "| second corridor within 20% of the optimum | 0.065 |" in table


def test_fit_released_refuses_a_draw_count_below_one_before_any_work(tmp_path, capsys):
    out = tmp_path / "fit.json"
    assert main(["fit-released", "--out", str(out), "--draws", "0"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["error: --draws must be a positive count, got 0"] and not out.exists()


def test_fit_released_refits_every_table_from_an_authors_folder(tmp_path, capsys):
    small = tmp_path / "authors"
    small.mkdir()
    for name in (authors.MULTI_FILE, authors.FIGURES_FILE):
        with np.load(authors.AUTHORS_DIR / name) as archive:
            np.savez(small / name, **{key: archive[key][:30] for key in archive.files})
    out = tmp_path / "fit.json"
    assert main(["fit-released", "--authors", str(small), "--out", str(out), "--draws", "60"]) == 0
    printed = capsys.readouterr().out
    assert "fitted on 30 multi-path and 30 single-path maps, corridor weights on 60" in printed
    fit = json.loads(out.read_text())
    assert set(fit) == {"multi", "single", "placement", "corridors"} and fit["single"]["maps"] == 30
    assert fit["corridors"]["drawn_samples"] == 60
    assert fit["single"] != json.loads(released.FIT_FILE.read_text())["single"]  # refitted, not copied


def test_authors_stage_packs_the_workspace_sets(tmp_path, capsys):
    paper_data = shared_path("paper-data")
    assert main(["authors", "--paper-data", str(paper_data), "--out", str(tmp_path)]) == 0
    assert capsys.readouterr().out.count("wrote") == 2
    packed = authors.multi_set(tmp_path)
    shipped = authors.multi_set()
    assert (packed.maps == shipped.maps).all() and (packed.paths == shipped.paths).all()


def _children(pid: int) -> list[int]:
    found = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            found.append(int(stat.parent.name))
    return found


def _alive(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def test_a_killed_data_command_leaves_no_worker_and_no_traceback(tmp_path):
    import os
    import signal
    import subprocess
    import sys
    import time

    if not Path("/proc/self/stat").exists():
        pytest.skip("needs /proc (Linux)")
    command = [sys.executable, "-m", "repro", "data", "--size", "20", "--samples", "20000", "--workers", "2"]
    process = subprocess.Popen(
        [*command, "--out", str(tmp_path / "d.npz")],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline, workers = time.time() + 60, []
    while time.time() < deadline and len(workers) < 2:
        time.sleep(0.2)
        workers = _children(process.pid)
    assert len(workers) >= 2, "the pool never started"
    os.kill(process.pid, signal.SIGKILL)
    process.wait()
    deadline = time.time() + 10
    while time.time() < deadline and any(_alive(w) for w in workers):
        time.sleep(0.2)
    assert not any(_alive(w) for w in workers)
    assert "Traceback" not in process.stderr.read()
    assert not (tmp_path / "d.npz").exists()


def test_atomic_path_reports_its_own_write_failures_only(tmp_path):
    import errno

    from repro.files import InputError, atomic_path

    target = tmp_path / "out.txt"
    with pytest.raises(InputError, match="cannot write .*out.txt: No space left"):
        with atomic_path(target) as tmp:
            raise OSError(errno.ENOSPC, "No space left on device", str(tmp))
    # A writer's bug about another file (a missing resource) keeps its own type and traceback.
    with pytest.raises(FileNotFoundError):
        with atomic_path(target):
            open(tmp_path / "missing" / "resource.bin", "rb")  # noqa: SIM115
    assert not target.exists() and list(tmp_path.iterdir()) == []


def test_stages_given_the_wrong_thing_say_what_it_is_in_one_line(tmp_path, capsys):
    import keras

    inputs = keras.Input((None, None, 3))
    keras.Model(inputs, keras.layers.Conv2D(1, 1)(inputs)).save(tmp_path / "fcn_10.keras")
    cases = [
        (
            ["export", "--model", str(tmp_path / "fcn_10.keras"), "--out", str(tmp_path / "x")],
            "is not the paper's FCN",
        ),
        (
            ["export", "--model", str(tmp_path / "missing.keras"), "--out", str(tmp_path / "x")],
            "does not exist",
        ),
        (["ship", "--run", str(tmp_path / "runs" / "fcn_10")], "does not exist: train it first"),
        (
            ["authors", "--paper-data", str(tmp_path / "nowhere"), "--out", str(tmp_path / "a")],
            "come with the project's workspace",
        ),
    ]
    for argv, message in cases:
        assert main(argv) == 2, argv
        err = capsys.readouterr().err
        assert message in err and len(err.strip().splitlines()) == 1, err
    assert not (tmp_path / "x").exists() and not (tmp_path / "a").exists()


def test_data_and_train_refuse_a_place_they_cannot_write_before_any_work(tmp_path, capsys):
    import os

    (tmp_path / "file").write_text("")
    assert main(["train", "--data", str(tmp_path / "d.npz"), "--out", str(tmp_path / "file" / "runs")]) == 2
    assert "is a file, not a folder" in capsys.readouterr().err  # said before the missing dataset
    assert main(["data", "--size", "10", "--samples", "30", "--out", str(tmp_path / "file" / "d.npz")]) == 2
    assert "cannot write below" in capsys.readouterr().err  # before any map is drawn
    locked = tmp_path / "locked"
    locked.mkdir()
    os.chmod(locked, 0o500)
    try:
        if os.access(locked, os.W_OK):
            pytest.skip("this user writes anywhere (root without a read-only mount)")
        assert main(["data", "--size", "10", "--samples", "30", "--out", str(locked / "d.npz")]) == 2
        assert "cannot write below" in capsys.readouterr().err
    finally:
        os.chmod(locked, 0o700)
