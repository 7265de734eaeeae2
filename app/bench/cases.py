"""What the benchmark renders: the analytic surfaces (sphere, ellipsoid, torus), their light
placements and shininess values, and the quick and full plans."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from app.scene import Camera, Light, Material, RenderSettings, Scene, SceneObject

# One key light, one diffuse fill; intensities peak near 1.0, so 8-bit clamping rarely hides
# an error.
KEY_LIGHT = Light(kind="point", position=(2.0, 2.5, 4.0), diffuse=(0.75, 0.75, 0.75),
                  specular=(1.0, 1.0, 1.0))
FILL_LIGHT = Light(kind="directional", direction=(-0.8017837, 0.2672612, 0.5345225),
                   diffuse=(0.2, 0.2, 0.25), specular=(0.0, 0.0, 0.0))
PRIMARY_SHININESS = 64.0
MATERIAL = Material(ka=(0.1, 0.1, 0.1), kd=(0.65, 0.6, 0.55), ks=(0.35, 0.35, 0.35),
                    shininess=PRIMARY_SHININESS)
AMBIENT = (0.5, 0.5, 0.5)

SPHERE_CAMERA = Camera(eye=(0.6, 0.5, 3.2), target=(0.0, 0.0, 0.0), fov_y=45.0)
ELLIPSOID_SCALE = (1.3, 0.8, 1.0)  # semi-axes of the ellipsoid: a non-uniformly scaled sphere
ELLIPSOID_CAMERA = Camera(eye=(0.78, 0.65, 4.16), target=(0.0, 0.0, 0.0), fov_y=45.0)
TORUS_CAMERA = Camera(eye=(0.4, -2.0, 2.9), target=(0.0, 0.0, 0.0), up=(0.0, 0.0, 1.0),
                      fov_y=45.0)
TORUS_MAJOR, TORUS_MINOR = 1.0, 0.35

# The rim placement: the key light behind the object, RIM_ANGLE_DEG from the direction to the
# eye, so the reflection peak (whose normal bisects light and eye) sits about
# RIM_ANGLE_DEG / 2 from the view direction: close to the silhouette.
RIM_ANGLE_DEG = 110.0
RIM_DISTANCE = 5.0
PLACEMENTS = ("key", "rim")
PRIMARY_PLACEMENT = "key"


def rim_light(camera: Camera) -> Light:
    target = np.asarray(camera.target, np.float64)
    to_eye = np.asarray(camera.eye, np.float64) - target
    to_eye /= np.linalg.norm(to_eye)
    side = np.cross(np.asarray(camera.up, np.float64), to_eye)
    side /= np.linalg.norm(side)
    angle = np.radians(RIM_ANGLE_DEG)
    direction = np.cos(angle) * to_eye + np.sin(angle) * side
    return replace(KEY_LIGHT, position=tuple(float(v) for v in target + RIM_DISTANCE
                                             * direction))


def sphere_spec(subdivisions: int) -> str:
    return f"builtin:icosphere?subdivisions={subdivisions}"


def tube_sections(sections: int) -> int:
    """Around the tube: in proportion to the minor/major ratio, so quads stay near square."""
    return max(4, round(sections * TORUS_MINOR / TORUS_MAJOR))


def torus_spec(sections: int) -> str:
    return (f"builtin:torus?major={TORUS_MAJOR:g}&minor={TORUS_MINOR:g}&sections={sections}"
            f"&tube_sections={tube_sections(sections)}")


@dataclass(frozen=True)
class Surface:
    name: str
    parameter: str  # what the sweep varies
    values: tuple[int, ...]
    camera: Camera
    scale: tuple[float, float, float] = (1.0, 1.0, 1.0)
    # the axis the temporal measure turns the object about: one of the object's symmetry
    # axes, so the true image does not change (index into rotate = (x, y, z) degrees); None
    # for an object without one
    spin_axis: int | None = None

    def spec(self, value: int) -> str:
        return torus_spec(value) if self.name == "torus" else sphere_spec(value)

    def lights(self, placement: str) -> tuple[Light, ...]:
        key = KEY_LIGHT if placement == "key" else rim_light(self.camera)
        return key, FILL_LIGHT

    def scene(self, value: int, size, *, placement: str = PRIMARY_PLACEMENT,
              shininess: float = PRIMARY_SHININESS, specular: str = "stable",
              spin_deg: float = 0.0) -> Scene:
        """One smooth object (crease_angle 180: an analytic surface has no creases)."""
        rotate = [0.0, 0.0, 0.0]
        if spin_deg:
            rotate[self.spin_axis] = spin_deg
        obj = SceneObject(mesh=self.spec(value), crease_angle=180.0, scale=self.scale,
                          rotate=tuple(rotate), material=replace(MATERIAL, shininess=shininess))
        return Scene(camera=self.camera, objects=(obj,), lights=self.lights(placement),
                     ambient=AMBIENT, render=RenderSettings(size=tuple(size), specular=specular),
                     source="(bench)")


SPHERE = Surface("sphere", "subdivisions", tuple(range(8)), SPHERE_CAMERA, spin_axis=1)
ELLIPSOID = Surface("ellipsoid", "subdivisions", tuple(range(7)), ELLIPSOID_CAMERA,
                    scale=ELLIPSOID_SCALE)
TORUS = Surface("torus", "sections", (8, 16, 32, 64, 128, 256, 512), TORUS_CAMERA, spin_axis=2)


@dataclass(frozen=True)
class Plan:
    name: str
    surfaces: tuple[Surface, ...]
    sizes: tuple[tuple[int, int], ...]  # the primary sweeps (answers, timing, cost model)
    breadth_size: tuple[int, int]  # the shininess and placement sweeps
    shininess: tuple[float, ...]
    placements: tuple[str, ...]
    warmup: int  # untimed draws at the start of each visit
    repeats: int  # timed runs of each measure per visit
    passes: int  # visits of every configuration per schedule (more passes of fewer runs
    # give the bootstrap more independent clusters for the same cost)
    schedules: int  # independent schedules (the answer's repeatability)
    temporal_size: tuple[int, int]
    temporal_steps: int
    temporal_values: dict  # surface name -> the (coarse) tessellation turned
    mach_level: int  # the coarse sphere of the Mach-band measure (at every primary size)
    program_level: int  # sphere subdivisions for specialised-vs-general
    specular_level: int  # sphere subdivisions for stable-vs-naive
    specular_shininess: tuple[float, ...]  # stable-vs-naive exponents
    meshes: tuple[str, ...]  # shared test meshes (no analytic form), when present
    mesh_loop_levels: int  # Loop subdivisions of the stand-in truth
    seed: int = 1  # of the schedules' shuffles


def _limit(surface: Surface, count: int) -> Surface:
    return replace(surface, values=surface.values[:count])


FULL = Plan(
    name="full", surfaces=(SPHERE, ELLIPSOID, TORUS),
    sizes=((256, 256), (1024, 1024)), breadth_size=(256, 256),
    shininess=(8.0, 64.0, 512.0), placements=PLACEMENTS,
    warmup=1, repeats=1, passes=4, schedules=2,
    temporal_size=(256, 256), temporal_steps=24,
    temporal_values={"sphere": 2, "torus": 16},
    mach_level=1, program_level=5, specular_level=5,
    specular_shininess=(32.0, 512.0, 4096.0, 20000.0),
    meshes=("bunny.off", "spot_triangulated.obj"), mesh_loop_levels=2)

QUICK = replace(  # the CI-sized run: what differs from the full one
    FULL, name="quick", surfaces=(_limit(SPHERE, 6), _limit(ELLIPSOID, 5), _limit(TORUS, 4)),
    sizes=((128, 128), (192, 192)), breadth_size=(128, 128), passes=3,
    temporal_size=(128, 128), program_level=4, specular_shininess=(32.0, 4096.0), meshes=())
