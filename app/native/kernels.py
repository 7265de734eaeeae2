"""NumPy-facing calls of the compiled passes (prep.c), each standing in for the NumPy code
named in its docstring, with the same results (tests/meshes/test_native.py pins them).

passes(size) is the library where it is loaded and the pass is big enough to gain from it
(size: the faces, or the vertices of a per-vertex pass; below MIN_FACES the NumPy code takes
milliseconds, and a first use would build the library for nothing), else None: callers then
run their NumPy code.
"""

from __future__ import annotations

import ctypes
import os

import numpy as np

from app.machine import usable_cores
from app.native.library import DISABLE, compiler, library

MIN_FACES = 1 << 15

_VOID, _I64, _F64, _I32, _F32, _INT = (ctypes.c_void_p, ctypes.c_int64, ctypes.c_double,
                                        ctypes.c_int32, ctypes.c_float, ctypes.c_int)
_SIGNATURES = {  # (result, arguments); every function's last argument is the thread count
    "sl_solid_faces": (_I64, [_VOID, _VOID, _I64, _F64, _VOID, _VOID, _INT]),
    "sl_vertex_sums": (None, [_VOID, _VOID, _I64, _I64, _INT, _VOID, _VOID, _VOID, _VOID,
                              _I64, _VOID, _VOID, _VOID, _INT]),
    "sl_edge_pairs": (_I64, [_VOID, _I64, _I64, _VOID, _VOID, _VOID, _VOID, _VOID, _VOID,
                             _INT]),
    "sl_fans": (_I64, [_VOID, _VOID, _I64, _I64, _VOID, _VOID, _I64, _VOID, _F64, _I64, _VOID,
                       _VOID, _VOID, _VOID, _INT]),
    "sl_normals_never_vanish": (_I32, [_VOID, _I64, _VOID, _I64, _F32, _INT]),
    "sl_unit_sums": (_I64, [_VOID, _I64, _VOID, _I64, _I64, _F64, _VOID, _VOID, _INT]),
    "sl_row_hashes": (None, [_VOID, _I64, _I64, _VOID, _INT]),
    "sl_bounds": (None, [_VOID, _I64, _VOID, _VOID, _INT]),
    "sl_largest_norm_squared": (_F64, [_VOID, _I64, _INT]),
    "sl_interleave": (None, [_VOID, _I64, _VOID, _I64, _I64, _INT]),
    "sl_recentre": (None, [_VOID, _I64, _VOID, _VOID, _INT]),
    "sl_copy_rows": (None, [_VOID, _I64, _I64, _I64, _VOID, _INT]),
    "sl_first_use": (_I64, [_VOID, _I64, _I64, _VOID, _VOID, _VOID, _VOID]),
    "sl_gather_rows": (_I64, [_VOID, _VOID, _I64, _VOID, _INT]),
}
WEIGHTINGS = {"angle": 0, "area": 1, "uniform": 2}
CHUNK = 1 << 17  # faces per step of the normals' pass: its corner weights (3 MB) stay in cache
VOLUME_BLOCK = 1024  # prep.c's: faces per partial sum of the volume (chunks are rounded up)
MAX_THREADS = 16  # prep.c's MAX_THREADS


