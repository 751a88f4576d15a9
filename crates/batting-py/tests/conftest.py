"""Shared fixtures: the reference scenarios, the DeepMind serves, the CLI binary."""

from __future__ import annotations

import json
import math
import os
import subprocess
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[2]
SHARED = Path(os.environ.get("BATTING_SHARED_DIR", REPO.parent / "shared"))
REFERENCE = SHARED / "reference"
SERVES = SHARED / "data" / "deepmind" / "serves.json"
SEC_6_1 = REFERENCE / "paper-6-1.json"
MOVING_PADDLE = REFERENCE / "moving-paddle-example.json"


def cli_path() -> Path:
    p = os.environ.get("BATTING_CLI")
    if p:
        return Path(p)
    return REPO / "target" / "debug" / "batting"


def run_cli(*args: str, stdin: str | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [str(cli_path()), *args],
        input=stdin,
        capture_output=True,
        text=True,
        check=False,
    )


def cli_json(*args: str, stdin: str | None = None):
    r = run_cli(*args, stdin=stdin)
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)


def bit_equal(a, b, path="") -> None:
    """Asserts that two JSON-like values are equal to the bit: same types (int vs float),
    same keys, floats equal in their IEEE bits (so -0.0 differs from 0.0)."""
    assert type(a) is type(b) or (
        isinstance(a, float) and isinstance(b, float)
    ), f"{path}: {type(a).__name__} vs {type(b).__name__}"
    if isinstance(a, dict):
        assert a.keys() == b.keys(), f"{path}: keys {sorted(a)} vs {sorted(b)}"
        for k in a:
            bit_equal(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, list):
        assert len(a) == len(b), f"{path}: {len(a)} vs {len(b)} items"
        for i, (x, y) in enumerate(zip(a, b)):
            bit_equal(x, y, f"{path}[{i}]")
    elif isinstance(a, float):
        assert math.copysign(1.0, a) == math.copysign(1.0, b) and (
            a == b or (a != a and b != b)
        ), f"{path}: {a!r} vs {b!r}"
    else:
        assert a == b, f"{path}: {a!r} vs {b!r}"


@pytest.fixture(scope="session")
def sec61_dict():
    return json.loads(SEC_6_1.read_text())


@pytest.fixture(scope="session")
def moving_dict():
    return json.loads(MOVING_PADDLE.read_text())


@pytest.fixture(scope="session")
def serves():
    return json.loads(SERVES.read_text())
