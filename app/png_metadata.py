"""The text chunks of every PNG shadelab writes (render, demo, viewer screenshots): enough
to reproduce the image."""

from __future__ import annotations

import json
from dataclasses import asdict

from app.prepared import PreparedScene
from app.uniforms import FrameUniforms
from app.version import __version__


def _object(obj) -> dict:
    """One object's mesh, the parts of it drawn, its material as drawn and its sides."""
    parts = obj.spec.parts
    return {"mesh": obj.spec.mesh, "parts": list(parts) if isinstance(parts, tuple) else parts,
            **asdict(obj.spec.material), "vertex_colors": obj.vertex_colors,
            "two_sided": obj.two_sided, "winding_reversed": obj.mesh.winding_reversed}


def metadata(prepared: PreparedScene, uniforms: FrameUniforms, mode: str, engine: str,
             renderer: str) -> dict[str, str]:
    """PNG text chunks: version, mode, scene, size, camera (with the planes used), materials,
    lights, ambient, options, engine and GL renderer."""
    scene = prepared.scene
    camera = {**asdict(uniforms.camera), "near": uniforms.near, "far": uniforms.far}
    return {
        "Software": f"shadelab {__version__}",
        "mode": mode,
        "scene": scene.source or "(in memory)",
        "size": "{}x{}".format(*uniforms.size),
        "camera": json.dumps(camera),
        "material": json.dumps([_object(obj) for obj in prepared.objects]),
        "lights": json.dumps([asdict(light) for light in scene.lights]),
        "ambient": json.dumps(list(scene.ambient)),
        "options": json.dumps({"two_sided": scene.render.two_sided,
                               "specular": scene.render.specular,
                               "specular_model": scene.render.specular_model}),
        "engine": engine,
        "renderer": renderer,
    }
