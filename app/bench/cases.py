"""What the benchmark renders: the sphere and torus scenes, and the quick and full plans."""

from __future__ import annotations

from dataclasses import dataclass, replace

from app.scene import Camera, Light, Material, RenderSettings, Scene, SceneObject

# One key light with a highlight off the silhouette, one diffuse fill; intensities peak near
# 1.0, so 8-bit clamping rarely hides an error.
KEY_LIGHT = Light(kind="point", position=(2.0, 2.5, 4.0), diffuse=(0.75, 0.75, 0.75),
                  specular=(1.0, 1.0, 1.0))
FILL_LIGHT = Light(kind="directional", direction=(-0.8017837, 0.2672612, 0.5345225),
                   diffuse=(0.2, 0.2, 0.25), specular=(0.0, 0.0, 0.0))
MATERIAL = Material(ka=(0.1, 0.1, 0.1), kd=(0.65, 0.6, 0.55), ks=(0.35, 0.35, 0.35),
                    shininess=64.0)
AMBIENT = (0.5, 0.5, 0.5)

SPHERE_CAMERA = Camera(eye=(0.6, 0.5, 3.2), target=(0.0, 0.0, 0.0), fov_y=45.0)
TORUS_CAMERA = Camera(eye=(0.4, -2.0, 2.9), target=(0.0, 0.0, 0.0), up=(0.0, 0.0, 1.0),
                      fov_y=45.0)
TORUS_MAJOR, TORUS_MINOR = 1.0, 0.35


def sphere_spec(subdivisions: int) -> str:
    return f"builtin:icosphere?subdivisions={subdivisions}"


def tube_sections(sections: int) -> int:
    """Around the tube: in proportion to the minor/major ratio, so quads stay near square."""
    return max(4, round(sections * TORUS_MINOR / TORUS_MAJOR))


def torus_spec(sections: int) -> str:
    return (f"builtin:torus?major={TORUS_MAJOR:g}&minor={TORUS_MINOR:g}&sections={sections}"
            f"&tube_sections={tube_sections(sections)}")


def analytic_scene(mesh_spec: str, camera: Camera, size=(256, 256), *, specular="stable",
                   shininess: float | None = None) -> Scene:
    """One smooth object (crease_angle 180: an analytic surface has no creases)."""
    material = MATERIAL if shininess is None else replace(MATERIAL, shininess=shininess)
    return Scene(camera=camera,
                 objects=(SceneObject(mesh=mesh_spec, crease_angle=180.0, material=material),),
                 lights=(KEY_LIGHT, FILL_LIGHT), ambient=AMBIENT,
                 render=RenderSettings(size=tuple(size), specular=specular),
                 source="(bench)")


@dataclass(frozen=True)
class Surface:
    name: str
    parameter: str  # what the sweep varies
    values: tuple[int, ...]
    camera: Camera

    def spec(self, value: int) -> str:
        return sphere_spec(value) if self.name == "sphere" else torus_spec(value)

    def scene(self, value: int, size, **options) -> Scene:
        return analytic_scene(self.spec(value), self.camera, size, **options)


@dataclass(frozen=True)
class Plan:
    name: str
    surfaces: tuple[Surface, ...]
    sizes: tuple[tuple[int, int], ...]
    warmup: int
    repeats: int  # timed runs per pass
    passes: int  # visits of every timing block (the median pools all passes)
    program_level: int  # sphere subdivisions for specialised-vs-general
    specular_level: int  # sphere subdivisions for stable-vs-naive
    shininess: tuple[float, ...]  # stable-vs-naive exponents
    heatmap_values: dict  # surface name -> the tessellation shown in the heat-maps
    mach_level: int  # the coarse sphere of the Mach-band profile
    meshes: tuple[str, ...]  # shared test meshes (no analytic form), when present
    mesh_loop_levels: int  # Loop subdivisions of the stand-in truth


FULL = Plan(
    name="full",
    surfaces=(Surface("sphere", "subdivisions", tuple(range(8)), SPHERE_CAMERA),
              Surface("torus", "sections", (8, 16, 32, 64, 128, 256, 512), TORUS_CAMERA)),
    sizes=((256, 256), (512, 512), (1024, 1024)), warmup=2, repeats=5, passes=3,
    program_level=5, specular_level=7, shininess=(32.0, 512.0, 4096.0, 20000.0),
    heatmap_values={"sphere": 2, "torus": 32}, mach_level=1,
    meshes=("bunny.off", "spot_triangulated.obj"), mesh_loop_levels=2)

QUICK = Plan(
    name="quick",
    surfaces=(Surface("sphere", "subdivisions", tuple(range(7)), SPHERE_CAMERA),
              Surface("torus", "sections", (8, 16, 32, 64, 128), TORUS_CAMERA)),
    sizes=((128, 128), (256, 256)), warmup=1, repeats=4, passes=2,
    program_level=4, specular_level=5, shininess=(32.0, 4096.0, 20000.0),
    heatmap_values={"sphere": 2, "torus": 32}, mach_level=1,
    meshes=("bunny.off",), mesh_loop_levels=2)
