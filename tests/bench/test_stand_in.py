"""The bench's stand-in cases (app/bench/stand_in.py) subdivide with the error view's rule:
Loop subdivision that keeps the mesh's creases."""

from __future__ import annotations

import numpy as np

from app.bench.stand_in import mesh_case
from app.prepared import MeshCache

CUBE_OBJ = """\
v -1 -1 -1
v 1 -1 -1
v 1 1 -1
v -1 1 -1
v -1 -1 1
v 1 -1 1
v 1 1 1
v -1 1 1
f 1 3 2
f 1 4 3
f 5 6 7
f 5 7 8
f 1 2 6
f 1 6 5
f 2 3 7
f 2 7 6
f 3 4 8
f 3 8 7
f 4 1 5
f 4 5 8
"""


def test_a_mesh_files_stand_in_keeps_its_creases(tmp_path):
    path = tmp_path / "box.obj"
    path.write_text(CUBE_OBJ)
    case = mesh_case(path, 2, MeshCache())
    assert case.fine.face_count == 16 * case.coarse.face_count == 16 * 12
    assert "creases kept" in case.truth_kind
    fine = case.fine.objects[0].mesh
    positions = fine.positions + fine.center  # the file's coordinates
    assert (np.abs(positions).max(axis=1) == 1.0).all()  # every vertex on the box's faces
    assert np.isin(fine.normals, (-1.0, 0.0, 1.0)).all()  # flat faces: axis normals only
