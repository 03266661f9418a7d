"""Shared fixtures: the ``cdpr`` command line, whose JSON the package must reproduce.

The binary is ``$CDPR_CLI`` if set, else ``target/release/cdpr`` or ``target/debug/cdpr``
of the repository (the newer of the two); if neither exists it is built with
``cargo build --release --bin cdpr``.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
from pathlib import Path
from typing import Any, List

import pytest

REPO = Path(__file__).resolve().parents[2]


def _find_cli() -> str:
    env = os.environ.get("CDPR_CLI")
    if env:
        return env
    candidates = [REPO / "target" / p / "cdpr" for p in ("release", "debug")]
    existing = [c for c in candidates if c.is_file()]
    if not existing:
        cargo = shutil.which("cargo")
        if cargo is None:
            pytest.exit("the cdpr CLI is needed: set CDPR_CLI or install cargo", returncode=2)
        subprocess.run(
            [cargo, "build", "--release", "--bin", "cdpr"], cwd=REPO, check=True
        )
        existing = [candidates[0]]
    return str(max(existing, key=lambda p: p.stat().st_mtime))


class Cli:
    """Runs ``cdpr`` and parses its JSON."""

    def __init__(self, path: str) -> None:
        self.path = path

    def run(self, *args: str) -> subprocess.CompletedProcess:
        return subprocess.run([self.path, *args], capture_output=True, text=True, cwd=REPO)

    def json(self, *args: str) -> Any:
        done = self.run(*args)
        assert done.returncode == 0, f"cdpr {' '.join(args)}: {done.stderr}"
        return json.loads(done.stdout)


@pytest.fixture(scope="session")
def cli() -> Cli:
    return Cli(_find_cli())


def csv_list(values) -> str:
    """Numbers as the CLI takes them: comma-separated, each in its exact shortest form."""
    return ",".join(repr(float(v)) for v in values)
