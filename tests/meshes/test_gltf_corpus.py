"""The public files that found the glTF and 3MF defects (../shared/corpus, when present): the
ones refused before load with their counts; the ones refused with a parser's own exception
text now say what is wrong in shadelab's words. Skipped in a fresh clone, which has no corpus."""

from __future__ import annotations

import re

import pytest

from app.errors import ShadelabError
from app.meshes import formats, load_mesh
from tests.paths import REPO

CORPUS = REPO.parent / "shared" / "corpus" / "files"

# file: triangles in the file (as trimesh or the glTF Asset Generator's README counts them)
NOW_LOADED = {
    "glTF-Transform/core/test/in/EncodingTest/Unicode ❤♻ Test.gltf": 2,  # percent-encoded uri
    "assimp/models/glTF2/glTF-Asset-Generator/Mesh_PrimitiveMode/Mesh_PrimitiveMode_05.gltf": 2,
    "assimp/models/glTF2/glTF-Asset-Generator/Mesh_PrimitiveMode/Mesh_PrimitiveMode_12.gltf": 2,
    "trimesh/mode5.gltf": 2786,  # 412 triangle strips
}
NEEDS_3MF = {"assimp/models/3MF/cube_gears_prod_req.3mf": 25692}  # as cube_gears.3mf
# refused before with "(AssertionError: )", "(KeyError: 'uri')", "(IndexError: ...)" ...
NAMED_NOW = {
    "assimp/models/glTF/BoxTextured-glTF/BoxTextured.gltf": "is a glTF 1.0 file",
    "gltf-pipeline/1.0/box/box.gltf": "is a glTF 1.0 file",
    "assimp/models/glTF2/wrongTypes/badArray.gltf": "primitives is not an array",
    "glTF-Transform/extensions/test/in/BoxMeshopt.glb": "uses EXT_meshopt_compression",
    "glTF-Transform/extensions/test/in/BoxMeshopt.gltf": "uses EXT_meshopt_compression",
    "tinygltf/models/BoundsChecking/integer-out-of-bounds.gltf": "reaches beyond the 44 bytes "
                                                                 "of buffer 0",
    "tinygltf/models/BoundsChecking/invalid-buffer-index.gltf": "1 with no POSITION",
    "tinygltf/tests/issue-416.gltf": "it holds no meshes",
    "assimp/models/glTF2/RecursiveNodes/RecursiveNodes.gltf": "has a cycle through node 0",
}


def corpus(name: str):
    path = CORPUS / name
    if not path.is_file():
        pytest.skip(f"{CORPUS} is absent (a fresh clone has no ../shared/corpus)")
    return path


@pytest.mark.parametrize("name", sorted(NOW_LOADED) + sorted(NEEDS_3MF))
def test_files_refused_before_load(name):
    if name in NEEDS_3MF and formats.missing_packages("3mf"):
        pytest.skip("networkx and lxml (shadelab[formats]) are not installed")
    mesh = load_mesh(str(corpus(name)))
    assert mesh.file_faces == {**NOW_LOADED, **NEEDS_3MF}[name]


@pytest.mark.parametrize("name", sorted(NAMED_NOW))
def test_refusals_name_the_problem_without_a_parser_s_exception(name):
    with pytest.raises(ShadelabError, match=re.escape(NAMED_NOW[name])) as caught:
        load_mesh(str(corpus(name)))
    assert not re.search(r"\w+(Error|Exception)\b", str(caught.value))
