"""The scene document the scene fuzzers start from, as TOML text, written beside a small mesh.

Shared by tests/hard_cases/test_fuzz_scenes.py (value mutations) and
tests/reliability/test_scene.py (structural mutations).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

BASE = {
    "camera": {"eye": [0.4, 0.5, 3.0], "target": [0.0, 0.0, 0.0], "up": [0.0, 1.0, 0.0],
               "fov_y": 45.0},
    "render": {"size": [32, 24], "background": [0.0, 0.0, 0.1], "mode": "phong",
               "two_sided": False, "specular": "stable"},
    "ambient": {"intensity": [0.2, 0.2, 0.2]},
    "light": [{"kind": "point", "position": [2.0, 3.0, 4.0], "diffuse": [1.0, 1.0, 1.0],
               "specular": [1.0, 1.0, 1.0]},
              {"kind": "directional", "direction": [-1.0, 0.5, 0.3]}],
    "object": [{"mesh": "builtin:icosphere?subdivisions=2", "translate": [0.0, 0.0, 0.0],
                "rotate": [0.0, 20.0, 0.0], "scale": 1.0, "normals": "angle",
                "crease_angle": 30.0, "parts": "all", "two_sided": "auto",
                "winding": "outward",
                "material": {"ka": [0.1, 0.1, 0.1], "kd": [0.6, 0.5, 0.4],
                             "ks": [0.5, 0.5, 0.5], "shininess": 32.0, "lighting": "full"}}],
}

TINY_OBJ = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"


def toml_value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)  # a TOML basic string (\uXXXX escapes are TOML too)
    if isinstance(value, list):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    return "{" + ", ".join(f"{json.dumps(k)} = {toml_value(v)}" for k, v in value.items()) + "}"


def toml_text(doc) -> str:
    """The document as TOML, one `"key" = inline value` line per top-level key."""
    if not isinstance(doc, dict):
        return toml_value(doc)
    return "".join(f"{json.dumps(k)} = {toml_value(v)}\n" for k, v in doc.items())


def write_scene(folder: Path, data: bytes) -> Path:
    (folder / "tiny.obj").write_text(TINY_OBJ)
    scene = folder / "scene.toml"
    scene.write_bytes(data)
    return scene
