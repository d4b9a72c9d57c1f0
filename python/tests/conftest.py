"""Shared fixtures of the fwt Python suite: the repository, the CLI binary and a .out reader."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]
FREE_DECAY = REPO / "cases" / "nrel5mw_itibarge" / "free_decay_pitch4.toml"


@pytest.fixture(scope="session")
def fwt_sim() -> Path:
    """The release `fwt-sim` binary (`cargo test --release --workspace` builds it; `$FWT_SIM`
    overrides). A missing binary fails the test: the comparison with the CLI must run."""
    path = Path(os.environ.get("FWT_SIM", REPO / "target" / "release" / "fwt-sim"))
    if not path.is_file():
        pytest.fail(f"{path} not found: build it with `cargo build --release -p fwt-sim`")
    return path


def cli(binary: Path, *args: str) -> subprocess.CompletedProcess:
    """Runs `fwt-sim ARGS...` from the repository root, capturing its output."""
    return subprocess.run(
        [str(binary), *args], cwd=REPO, capture_output=True, text=True, check=False
    )


def read_out(path: Path) -> tuple[list[str], list[str], np.ndarray, list[str]]:
    """An OpenFAST text output: channel names, units, data (rows x channels) and the data lines."""
    lines = path.read_text().splitlines()
    k = next(i for i, line in enumerate(lines) if line.split("\t")[0].strip() == "Time")
    names = [s.strip() for s in lines[k].split("\t")]
    units = [s.strip().strip("()") for s in lines[k + 1].split("\t")]
    rows = [line for line in lines[k + 2 :] if line.strip()]
    data = np.array([[float(v) for v in line.split()] for line in rows])
    return names, units, data, rows
