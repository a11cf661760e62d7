"""Shared fixtures: the repository root and the `tankdyn` command built from it (the tests
compare the Python package with the command line's own answers)."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def root() -> Path:
    return ROOT


@pytest.fixture(scope="session")
def cli() -> Path:
    """The `tankdyn` binary: $TANKDYN_CLI, or target/release/tankdyn of this clone. Missing,
    the test fails (it does not skip): build it with `cargo build --release`."""
    path = Path(os.environ.get("TANKDYN_CLI", ROOT / "target" / "release" / "tankdyn"))
    if not path.is_file():
        pytest.fail(f"{path} not found: run `cargo build --release` first (or set TANKDYN_CLI)")
    return path


@pytest.fixture(scope="session")
def run_cli(cli: Path):
    def run(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
        r = subprocess.run([str(cli), *args], capture_output=True, text=True, cwd=cwd)
        if r.returncode != 0:
            raise AssertionError(f"tankdyn {' '.join(args)} exited {r.returncode}: {r.stderr}")
        return r

    return run
