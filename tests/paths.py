"""Where the tests find the checkout and the optional shared meshes (a fresh clone has none)."""

from __future__ import annotations

from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SHARED_MESHES = REPO.parent / "shared" / "meshes"
