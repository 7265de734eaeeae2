"""Mesh files to raw arrays: every format trimesh reads, multi-part files merged.

Each format gets the checks it needs before its parser runs (declared sizes, Draco, OBJ
polygons), trimesh's logging is captured (useful messages become warnings, none reach the
terminal), and anything a parser raises on bad bytes becomes one ShadelabError naming the file.
"""

from __future__ import annotations

import importlib.util
import io
import json
import logging
import struct
import warnings
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import trimesh

from app.errors import ShadelabError
from app.inputs import read_input
from app.limits import MAX_MESH_FACES
from app.meshes.bezier_patches import PatchError, read_patches
from app.meshes.limits import SizeError, check_ply, stl_is_binary
from app.meshes.obj_text import ObjTextError, fixed_obj_text
from app.meshes.off_reader import OffError, read_off
from app.meshes.parts import RawMesh, RawPart, single_part
from app.meshes.polygons import PolygonError, triangulate_faces

ARCHIVES = {"zip", "bz2", "gz", "tgz", "tar", "xz", "7z"}
DRACO = "KHR_draco_mesh_compression"
# trimesh messages about appearance only: shadelab ignores materials and textures
_IRRELEVANT = ("image", "texture", "material", "mtl", "visual", "color", "uv")


def read_mesh_file(spec: str) -> RawMesh:
    """Read any mesh file shadelab supports; every failure is a ShadelabError naming it."""
    path = Path(spec)
    data = _file_bytes(path, spec)
    kind = path.suffix.lower().lstrip(".")
    reader = _READERS.get(kind)
    if reader is None:
        _refuse_format(kind, spec)
        reader = _read_scene
    with _captured_log() as messages:
        try:
            raw = reader(data, path, kind)
        except ShadelabError:
            raise
        except MemoryError:
            raise ShadelabError("is too large to load (out of memory)", spec) from None
        except (SizeError, OffError, ObjTextError, PolygonError, PatchError) as exc:
            raise ShadelabError(f"not a readable {kind.upper()} file: {exc}", spec) from None
        except FileNotFoundError as exc:  # a glTF/OBJ names a buffer or file beside it
            raise ShadelabError(f"refers to a file that is not there: {exc.filename or exc}",
                                spec) from None
        except Exception as exc:  # noqa: BLE001 - a third-party parser fed untrusted bytes
            raise ShadelabError(f"not a readable {kind.upper()} file "
                                f"({type(exc).__name__}: {_first_line(exc)})", spec) from None
    if any(DRACO in message for message in messages):
        _refuse_draco(spec)
    raw.warnings += _useful(messages)
    return raw


def _file_bytes(path: Path, spec: str) -> bytes:
    # a regular file within the input limit, read bounded (app/inputs.py)
    data = read_input(spec, "mesh file")
    if not data or data.isspace():  # (isspace: no stripped copy of a large file)
        raise ShadelabError("is empty", spec)
    return data


def _refuse_format(kind: str, spec: str) -> None:
    """Refuse what no reader handles; let through the other formats trimesh has loaders for."""
    from trimesh.exchange.load import mesh_loaders, path_formats

    faceless = {"xyz"} | set(path_formats())  # point clouds and 2D drawings
    readable = sorted((set(mesh_loaders) & set(trimesh.available_formats()) | set(_READERS))
                      - faceless - {"stl_ascii"})
    if kind in ARCHIVES:
        raise ShadelabError(f"'.{kind}' is an archive: unpack it and open the mesh inside", spec)
    if kind in faceless:
        raise ShadelabError(f"'.{kind}' files hold points or 2D lines, not faces to shade", spec)
    if kind not in readable:
        name = f"'.{kind}'" if kind else "a file without an extension"
        raise ShadelabError(f"{name} is not a mesh format shadelab reads "
                            f"(it reads: {', '.join(readable)})", spec)


# --- formats ---------------------------------------------------------------------------------

def _read_obj(data: bytes, path: Path, kind: str) -> RawMesh:
    text = fixed_obj_text(data)
    scene = trimesh.load_scene(io.StringIO(text), file_type="obj", process=False,
                               skip_materials=True)
    return _scene_mesh(scene, str(path))


def _read_stl(data: bytes, path: Path, kind: str) -> RawMesh:
    stl_is_binary(data)  # refuses a binary STL whose facet count does not fit the file
    scene = trimesh.load_scene(io.BytesIO(data), file_type="stl", process=False)
    return _scene_mesh(scene, str(path))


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
    if kind == "gltf":  # trimesh answers broken JSON with a confusing missing "model.gltf"
        try:
            json.loads(data)
        except ValueError as exc:
            raise ShadelabError(f"not a readable GLTF file (invalid JSON: {exc})",
                                str(path)) from None
    if DRACO in _gltf_extensions(data, kind) and importlib.util.find_spec("DracoPy") is None:
        _refuse_draco(str(path))
    return _read_scene(data, path, kind)


def _read_scene(data: bytes, path: Path, kind: str) -> RawMesh:
    # from the path, so a .gltf finds its .bin buffers beside it
    scene = trimesh.load_scene(str(path), file_type=kind, process=False, skip_materials=True)
    return _scene_mesh(scene, str(path))


_READERS = {"obj": _read_obj, "stl": _read_stl, "off": _read_off, "ply": _read_ply,
            "glb": _read_gltf, "gltf": _read_gltf, "patches": _read_patches}


# --- helpers ---------------------------------------------------------------------------------

