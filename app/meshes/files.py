"""Mesh files to raw arrays: shadelab's own readers (OBJ with MTL, OFF, PLY, STL in
app/meshes/readers/, glTF in app/meshes/gltf/) and every other format trimesh reads, through
trimesh, which is imported only for those (docs/mesh-readers.md).

Each format gets the checks it needs before its parser runs (declared sizes, Draco), trimesh's
logging is captured (useful messages become warnings, none reach the terminal), and anything a
parser raises on bad bytes becomes one ShadelabError naming the file.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

from app.errors import ShadelabError
from app.inputs import MB, StillViewed, input_view, read_input
from app.meshes.formats import DRACO, refuse_draco, refuse_unreadable
from app.meshes.parts import RawMesh
from app.meshes.trimesh_log import captured_log, useful


def read_mesh_file(spec: str) -> RawMesh:
    """Read any mesh file shadelab supports; every failure is a ShadelabError naming it."""
    path = Path(spec)
    kind = path.suffix.lower().lstrip(".")
    if kind in _MAPPED:
        try:
            with input_view(spec, "mesh file") as data:
                return _read(data, path, kind, spec)
        except StillViewed:  # (not expected: the readers copy) read again, from a copy
            pass
    return _read(read_input(spec, "mesh file"), path, kind, spec)


def _read(data, path: Path, kind: str, spec: str) -> RawMesh:
    """The file's bytes (or a mapping of them, for _MAPPED formats) read as a mesh."""
    if not data or _blank(data):
        raise ShadelabError("is empty", spec)
    reader = _READERS.get(kind)
    if reader is None:
        refuse_unreadable(kind, spec, _READERS)
        reader = _read_scene
    with captured_log() as messages:
        try:
            raw = reader(data, path, kind)
        except ShadelabError:
            raise
        except MemoryError:
            raise ShadelabError("is too large to load (out of memory)", spec) from None
        except Exception as exc:  # noqa: BLE001 - a third-party parser fed untrusted bytes
            raise _reader_error(exc, kind, spec) from None
    if any(DRACO in message for message in messages):
        refuse_draco(spec)
    raw.warnings += useful(messages)
    return raw


def _reader_error(exc: Exception, kind: str, spec: str) -> ShadelabError:
    """What a reader raised, said in one line naming the file. The readers' error types are
    imported here, on the failure path: reading one format loads no other format's reader."""
    from app.meshes.bezier_patches import PatchError
    from app.meshes.ctm import CtmError
    from app.meshes.gltf import GltfError, GltfUnsupported
    from app.meshes.parser_errors import described
    from app.meshes.polygons import PolygonError
    from app.meshes.readers.errors import FormatError

    if isinstance(exc, GltfUnsupported):
        return ShadelabError(str(exc), spec)
    if isinstance(exc, (FormatError, PolygonError, PatchError, GltfError, CtmError)):
        return ShadelabError(f"not a readable {kind.upper()} file: {exc}", spec)
    if isinstance(exc, FileNotFoundError):  # a glTF/OBJ names a buffer or file beside it
        return ShadelabError(f"refers to a file that is not there: {exc.filename or exc}", spec)
    return ShadelabError(f"not a readable {kind.upper()} file: {described(exc, kind)}", spec)


def _blank(data) -> bool:
    """Only white space (isspace: no stripped copy of a large file; a mapping in slices)."""
    if isinstance(data, bytes):
        return data.isspace()
    return all(data[at:at + MB].isspace() for at in range(0, len(data), MB))


# --- formats: each reader is imported only when a file of its format is read ---------------

def _read_obj(data: bytes, path: Path, kind: str) -> RawMesh:
    from app.meshes.readers.obj import read_obj

    return read_obj(data, path, str(path))


def _read_stl(data: bytes, path: Path, kind: str) -> RawMesh:
    from app.meshes.readers.stl import read_stl

    return read_stl(data, str(path))


def _read_off(data: bytes, path: Path, kind: str) -> RawMesh:
    from app.meshes.readers.off import read_off

    return read_off(data, str(path))


def _read_ply(data: bytes, path: Path, kind: str) -> RawMesh:
    from app.meshes.readers.ply import read_ply

    return read_ply(data, str(path))


def _read_patches(data: bytes, path: Path, kind: str) -> RawMesh:
    from app.meshes.bezier_patches import read_patches
    from app.meshes.parts import single_part

    positions, faces = read_patches(data)
    return single_part(positions, faces)


def _read_gltf(data: bytes, path: Path, kind: str) -> RawMesh:
    from app.meshes.gltf import DracoNeeded, read_gltf

    try:
        return read_gltf(data, path)
    except DracoNeeded:  # decoded by trimesh, with DracoPy
        if importlib.util.find_spec("DracoPy") is None:
            refuse_draco(str(path))
        return _read_scene(data, path, kind)


def _read_scene(data: bytes, path: Path, kind: str) -> RawMesh:
    """The formats shadelab does not read itself: trimesh (with scipy, ~0.5 s to import) is
    imported only here."""
    from app.meshes.scenes import read_scene

    return read_scene(data, path, kind)


# the readers that copy what they keep out of the file's bytes, so may be given a mapping of
# a big file (app/inputs.py input_view): binary bodies are read there in place
_MAPPED = {"ply", "stl"}
_READERS = {"obj": _read_obj, "stl": _read_stl, "off": _read_off, "ply": _read_ply,
            "glb": _read_gltf, "gltf": _read_gltf, "patches": _read_patches}
