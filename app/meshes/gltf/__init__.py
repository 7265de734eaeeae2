"""glTF 2.0 reading: container and buffers, accessors, primitives, nodes, materials."""

from app.meshes.gltf.fields import GltfError, GltfUnsupported
from app.meshes.gltf.reader import DracoNeeded, read_gltf

__all__ = ["DracoNeeded", "GltfError", "GltfUnsupported", "read_gltf"]
