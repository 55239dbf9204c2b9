"""Node.js packages that some tests use as independent second implementations (the TypeScript
MCAP reader, Foxglove's published schemas), installed on first use from committed lock files."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

NPM_TIMEOUT_S = 180
"""Longest an ``npm ci`` may take (s)."""


def node_with(folder: Path, package: str) -> str:
    """The ``node`` executable, with ``package`` (e.g. ``@mcap/core``) installed into
    ``folder/node_modules`` by ``npm ci`` from ``folder``'s lock file if it is not yet there.
    Skips the calling test, saying why, when Node.js or npm is missing or the install fails."""
    node = shutil.which("node")
    if node is None:
        pytest.skip(f"Node.js is not installed: the {package} cross-check cannot run")
    if not (folder / "node_modules" / package).is_dir():
        npm = shutil.which("npm")
        if npm is None:
            pytest.skip(f"npm is not installed: cannot install {package} for the cross-check")
        done = subprocess.run(
            [npm, "ci", "--no-audit", "--no-fund"],
            cwd=folder,
            capture_output=True,
            text=True,
            timeout=NPM_TIMEOUT_S,
        )
        if done.returncode != 0:
            pytest.skip(f"cannot install {package}: {done.stderr.strip()[-300:]}")
    return node
