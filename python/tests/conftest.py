import os
import subprocess

import pytest

BIN = os.environ.get("AIRLANE_BIN", "airlane")


def run_cli(*args):
    return subprocess.run([BIN, *map(str, args)], check=True, capture_output=True, text=True).stdout


@pytest.fixture(scope="session")
def checkpoint(tmp_path_factory):
    """a small trained policy (3 iterations on case2)"""
    d = tmp_path_factory.mktemp("run")
    run_cli("train", "--preset", "mlp", "--scenario", "case2", "--envs", "16", "--iterations", "3", "--threads", "2",
            "--out", d / "run")
    return str(d / "run" / "ckpt_last.bin")
