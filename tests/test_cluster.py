"""Training across machines (issue 68): two worker processes on localhost ports under
MultiWorkerMirroredStrategy, against the same loop in one process."""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys

import pytest

from repro.files import InputError
from repro.nn.cluster import join_cluster
from tests.conftest import ROOT

TRAIN = """
import json, sys
from repro.config import PaperConfig
from repro.nn.cluster import train_cluster
record = train_cluster(sys.argv[1], sys.argv[2], epochs=3, config=PaperConfig(conv_layers=3, filters=8))
print("RECORD " + json.dumps(record))
"""


def free_ports(count: int) -> list[int]:
    sockets = [socket.socket() for _ in range(count)]
    for s in sockets:
        s.bind(("localhost", 0))
    ports = [s.getsockname()[1] for s in sockets]
    for s in sockets:
        s.close()
    return ports


def started(data, out, tf_config=None):
    env = {k: v for k, v in os.environ.items() if k != "TF_CONFIG"}
    env.update(TF_CPP_MIN_LOG_LEVEL="2", CUDA_VISIBLE_DEVICES="")
    if tf_config:
        env["TF_CONFIG"] = json.dumps(tf_config)
    return subprocess.Popen(
        [sys.executable, "-c", TRAIN, str(data), str(out)],
        cwd=ROOT,
        env=env,
        stdout=subprocess.PIPE,
        text=True,
    )


def record_of(process) -> dict:
    out, _ = process.communicate(timeout=240)
    assert process.returncode == 0, out
    return json.loads(next(line for line in out.splitlines() if line.startswith("RECORD "))[7:])


def test_two_workers_on_localhost_train_as_one_process_does(tmp_path):
    from repro.data import dataset

    data = tmp_path / "single_6.npz"
    dataset.save(dataset.build(6, 160, seed=3, workers=1), data)
    hosts = [f"localhost:{p}" for p in free_ports(2)]
    workers = [
        started(
            data,
            tmp_path / f"worker_{i}",
            {"cluster": {"worker": hosts}, "task": {"type": "worker", "index": i}},
        )
        for i in range(2)
    ]
    alone = record_of(started(data, tmp_path / "alone"))
    chief, other = (record_of(w) for w in workers)
    assert chief["workers"] == 2 and alone["workers"] == 1
    losses = [e["loss"] for e in chief["history"]]
    reference = [e["loss"] for e in alone["history"]]
    assert losses[-1] < losses[0] and reference[-1] < reference[0]  # both learn
    # the same maps a step, the same first weights: within 10% each epoch (batch normalisation
    # keeps each worker's half-batch statistics, and the sums' order differs)
    assert all(abs(a - b) <= 0.10 * b for a, b in zip(losses, reference, strict=True))
    assert (tmp_path / "worker_0" / "cluster.json").is_file() and (
        tmp_path / "worker_0" / "best.keras"
    ).is_file()
    assert not (tmp_path / "worker_1").exists()  # the chief alone writes
    assert len(other["history"]) == len(chief["history"]) == 3


def test_a_cluster_is_named_whole_or_refused_in_one_line(monkeypatch):
    monkeypatch.delenv("TF_CONFIG", raising=False)
    assert join_cluster(None, None) is None
    with pytest.raises(InputError, match="go together"):
        join_cluster("a:1,b:2", None)
    with pytest.raises(InputError, match="two or more workers"):
        join_cluster("a:1", 0)
    with pytest.raises(InputError, match="0..1"):
        join_cluster("a:1,b:2", 2)
    spec = join_cluster("a:1,b:2", 1)
    assert json.loads(os.environ["TF_CONFIG"]) == spec and spec["task"]["index"] == 1
    monkeypatch.setenv("TF_CONFIG", "{not json")
    with pytest.raises(InputError, match="TF_CONFIG"):
        join_cluster(None, None)


def test_repro_train_refuses_a_half_named_cluster_with_exit_2(tmp_path, capsys):
    from repro.__main__ import main

    argv = ["train", "--data", str(tmp_path / "none.npz"), "--out", str(tmp_path / "out")]
    assert main([*argv, "--workers", "localhost:1"]) == 2
    assert "--workers and --worker-index go together" in capsys.readouterr().err
    assert main([*argv, "--workers", "localhost:1", "--worker-index", "0"]) == 2
    assert "two or more workers" in capsys.readouterr().err
