"""``plan`` on bad input: one line, exit code 2, nothing lost (maps, models, options, outputs)."""

from __future__ import annotations

import os

import numpy as np
import pytest

from repro.__main__ import main
from tests.conftest import ROOT
from tests.plan_cli import ROOT_MAPS, run, run_on_text


@pytest.mark.parametrize(
    "content, args, message",
    [
        (None, ["--start", "0,0", "--goal", "1,1"], "does not exist"),
        ("...\n..\n", ["--start", "0,0", "--goal", "1,1"], "ragged"),
        ("..x\n...\n", ["--start", "0,0", "--goal", "1,1"], "unknown character"),
        ("...\n...\n", ["--start", "5,0", "--goal", "1,1"], "outside"),
        ("#..\n...\n", ["--start", "0,0", "--goal", "1,1"], "on an obstacle"),
        ("...\n..#\n", ["--start", "0,0", "--goal", "1,2"], "on an obstacle"),
        ("...\n...\n", ["--start", "0,0", "--goal", "oops"], "ROW,COL"),
        ("...\n...\n", ["--start", "0,0", "--goal", "1,2", "--repredict", "-1"], "--repredict"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(tmp_path, models, capsys, content, args, message):
    path = tmp_path / "bad.txt"
    if content is not None:
        path.write_text(content)
    code, out, err = run(capsys, "--map", str(path), "--model", str(models / "blind.keras"), *args)
    assert code == 2 and message in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err


@pytest.mark.parametrize(
    "name, message",
    [
        ("junk.keras", "not a complete .keras archive"),
        ("truncated.keras", "not a complete .keras archive"),
        ("four_channels.keras", "does not take"),
        ("missing.keras", "does not exist"),
    ],
)
def test_a_bad_model_is_one_line_and_exit_2(tmp_path, models, capsys, name, message):
    code, _, err = run_on_text(capsys, tmp_path, models / name)
    assert code == 2 and message in err and len(err.strip().splitlines()) == 1


def test_a_fixed_size_tflite_model_plans_a_smaller_map_padded(tmp_path, capsys):
    shipped = ROOT / "export"
    code, out, _ = run_on_text(capsys, tmp_path, shipped / "fcn_10_float32.tflite")  # TEXT is 6 x 10
    assert code == 0 and "path * from (0, 0)" in out  # a larger map: tests/test_edges.py
    code, out, _ = run_on_text(capsys, tmp_path, shipped / "fcn_10_float32_resizable.tflite")
    assert code == 0 and "path * from (0, 0)" in out and "(FCN)" in out


def test_a_directory_or_an_oversized_single_pass_is_refused_in_one_line(tmp_path, models, capsys):
    code, _, err = run(capsys, "--map", str(tmp_path), "--start", "0,0", "--goal", "1,1")
    assert code == 2 and "is a directory" in err
    np.save(tmp_path / "huge.npy", np.zeros((1000, 1000), np.uint8))
    argv = ["--map", str(tmp_path / "huge.npy"), "--start", "0,0", "--goal", "9,9"]
    # LiteRT named: --runtime auto is OpenVINO on a CPU with bfloat16 units, whose memory differs
    model = ["--model", str(ROOT / "export" / "fcn_20_float32_resizable.tflite"), "--runtime", "litert"]
    code, _, err = run(capsys, *argv, *model, "--mode", "single")
    assert code == 2 and "too large for LiteRT" in err and len(err.strip().splitlines()) == 1
    code, out, _ = run(capsys, *argv, *model)  # auto: windows of 20 x 20 need no such memory
    assert code == 0 and "windows mode" in out


def test_the_size_guard_follows_the_backends_memory():
    from repro.core.memory import check_memory
    from repro.files import InputError

    check_memory((500, 500), "keras", available=2**34)  # 1.2 GiB of 16: fine
    with pytest.raises(
        InputError, match=r"needs about 3\.1 GiB for one keras forward pass, more than the 0\.8 GiB"
    ):
        check_memory((800, 800), "keras", available=2**30)  # 800*800*5200 B = 3.10 GiB
    with pytest.raises(InputError, match="keras forward pass"):
        check_memory((2000, 2000), "keras", available=24 * 2**30)  # the case that ran out of memory
    check_memory((900, 1000), "litert", available=2**34)  # just under LiteRT's tensor limit
    with pytest.raises(InputError, match="too large for LiteRT"):
        check_memory((1000, 1000), "litert", available=2**40)


@pytest.mark.parametrize("target", ["plan.png/", "file.txt/plan.png", "/proc/plan.png", "plan.svg", "plan"])
def test_a_png_that_cannot_be_written_is_one_line_and_loses_nothing(tmp_path, models, capsys, target):
    (tmp_path / "file.txt").write_text("keep me")
    (tmp_path / "plan.png").mkdir()
    png = target if target.startswith("/") else str(tmp_path / target)
    code, _, err = run_on_text(capsys, tmp_path, models / "blind.keras", "--png", png)
    assert code == 2 and len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert (tmp_path / "file.txt").read_text() == "keep me" and not list(tmp_path.glob(".*tmp*"))


def test_a_full_disk_on_standard_output_is_one_line_and_exit_2():
    import subprocess
    import sys

    if not os.path.exists("/dev/full"):
        pytest.skip("this system has no /dev/full")
    command = [sys.executable, "-m", "repro", "plan", "--map", str(ROOT_MAPS / "rooms.txt"), "--start", "0,0"]
    command += ["--goal", "5,4", "--model", str(ROOT / "export" / "fcn_10_float32_resizable.tflite")]
    with open("/dev/full", "w") as full:
        done = subprocess.run(command, cwd=ROOT, stdout=full, stderr=subprocess.PIPE, text=True, timeout=120)
    # One line: LiteRT's own "Created TensorFlow Lite XNNPACK delegate" is silenced too.
    assert done.returncode == 2
    assert done.stderr.strip().splitlines() == ["error: cannot write: No space left on device"]


def test_the_real_command_prints_one_stderr_line_for_a_broken_model(tmp_path):
    import subprocess
    import sys

    from tests.conftest import ROOT

    (tmp_path / "junk.keras").write_bytes(b"junk")
    command = [
        sys.executable,
        "-m",
        "repro",
        "plan",
        "--map",
        str(ROOT / "tests" / "maps" / "rooms.txt"),
        "--start",
        "0,0",
        "--goal",
        "5,4",
        "--model",
        str(tmp_path / "junk.keras"),
    ]
    done = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert done.returncode == 2 and done.stdout == ""
    assert len(done.stderr.strip().splitlines()) == 1 and "not a Keras model" in done.stderr


def test_a_special_file_as_output_is_refused_and_stays_what_it_was(tmp_path, models, capsys):
    import stat

    fifo = tmp_path / "plan.png"
    os.mkfifo(fifo)  # a special file made here, never one under /dev
    code, _, err = run_on_text(capsys, tmp_path, models / "blind.keras", "--png", str(fifo))
    assert code == 2 and "not a regular file" in err and stat.S_ISFIFO(os.stat(fifo).st_mode)
    os.mkfifo(tmp_path / "d.npz")

    assert main(["data", "--size", "10", "--samples", "5", "--out", str(tmp_path / "d.npz")]) == 2
    assert stat.S_ISFIFO(os.stat(tmp_path / "d.npz").st_mode)


@pytest.mark.parametrize(
    "args, message",
    [
        (["--start", "-1,0", "--goal", "1,1"], "start (-1, 0) is outside the 2x3 grid"),
        (["--start", "0,0", "--start", "0,1", "--goal", "1,1", "--goal", "1,2"], "not 2 starts and 2 goals"),
        (["--start", "0,0", "--goal", "1,1", "--png", ""], "--png: expected a file name"),
        (["--start", "0,0", "--goal", "1,1", "--window", "0"], "--window must be at least 5"),
    ],
)
def test_odd_values_are_refused_in_one_line_not_taken_silently(tmp_path, capsys, args, message):
    (tmp_path / "m.txt").write_text("...\n...\n")
    code, out, err = run(capsys, "--map", str(tmp_path / "m.txt"), *args)
    assert code == 2 and out == "" and message in err and len(err.strip().splitlines()) == 1


def test_a_closed_pipe_or_closed_streams_end_quietly(tmp_path):
    import subprocess
    import sys

    command = [sys.executable, "-m", "repro", "plan", "--map", str(ROOT_MAPS / "rooms.txt")]
    command += ["--start", "0,0", "--goal", "5,4"]
    reader = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=ROOT)
    reader.stdout.close()  # as `| head -0` leaves
    assert reader.wait(timeout=60) == 141 and reader.stderr.read() == b""
    for closed in ("<&-", ">&-"):
        done = subprocess.run(
            f"{' '.join(command)} --json {closed}", shell=True, capture_output=True, text=True, cwd=ROOT
        )
        assert "Traceback" not in done.stderr and done.returncode in (0, 141), done.stderr


def test_a_small_map_does_not_read_the_free_memory_and_a_large_one_does(monkeypatch):
    from repro.core import memory

    reads = []
    monkeypatch.setattr(memory, "available_memory", lambda: reads.append(1) or 2**40)
    memory.check_memory((20, 20), "litert")  # 1 MB: below OURS.memory_check_floor
    assert reads == []
    memory.check_memory((400, 400), "litert")  # 384 MB
    assert reads == [1]
