"""Mesh files to raw arrays: every format trimesh reads, and shadelab's own readers.

Each format gets the checks it needs before its parser runs (declared sizes, Draco, OBJ
polygons), trimesh's logging is captured (useful messages become warnings, none reach the
terminal), and anything a parser raises on bad bytes becomes one ShadelabError naming the file.
"""

from __future__ import annotations

import importlib.util
import io
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import trimesh

from app.errors import ShadelabError
from app.meshes.bezier_patches import PatchError, read_patches
from app.meshes.ctm import CtmError
from app.meshes.formats import DRACO, refuse_draco, refuse_unreadable
from app.meshes.gltf import DracoNeeded, GltfError, GltfUnsupported, read_gltf
from app.meshes.limits import SizeError, check_ply, stl_is_binary
from app.meshes.obj_text import ObjTextError, fixed_obj_text
from app.meshes.off_reader import OffError, read_off
from app.meshes.parser_errors import described
from app.meshes.parts import RawMesh, single_part
from app.meshes.polygons import PolygonError, triangulate_faces
from app.meshes.scenes import read_scene, scene_mesh
from app.meshes.trimesh_log import captured_log, useful


def read_mesh_file(spec: str) -> RawMesh:
    """Read any mesh file shadelab supports; every failure is a ShadelabError naming it."""
    path = Path(spec)
    data = _file_bytes(path, spec)
    kind = path.suffix.lower().lstrip(".")
    reader = _READERS.get(kind)
    if reader is None:
        refuse_unreadable(kind, spec, _READERS)
        reader = read_scene
    with captured_log() as messages:
        try:
            raw = reader(data, path, kind)
        except ShadelabError:
            raise
        except GltfUnsupported as exc:
            raise ShadelabError(str(exc), spec) from None
        except MemoryError:
            raise ShadelabError("is too large to load (out of memory)", spec) from None
        except (SizeError, OffError, ObjTextError, PolygonError, PatchError, GltfError,
                CtmError) as exc:
            raise ShadelabError(f"not a readable {kind.upper()} file: {exc}", spec) from None
        except FileNotFoundError as exc:  # a glTF/OBJ names a buffer or file beside it
            raise ShadelabError(f"refers to a file that is not there: {exc.filename or exc}",
                                spec) from None
        except Exception as exc:  # noqa: BLE001 - a third-party parser fed untrusted bytes
            raise ShadelabError(f"not a readable {kind.upper()} file: {described(exc, kind)}",
                                spec) from None
    if any(DRACO in message for message in messages):
        refuse_draco(spec)
    raw.warnings += useful(messages)
    return raw


def _file_bytes(path: Path, spec: str) -> bytes:
    if not path.exists():
        raise ShadelabError("no such file", spec)
    if path.is_dir():
        raise ShadelabError("is a directory, not a mesh file", spec)
    try:
        data = path.read_bytes()
    except PermissionError:
        raise ShadelabError("cannot be read (permission denied)", spec) from None
    except OSError as exc:
        raise ShadelabError(f"cannot be read ({exc.strerror or exc})", spec) from None
    if not data.strip():
        raise ShadelabError("is empty", spec)
    return data


# --- formats ---------------------------------------------------------------------------------

def _read_obj(data: bytes, path: Path, kind: str) -> RawMesh:
    text = fixed_obj_text(data)
    scene = trimesh.load_scene(io.StringIO(text), file_type="obj", process=False,
                               skip_materials=True)
    return scene_mesh(scene, str(path))


def _read_stl(data: bytes, path: Path, kind: str) -> RawMesh:
    stl_is_binary(data)  # refuses a binary STL whose facet count does not fit the file
    scene = trimesh.load_scene(io.BytesIO(data), file_type="stl", process=False)
    return scene_mesh(scene, str(path))


def _read_off(data: bytes, path: Path, kind: str) -> RawMesh:
    positions, faces, normals = read_off(data)
    if len(faces) == 0:
        raise ShadelabError(f"has no faces (a point cloud of {len(positions)} points)", str(path))
    return single_part(positions, faces, normals)


def _read_ply(data: bytes, path: Path, kind: str) -> RawMesh:
    check_ply(data)
    with _recorded_ply_polygons() as recorded:
        loaded = trimesh.exchange.ply.load_ply(io.BytesIO(data), fix_texture=False,
                                               skip_materials=True)
    positions = np.asarray(loaded.get("vertices", np.zeros((0, 3))), dtype=np.float64)
    faces = loaded.get("faces")
    if faces is None or len(faces) == 0:
        raise ShadelabError(f"has no faces (a point cloud of {len(positions)} points)", str(path))
    if recorded:  # mixed polygon sizes, which trimesh fanned: triangulate them properly
        faces = triangulate_faces(positions, recorded[-1])
    elif np.ndim(faces) == 2 and np.shape(faces)[1] != 3:
        faces = triangulate_faces(positions, np.asarray(faces))
    return single_part(positions, np.asarray(faces), loaded.get("vertex_normals"))


def _read_patches(data: bytes, path: Path, kind: str) -> RawMesh:
    positions, faces = read_patches(data)
    return single_part(positions, faces)


def _read_gltf(data: bytes, path: Path, kind: str) -> RawMesh:
    try:
        return read_gltf(data, path)
    except DracoNeeded:  # decoded by trimesh, with DracoPy
        if importlib.util.find_spec("DracoPy") is None:
            refuse_draco(str(path))
        return read_scene(data, path, kind)


_READERS = {"obj": _read_obj, "stl": _read_stl, "off": _read_off, "ply": _read_ply,
            "glb": _read_gltf, "gltf": _read_gltf, "patches": _read_patches}


# --- helpers ---------------------------------------------------------------------------------

@contextmanager
def _recorded_ply_polygons():
    """Record the polygons trimesh's PLY reader fans (mixed sizes), to triangulate them again.

    trimesh.exchange.ply triangulates them with geometry.triangulate_quads (a fan); the
    recorder passes them through unchanged and keeps a copy.
    """
    module = trimesh.exchange.ply
    original = module.triangulate_quads
    recorded = []

    def recording(polygons, *args, **kwargs):
        recorded.append(polygons)
        return original(polygons, *args, **kwargs)

    module.triangulate_quads = recording
    try:
        yield recorded
    finally:
        module.triangulate_quads = original