class Passes:
    """The library's functions with their C signatures declared, run on `threads` threads
    (the results do not depend on how many)."""

    def __init__(self, handle: ctypes.CDLL, threads: int | None = None):
        for name, (result, arguments) in _SIGNATURES.items():
            function = getattr(handle, name)
            function.restype, function.argtypes = result, arguments
            setattr(self, name, function)
        self.handle = handle
        self.threads = max(1, min(threads or usable_cores(), MAX_THREADS))

    def with_threads(self, threads: int) -> Passes:
        return Passes(self.handle, threads)

    def solid_faces(self, positions, faces, sine):
        """mesh_data._nonzero_area, and the vertices the solid faces use: (solid, used)."""
        positions, faces = _rows(positions, np.float64), _rows(faces, np.int32)
        solid = np.empty(len(faces), dtype=bool)
        used = np.zeros(len(positions), dtype=bool)
        self.sl_solid_faces(_at(positions), _at(faces), len(faces), float(sine), _at(solid),
                            _at(used), self.threads)
        return solid, used

    def vertex_sums(self, positions, faces, weighting, center=None):
        """normals.vertex_sums: (face normals (F, 3) float32, sums (3, V), totals (V,), the
        signed volume's sum (p0 - c)·(a × b) when `center` is given, else None). The face
        normals are NumPy's float64 ones rounded to float32 (fans' crease test reads them,
        and makes the float64 ones again where it must); the sums are made from the float64
        ones. The sums and totals are views of one (V, 4) array: a vertex's four
        accumulators share a cache line."""
        positions, faces = _rows(positions, np.float64), _rows(faces, np.int32)
        normals = np.empty((len(faces), 3), dtype=np.float32)
        sums = np.empty((len(positions), 4))  # zeroed by the pass, on the cores
        chunk = -(-max(1, min(CHUNK, len(faces))) // VOLUME_BLOCK) * VOLUME_BLOCK
        chunk_normals, weights = np.empty(3 * chunk), np.empty(3 * chunk)
        volumes = np.empty(-(-len(faces) // VOLUME_BLOCK))
        volume = ctypes.c_double(0.0)
        middle = None if center is None else np.ascontiguousarray(center, dtype=np.float64)
        self.sl_vertex_sums(_at(positions), _at(faces), len(faces), len(positions),
                            WEIGHTINGS[weighting], _at(normals), _at(chunk_normals),
                            _at(sums), _at(weights), chunk, _at(volumes),
                            None if middle is None else _at(middle), ctypes.byref(volume),
                            self.threads)
        return normals, sums[:, :3].T, sums[:, 3], None if center is None else volume.value

    def edge_pairs(self, faces, vertex_count):
        """topology.edge_pairs: (first, second, watertight), int32, in order of the smaller
        vertex."""
        faces = _rows(faces, np.int32)
        first, second = np.empty(faces.size // 2, np.int32), np.empty(faces.size // 2, np.int32)
        pairs, watertight = self._paired(faces, vertex_count, _at(first), _at(second), None)
        # views, not copies: a closed mesh pairs every edge, so they are the whole arrays
        return first[:pairs], second[:pairs], watertight

    def edge_rotation(self, faces, vertex_count):
        """topology._rotation of edge_pairs' pairs, written by the pairing itself, so that no
        pair arrays are made: (successor int32 (3F,), pair count, watertight)."""
        faces = _rows(faces, np.int32)
        successor = np.empty(faces.size, dtype=np.int32)
        pairs, watertight = self._paired(faces, vertex_count, None, None, _at(successor))
        return successor, pairs, watertight

    def _paired(self, faces, vertex_count, first, second, successor) -> tuple[int, bool]:
        counts = np.empty(self.threads * (vertex_count + 1), dtype=np.int32)
        bucket = np.empty(faces.size, dtype=np.int64)
        watertight = ctypes.c_int32(0)
        pairs = self.sl_edge_pairs(_at(faces), len(faces), vertex_count, _at(counts),
                                   _at(bucket), first, second, successor,
                                   ctypes.byref(watertight), self.threads)
        return int(pairs), bool(watertight.value)

    def fans(self, positions, faces, first, second, face_normals, limit_squared,
             walk_limit, rotation=None):
        """topology's rotation, corner counts and one-fan walk: (successor int32 (3F,),
        valence int32 (V,), several bool (V,), how many are several). limit_squared < 0 joins
        every pair. The chord test reads the face normals as float32 (vertex_sums' rows;
        float64 ones are rounded) and, near its limit, makes the float64 ones again from
        `positions` (the welded positions the normals were made from). With `rotation`
        (edge_rotation's successor; first and second None) the chord test is made on it in
        place, and it is the successor returned."""
        positions, faces = _rows(positions, np.float64), _rows(faces, np.int32)
        vertex_count = len(positions)
        rows = _rows(face_normals, np.float32)
        if rotation is None:
            first = np.ascontiguousarray(first, dtype=np.int32)
            second = np.ascontiguousarray(second, dtype=np.int32)
            successor = np.empty(faces.size, dtype=np.int32)
            pair_arrays = _at(first), _at(second), len(first)
        else:
            assert rotation.dtype == np.int32 and rotation.shape == (faces.size,)
            successor, pair_arrays = rotation, (None, None, 0)
        valence = np.empty(vertex_count, dtype=np.int32)
        several = np.empty(vertex_count, dtype=bool)
        start = np.empty(vertex_count, dtype=np.int32)
        count = self.sl_fans(_at(positions), _at(faces), len(faces), vertex_count,
                             *pair_arrays, _at(rows), float(limit_squared), int(walk_limit),
                             _at(successor), _at(valence), _at(several), _at(start),
                             self.threads)
        return successor, valence, several, int(count)

    def unit_sums(self, summed, total, cancel):
        """normals._unit_sums before its fallback: (unit rows (G, 3), cancelled (G,) bool,
        how many). `summed` is (G, 3) with contiguous components (rows any stride apart: the
        compiled vertex_sums' (V, 4) rows are read where they are)."""
        summed, total = _strided_rows(summed), np.asarray(total, dtype=np.float64)
        if total.strides[0] % 8:
            total = np.ascontiguousarray(total)
        unit = np.empty((len(summed), 3))
        cancelled = np.empty(len(summed), dtype=bool)
        count = self.sl_unit_sums(_at(summed), summed.strides[0] // 8, _at(total),
                                  total.strides[0] // 8, len(summed), float(cancel),
                                  _at(unit), _at(cancelled), self.threads)
        return unit, cancelled, int(count)

    def row_hashes(self, rows):
        """topology._may_repeat's hashes of (N, K) float64 rows, -0.0 as +0.0 (no copy of
        the rows to make it so)."""
        rows = _rows(rows, np.float64)
        hashed = np.empty(len(rows), dtype=np.uint64)
        self.sl_row_hashes(_at(rows), len(rows), rows.shape[1], _at(hashed), self.threads)
        return hashed

    def bounds(self, rows):
        """(low (3,), high (3,)): the per-axis minimum and maximum of (N, 3) float64 rows."""
        rows = _rows(rows, np.float64)
        low, high = np.empty(3), np.empty(3)
        self.sl_bounds(_at(rows), len(rows), _at(low), _at(high), self.threads)
        return low, high

    def largest_norm(self, rows) -> float:
        """prepared._largest_norm: max |p| over (N, 3) float64 rows."""
        rows = _rows(rows, np.float64)
        return float(np.sqrt(self.sl_largest_norm_squared(_at(rows), len(rows), self.threads)))

    def copied_rows(self, view: np.ndarray) -> np.ndarray:
        """A C-contiguous copy of a 2-D view whose rows are contiguous but lie any number of
        bytes apart (fields of a file's records), byte for byte: the same array and dtype
        as np.ascontiguousarray(view)."""
        if view.ndim != 2 or view.strides[1] != view.itemsize or view.strides[0] < 0:
            return np.ascontiguousarray(view)
        out = np.empty(view.shape, dtype=view.dtype)
        self.sl_copy_rows(_at(view), view.strides[0], view.shape[1] * view.itemsize,
                          len(view), _at(out), self.threads)
        return out

    def first_use(self, faces, vertex_count, in_place=False):
        """vertex_order.first_use_order on int32 faces: (order int32 (V,), the faces in the
        new numbers: `faces` itself where in_place and it is a writeable C-contiguous int32
        array) or None where the numbering is already that; False where an index is outside
        0..vertex_count - 1 (faces are then as given). One thread: each number depends on
        the corners before it."""
        given = faces
        faces = _rows(faces, np.int32)
        new_index = np.empty(vertex_count, dtype=np.int32)
        order = np.empty(vertex_count, dtype=np.int32)
        in_place = in_place and faces is given and faces.flags.writeable
        renumbered = faces if in_place else np.empty_like(faces)
        identity = ctypes.c_int32(0)
        used = self.sl_first_use(_at(faces), faces.size, vertex_count, _at(new_index),
                                 _at(order), _at(renumbered), ctypes.byref(identity))
        if used < 0:
            return False
        return None if identity.value else (order, renumbered)

    def gathered_rows(self, rows, order):
        """(np.take(rows, order, axis=0) for (V, 3) float64 rows: the same array, how many of
        the rows have a coordinate that is not finite)."""
        rows = _rows(rows, np.float64)
        order = np.ascontiguousarray(order, dtype=np.int32)
        out = np.empty((len(order), 3))
        unfinished = self.sl_gather_rows(_at(rows), _at(order), len(order), _at(out),
                                         self.threads)
        return out, int(unfinished)

    def recentred(self, rows, center):
        """rows - center for (V, 3) float64 rows: the same differences, a new array."""
        rows = _rows(rows, np.float64)
        center = np.ascontiguousarray(center, dtype=np.float64)
        out = np.empty_like(rows)
        self.sl_recentre(_at(rows), len(rows), _at(center), _at(out), self.threads)
        return out

    def interleave(self, rows, buffer, column):
        """buffer[:, column:column + 3] = rows: (V, 3) float64 rounded into a C-contiguous
        (V, K) float32 buffer, as NumPy's assignment rounds them."""
        rows = _rows(rows, np.float64)
        if buffer.dtype != np.float32 or not buffer.flags.c_contiguous or \
                buffer.shape != (len(rows), buffer.shape[1]) or column + 3 > buffer.shape[1]:
            raise ValueError("interleave needs a C-contiguous (V, K) float32 buffer")
        self.sl_interleave(_at(rows), len(rows), _at(buffer), buffer.shape[1], column,
                           self.threads)

    def normals_never_vanish(self, normal, indices, margin) -> bool:
        """shared.normals_never_vanish on the layout's float32 normals and uint32 indices."""
        normal, indices = _strided_rows(normal, np.float32), _rows(indices, np.uint32)
        return bool(self.sl_normals_never_vanish(_at(normal), normal.strides[0] // 4,
                                                 _at(indices), len(indices), float(margin),
                                                 self.threads))


def _rows(array, dtype) -> np.ndarray:
    return np.ascontiguousarray(array, dtype=dtype)


def _strided_rows(array, dtype=np.float64) -> np.ndarray:
    """(N, 3) rows of `dtype` whose components are contiguous, the rows any whole number of
    items apart (a copy only where they are not that)."""
    array = np.asarray(array)
    size = np.dtype(dtype).itemsize
    if array.dtype != dtype or array.strides[1] != size or array.strides[0] % size:
        array = _rows(array, dtype)
    return array


def _at(array: np.ndarray) -> int:
    return array.ctypes.data


def passes(size: int) -> Passes | None:
    if size < MIN_FACES:
        return None
    return loaded()


_LOADED: list = []


def loaded() -> Passes | None:
    """The library's passes, or None where it cannot be built or loaded."""
    if not _LOADED:
        handle = library()
        _LOADED.append(None if handle is None else Passes(handle))
    return _LOADED[0]


def status() -> str:
    """In words, for a benchmark's record: which code prepares big meshes here, and why."""
    passes = loaded()
    if passes is not None:
        return f"compiled passes, {passes.threads} threads"
    if os.environ.get(DISABLE) == "0":
        return f"NumPy ({DISABLE}=0)"
    if compiler() is None:
        return "NumPy (no C compiler)"
    return "NumPy (the compiled passes did not build or load)"
