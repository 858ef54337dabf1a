"""The railcosim binary the Python tests run (RAILCOSIM_BIN, else the release build)."""

import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


def binary() -> str:
    b = os.environ.get("RAILCOSIM_BIN", str(REPO / "target" / "release" / "railcosim"))
    if not Path(b).exists():
        pytest.fail(f"railcosim binary not found at {b}: build it or set RAILCOSIM_BIN")
    return b
