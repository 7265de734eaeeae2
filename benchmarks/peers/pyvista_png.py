"""Peer: pyvista (VTK) renders the floor's scene from the PLY to a PNG (bench_scale.py's whole row).

    python benchmarks/peers/pyvista_png.py --floor DIR --mesh ico7 --out out.png

Only for measuring: pyvista is not a shadelab dependency. Off-screen, the floor's camera, one
positional light, its Phong coefficients (ambient, diffuse, specular, power), 1024x1024,
smooth shading.
"""

import sys
from pathlib import Path

import pyvista as pv

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from scale_setup import load_floor_common, mesh_dir, peer_arguments  # noqa: E402


def main() -> int:
    args, v = peer_arguments(__doc__.splitlines()[0])
    common = load_floor_common(Path(args.floor))
    mesh = pv.read(str(mesh_dir() / f"{args.mesh}.ply"))
    plotter = pv.Plotter(off_screen=True, window_size=list(v["size"]), lighting="none")
    plotter.background_color = v["background"]
    plotter.add_mesh(mesh, color=common.BASE_COLOR, smooth_shading=True,
                     ambient=common.AMBIENT, diffuse=common.DIFFUSE,
                     specular=common.SPECULAR, specular_power=common.SHININESS)
    plotter.add_light(pv.Light(position=tuple(v["light"]), focal_point=(0, 0, 0),
                               light_type="scene light", positional=True, cone_angle=180))
    plotter.camera.position = tuple(v["eye"])
    plotter.camera.focal_point = tuple(v["target"])
    plotter.camera.up = tuple(v["up"])
    plotter.camera.view_angle = v["fov_y"]
    plotter.camera.clipping_range = (v["near"], v["far"])
    plotter.screenshot(args.out)
    plotter.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
