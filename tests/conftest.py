from __future__ import annotations

import os
import tempfile
import warnings
from pathlib import Path

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")
# The checked rule files' cache (vgp.rules.cache) of a test run is its own, not the user's.
os.environ.setdefault("VGP_CACHE_DIR", tempfile.mkdtemp(prefix="vgp-test-cache-"))
warnings.filterwarnings("ignore", module="unified_planning")

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture
def root() -> Path:
    return ROOT


def write(path: Path, text: str) -> Path:
    path.write_text(text, encoding="utf-8")
    return path
