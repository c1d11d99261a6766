"""Shared fixtures: the repository root and the `geardyn` command-line binary to compare with."""

import os
import pathlib
import shutil
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


def _cli() -> pathlib.Path:
    env = os.environ.get("GEARDYN_CLI")
    candidates = [pathlib.Path(env)] if env else []
    candidates += [ROOT / "target" / "release" / "geardyn", ROOT / "target" / "debug" / "geardyn"]
    found = shutil.which("geardyn")
    if found:
        candidates.append(pathlib.Path(found))
    for c in candidates:
        if c.is_file():
            return c
    raise RuntimeError(
        "the geardyn command-line binary is needed to compare with: set GEARDYN_CLI or run "
        "`cargo build` first"
    )


@pytest.fixture(scope="session")
def cli():
    """Runs the geardyn CLI from the repository root; returns the CompletedProcess."""
    exe = _cli()

    def call(*args, check=True):
        return subprocess.run(
            [str(exe), *map(str, args)], cwd=ROOT, capture_output=True, text=True, check=check
        )

    return call


@pytest.fixture(scope="session")
def paper_toml():
    return ROOT / "cases" / "paper.toml"