def _scene_mesh(scene: trimesh.Scene, spec: str) -> RawMesh:
    """Every mesh instance in the scene graph, with its node transform applied, as one mesh."""
    instances = []
    others = {}
    for node in scene.graph.nodes_geometry:
        transform, geometry_name = scene.graph[node]
        geometry = scene.geometry.get(geometry_name)
        if isinstance(geometry, trimesh.Trimesh) and len(geometry.faces):
            instances.append((node, np.asarray(transform, dtype=np.float64), geometry))
        elif geometry is not None:
            others[type(geometry).__name__] = others.get(type(geometry).__name__, 0) + 1
    if not instances:
        found = ", ".join(f"{n} {kind}" for kind, n in others.items()) or "no geometry"
        raise ShadelabError(f"has no faces to draw (found {found}: points or lines only?)", spec)
    total = sum(len(geometry.faces) for _, _, geometry in instances)
    if total > MAX_MESH_FACES:  # after instancing: a small glTF can repeat a mesh many times
        raise ShadelabError(f"has {total} triangles after instancing; the limit is "
                            f"{MAX_MESH_FACES}", spec)
    raw = RawMesh([_instance_part(transform, geometry, node)
                   for node, transform, geometry in instances])
    if others:
        raw.warnings.append("skipped parts without faces: "
                            + ", ".join(f"{n} {kind}" for kind, n in others.items()))
    with_normals = sum("vertex_normals" in geometry._cache for _, _, geometry in instances)
    if 0 < with_normals < len(instances):
        raw.warnings.append(f"{len(instances) - with_normals} of {len(instances)} parts have no "
                            "normals in the file")
    return raw


def _instance_part(transform: np.ndarray, geometry: trimesh.Trimesh, node: str) -> RawPart:
    """One mesh instance with its node transform applied (world coordinates of the file)."""
    vertices = np.asarray(geometry.vertices, dtype=np.float64)
    linear = transform[:3, :3]
    faces = np.asarray(geometry.faces, dtype=np.int64)
    if np.linalg.det(linear) < 0:  # a mirroring transform: keep faces outward
        faces = faces[:, [0, 2, 1]]
    normals = (_transformed_normals(geometry, linear)
               if "vertex_normals" in geometry._cache else None)
    return RawPart(str(node), vertices @ linear.T + transform[:3, 3], faces, normals)


def _transformed_normals(geometry: trimesh.Trimesh, linear: np.ndarray) -> np.ndarray:
    """The part's file normals through the inverse transpose; NaN (recomputed) if it has none."""
    if "vertex_normals" not in geometry._cache:  # only normals the file gave, never computed
        return np.full((len(geometry.vertices), 3), np.nan)
    file_normals = np.asarray(geometry._cache["vertex_normals"], dtype=np.float64)
    if abs(np.linalg.det(linear)) < 1e-300:
        return np.full(file_normals.shape, np.nan)  # a singular transform has no normal map
    return file_normals @ np.linalg.inv(linear)  # (n @ inv(M)) = (inv(M).T @ n.T).T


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


def _gltf_extensions(data: bytes, kind: str) -> set[str]:
    """extensionsUsed and extensionsRequired from a .gltf's or .glb's JSON (empty if unreadable)."""
    try:
        if kind == "glb":
            magic, _, _, chunk_length, chunk_type = struct.unpack_from("<4sIII4s", data)
            if magic != b"glTF" or chunk_type != b"JSON":
                return set()
            document = json.loads(data[20:20 + chunk_length])
        else:
            document = json.loads(data)
        return set(document.get("extensionsUsed", [])) | set(
            document.get("extensionsRequired", []))
    except (struct.error, ValueError, AttributeError, TypeError):
        return set()  # the loader reports a broken file


def _refuse_draco(spec: str) -> None:
    raise ShadelabError(f"uses {DRACO} (Draco-compressed geometry), which trimesh decodes only "
                        "with the `DracoPy` package: install it (pip install DracoPy)", spec)


class _ListHandler(logging.Handler):
    def __init__(self):
        super().__init__(level=logging.WARNING)
        self.messages: list[str] = []

    def emit(self, record: logging.LogRecord) -> None:
        try:
            self.messages.append(record.getMessage())
        except Exception:  # noqa: BLE001 - a malformed log call must not break loading
            self.messages.append(str(record.msg))


@contextmanager
def _captured_log():
    """trimesh's log records and Python warnings, kept off the terminal and collected."""
    logger = logging.getLogger("trimesh")
    handler = _ListHandler()
    saved = logger.propagate, logger.level
    logger.addHandler(handler)
    logger.propagate = False
    logger.setLevel(logging.WARNING)
    try:
        with warnings.catch_warnings(record=True) as caught, np.errstate(all="ignore"):
            warnings.simplefilter("always")
            yield handler.messages
            handler.messages.extend(str(w.message) for w in caught)
    finally:
        logger.removeHandler(handler)
        logger.propagate = saved[0]
        logger.setLevel(saved[1])


def _useful(messages: list[str]) -> list[str]:
    """First lines, appearance-only ones dropped, repeats counted."""
    counts: dict[str, int] = {}
    for message in messages:
        line = _first_line(message)
        if line and not any(word in line.lower() for word in _IRRELEVANT):
            counts[line] = counts.get(line, 0) + 1
    return [f"{line} (x{n})" if n > 1 else line for line, n in counts.items()]


def _first_line(value) -> str:
    text = str(value).strip()
    return text.splitlines()[0][:300] if text else ""
