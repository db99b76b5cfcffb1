"""Shared fixtures: paths of the repository and of the shared real data."""

from __future__ import annotations

from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SHARED = REPO.parent / "shared"
REAL_CRG = SHARED / "data" / "opencrg" / "belgian_block.crg"
REAL_STEREO = SHARED / "data" / "opencv_stereo"


@pytest.fixture
def real_crg() -> Path:
    if not REAL_CRG.is_file():
        pytest.skip(f"real OpenCRG road not found at {REAL_CRG} (the project's shared/ folder must sit beside the clone)")
    return REAL_CRG
