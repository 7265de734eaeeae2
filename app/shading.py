"""The Mode table (flat / Gouraud / Phong) and the per-scene shader specialisation.

One table drives the renderer, the viewer's keys, the CLI choices, the reference and the
test parametrisation: add a mode here and everything else follows.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Mode:
    name: str  # CLI and scene-file name
    label: str  # shown in figures and the HUD
    keys: tuple[str, ...]  # viewer shortcuts
    shader: str  # shaders/<shader>.vert and .frag
    evaluated_at: str  # where the illumination equation is evaluated
    summary: str


MODES: dict[str, Mode] = {m.name: m for m in (
    Mode("flat", "Flat", ("1", "F"), "flat", "centroid",
         "one intensity per triangle: the equation at its centroid with the face normal"),
    Mode("gouraud", "Gouraud", ("2", "G"), "gouraud", "vertex",
         "intensity interpolation: the equation at each vertex, colour interpolated"),
    Mode("phong", "Phong", ("3", "P"), "phong", "fragment",
         "normal-vector interpolation: the equation at every pixel"),
)}

MODE_NAMES = tuple(MODES)

# Term views (the viewer's T key): which terms of the equation are shown.
TERM_VIEWS = {
    "full": (1, 1, 1),
    "ambient": (1, 0, 0),
    "diffuse": (0, 1, 0),
    "specular": (0, 0, 1),
}

SPECULAR_FORM_IDS = {"stable": 1, "naive": 2}
SPECULAR_FORMS = tuple(SPECULAR_FORM_IDS)


@dataclass(frozen=True)
class Specialisation:
    """Everything compiled into a program as a #define. Hashable: the program-cache key."""

    point_lights: int = 0
    dir_lights: int = 0
    two_sided: bool = False
    specular_form: str = "stable"
    ambient: bool = True  # False when ka·ia is zero for the whole scene (or hidden)
    diffuse: bool = True
    specular: bool = True
    show_normals: bool = False  # the viewer's N key: normal as colour instead of lighting

    def defines(self) -> dict[str, int]:
        return {
            "NUM_POINT_LIGHTS": self.point_lights,
            "NUM_DIR_LIGHTS": self.dir_lights,
            "TWO_SIDED": int(self.two_sided),
            "SPECULAR_FORM": SPECULAR_FORM_IDS[self.specular_form],
            "TERM_AMBIENT": int(self.ambient),
            "TERM_DIFFUSE": int(self.diffuse),
            "TERM_SPECULAR": int(self.specular),
            "SHOW_NORMALS": int(self.show_normals),
        }


def _any_positive(vectors) -> bool:
    return any(c > 0 for v in vectors for c in v)


def specialise(scene, term_view: str = "full", show_normals: bool = False) -> Specialisation:
    """What a scene needs: light counts by kind, two-sidedness, specular form, and which terms
    can be non-zero anywhere (a term whose coefficient or light intensity is zero for every
    object or light is compiled out)."""
    show_a, show_d, show_s = TERM_VIEWS[term_view]
    materials = [obj.material for obj in scene.objects]
    lights = scene.lights
    return Specialisation(
        point_lights=sum(light.kind == "point" for light in lights),
        dir_lights=sum(light.kind == "directional" for light in lights),
        two_sided=scene.render.two_sided,
        specular_form=scene.render.specular,
        ambient=bool(show_a) and _any_positive([scene.ambient])
        and _any_positive(m.ka for m in materials),
        diffuse=bool(show_d) and _any_positive(light.diffuse for light in lights)
        and _any_positive(m.kd for m in materials),
        specular=bool(show_s) and _any_positive(light.specular for light in lights)
        and _any_positive(m.ks for m in materials),
        show_normals=show_normals,
    )
