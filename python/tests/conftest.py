"""Shared fixtures: the mwfoam command-line binary, to compare the package with."""

import os
import shutil
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def cli():
    """A function running the `mwfoam` binary: $MWFOAM_CLI if set (scripts/test sets it to the
    binary `cargo test` built), else the release build of this checkout."""
    exe = os.environ.get("MWFOAM_CLI")
    if not exe:
        if shutil.which("cargo") is None:
            pytest.skip("no mwfoam binary: set MWFOAM_CLI or install cargo")
        subprocess.run(
            ["cargo", "build", "--release", "--quiet", "--bin", "mwfoam"],
            cwd=REPO,
            check=True,
        )
        exe = str(REPO / "target" / "release" / "mwfoam")

    def run(*args, cwd):
        return subprocess.run(
            [exe, *map(str, args)],
            cwd=cwd,
            check=True,
            stdin=subprocess.DEVNULL,
            capture_output=True,
            text=True,
        )

    run.exe = exe
    return run
