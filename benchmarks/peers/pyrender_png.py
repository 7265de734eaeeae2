"""Peer: pyrender renders the floor's scene from the PLY to a PNG (bench_scale.py's whole row).

    python benchmarks/peers/pyrender_png.py --floor DIR --mesh ico7 --out out.png

Only for measuring: pyrender is not a shadelab dependency. EGL offscreen, the floor's camera,
one point light and colour, 1024x1024, smooth normals from trimesh, PNG at zlib level 1.
"""

import os

os.environ.setdefault("PYOPENGL_PLATFORM", "egl")

import sys  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import pyrender  # noqa: E402
import trimesh  # noqa: E402
from PIL import Image  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from scale_setup import mesh_dir, peer_arguments  # noqa: E402


def camera_pose(eye, target, up) -> np.ndarray:
    """Camera-to-world: pyrender cameras look down -z."""
    forward = np.asarray(target, float) - eye
    forward /= np.linalg.norm(forward)
    side = np.cross(forward, up)
    side /= np.linalg.norm(side)
    pose = np.eye(4)
    pose[:3, 0], pose[:3, 1], pose[:3, 2] = side, np.cross(side, forward), -forward
    pose[:3, 3] = eye
    return pose


def main() -> int:
    args, v = peer_arguments(__doc__.splitlines()[0])
    shape = trimesh.load(mesh_dir() / f"{args.mesh}.ply", force="mesh")
    material = pyrender.MetallicRoughnessMaterial(baseColorFactor=[*v["kd"], 1.0],
                                                  metallicFactor=0.0, roughnessFactor=0.5)
    scene = pyrender.Scene(bg_color=[*v["background"], 1.0], ambient_light=v["ka"])
    scene.add(pyrender.Mesh.from_trimesh(shape, material=material, smooth=True))
    light = np.eye(4)
    light[:3, 3] = v["light"]
    scene.add(pyrender.PointLight(color=np.ones(3), intensity=30.0), pose=light)
    camera = pyrender.PerspectiveCamera(yfov=np.radians(v["fov_y"]), znear=v["near"],
                                        zfar=v["far"], aspectRatio=v["size"][0] / v["size"][1])
    scene.add(camera, pose=camera_pose(np.asarray(v["eye"], float), v["target"], v["up"]))
    renderer = pyrender.OffscreenRenderer(*v["size"])
    color, _ = renderer.render(scene)
    Image.fromarray(color, "RGB").save(args.out, compress_level=1)
    renderer.delete()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
