"""Deep glTF scene graphs load in time linear in their node count (each case under a hang
alarm and an address-space cap); the node walk is iterative, so no RecursionError.

Measured times per depth: `python benchmarks/bench_gltf.py --depths` (docs/gltf.md#nodes).
"""

from __future__ import annotations

import numpy as np
import pytest

from app.errors import ShadelabError
from app.meshes import load_mesh
from tests.hard_cases.fuzz import hang_alarm, memory_guard
from tests.meshes.gltf_builder import node_chain

# 10,000 nodes take ~0.1 s here (docs/gltf.md#nodes); a regression to the super-linear walk
# (6 s at depth 400, past 180 s at 10,000) trips this on any machine
ALARM_SECONDS = 20


@pytest.mark.parametrize("depth", [1_000, 10_000])
@pytest.mark.parametrize("kind", ["gltf", "glb"])
def test_a_deep_node_chain_loads_with_every_transform(tmp_path, depth, kind):
    builder = node_chain(depth, step=(0.0, 0.0, 1.0))
    path = tmp_path / f"chain.{kind}"
    if kind == "glb":
        builder.write_glb(path)
    else:
        builder.write_embedded(path)
    with memory_guard(), hang_alarm(ALARM_SECONDS):
        mesh = load_mesh(str(path))
    # every translation applied once: the triangle sits depth units up
    np.testing.assert_array_equal(mesh.positions[:, 2], depth)
    assert mesh.file_faces == 1


def test_the_attack_file_size_matches_the_report(tmp_path):
    """The reported attack was a 45 KB glTF with a 1,000-deep chain: ours is that size."""
    path = node_chain(1_000).write_embedded(tmp_path / "chain.gltf")
    assert 40_000 < path.stat().st_size < 60_000


@pytest.mark.parametrize("depth", [1_000, 10_000])
def test_a_deep_cycle_is_refused_quickly(tmp_path, depth):
    builder = node_chain(depth)
    builder.json["nodes"][-1]["children"] = [0]  # the bottom node points back to the top
    path = builder.write_embedded(tmp_path / "cycle.gltf")
    with memory_guard(), hang_alarm(ALARM_SECONDS), \
            pytest.raises(ShadelabError, match="the node hierarchy has a cycle through node"):
        load_mesh(str(path))
