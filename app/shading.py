"""The shading methods and what a scene compiles into its programs: the one table of methods.

`MODES` is the only place a method's name, keys, label, shaders, stage, defines and plot colour
live: the CLI's choices, the scene-file validator, the reference's stages, the tolerances, the
viewer's keys and panel, the bench's plots and results schema, and the tests' parametrisation
all derive from it, so a new method is one row here (and its shaders, if it has its own).
`CLASSIC` names the comparison set: the triptych, the viewer's comparison view, the bench's
sweeps.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

# Where a method evaluates the illumination equation. Each stage has its reference stage
# functions (app/reference/render.py) and its tolerance terms (app/tolerance.py).
STAGES = ("centroid", "vertex", "fragment")


@dataclass(frozen=True)
class Mode:
    name: str  # CLI and scene-file name
    label: str  # shown in figures and the HUD
    keys: tuple[str, ...]  # viewer shortcuts
    shader: str  # shaders/<shader>.vert and .frag
    stage: str  # one of STAGES: where the illumination equation is evaluated
    color: str  # the method's colour in the bench's plots
    summary: str
    # Specialisation fields this method fixes, as (field, value) pairs: compiled into its
    # programs as #defines and seen by the reference through the same Specialisation, so a
    # method that is another program's variant ("Phong plus one define") stays one row.
    defines: tuple[tuple[str, object], ...] = ()
    # what the mode reads per face, which picks its buffers (app/layout/per_mode.py):
    # "always", "fallback" (only where interpolated vertex normals vanish) or "never"
    face_slot: str = "never"


MODES: dict[str, Mode] = {m.name: m for m in (
    Mode("flat", "Flat", ("1", "F"), "flat", "centroid", "#d62728",
         "one intensity per triangle: the equation at its centroid with the face normal",
         face_slot="always"),
    Mode("gouraud", "Gouraud", ("2", "G"), "gouraud", "vertex", "#1f77b4",
         "intensity interpolation: the equation at each vertex, colour interpolated"),
    Mode("phong", "Phong", ("3", "P"), "phong", "fragment", "#2ca02c",
         "normal-vector interpolation: the equation at every pixel", face_slot="fallback"),
)}

MODE_NAMES = tuple(MODES)
# The three classic methods, compared side by side (the triptych, the viewer's C view, the
# bench's sweeps); other rows of MODES are methods of their own, not part of the comparison.
CLASSIC = ("flat", "gouraud", "phong")

# Term views (the viewer's T key): which terms of the equation are shown.
TERM_VIEWS = {
    "full": (1, 1, 1),
    "ambient": (1, 0, 0),
    "diffuse": (0, 1, 0),
    "specular": (0, 0, 1),
}

# How the specular power is evaluated in float32 (SPECULAR_FORM in lighting.glsl).
SPECULAR_FORM_IDS = {"stable": 1, "naive": 2}
SPECULAR_FORMS = tuple(SPECULAR_FORM_IDS)


@dataclass(frozen=True)
class SpecularModel:
    """A model of the specular term: specular_term in lighting.glsl, chosen by its
    SPECULAR_MODEL #define, and its mirror in app/reference/shade.py
    (docs/model.md#specular-models)."""

    name: str  # scene-file and CLI name
    label: str  # shown in figures, the HUD and the panel
    define: int  # the value of SPECULAR_MODEL
    summary: str


SPECULAR_MODEL_TABLE: dict[str, SpecularModel] = {m.name: m for m in (
    SpecularModel("phong", "Phong", 1, "(R·V)^α, R the mirror image of L about N"),
    SpecularModel("blinn", "Blinn-Phong", 2, "(N·H)^α, H = normalize(L + V)"),
)}
SPECULAR_MODELS = tuple(SPECULAR_MODEL_TABLE)


@dataclass(frozen=True)
class Specialisation:
    """Everything compiled into a program as a #define. Hashable: the program-cache key."""

    point_lights: int = 0
    dir_lights: int = 0
    two_sided: bool = False
    specular_form: str = SPECULAR_FORMS[0]
    specular_model: str = SPECULAR_MODELS[0]
    ambient: bool = True  # False when ka·ia is zero for the object (or hidden)
    diffuse: bool = True
    specular: bool = True
    show_normals: bool = False  # the viewer's N key: normal as colour instead of lighting
    unlit: bool = False  # the surface's colour kd itself, no lighting (lighting "unlit")
    vertex_colors: bool = False  # kd per vertex (the in_color attribute), tinting ka

    def defines(self) -> dict[str, int]:
        return {
            "NUM_POINT_LIGHTS": self.point_lights,
            "NUM_DIR_LIGHTS": self.dir_lights,
            "TWO_SIDED": int(self.two_sided),
            "SPECULAR_FORM": SPECULAR_FORM_IDS[self.specular_form],
            "SPECULAR_MODEL": SPECULAR_MODEL_TABLE[self.specular_model].define,
            "TERM_AMBIENT": int(self.ambient),
            "TERM_DIFFUSE": int(self.diffuse),
            "TERM_SPECULAR": int(self.specular),
            "SHOW_NORMALS": int(self.show_normals),
            "UNLIT": int(self.unlit),
            "VERTEX_COLORS": int(self.vertex_colors),
        }


def for_mode(spec: Specialisation, mode: str) -> Specialisation:
    """The specialisation `mode`'s programs are compiled with: the scene's, with the fields
    the method fixes (Mode.defines). The GPU and the reference both start from it."""
    fixed = dict(MODES[mode].defines)
    return replace(spec, **fixed) if fixed else spec


def _any_positive(vectors) -> bool:
    return any(c > 0 for v in vectors for c in v)


def specialise_object(scene, obj, term_view: str = "full",
                      show_normals: bool = False) -> Specialisation:
    """What one prepared object's programs need: the scene's lights (counts by kind),
    specular form and model; its own two-sidedness, lighting kind, vertex colours, and which
    terms can be non-zero for it (a term whose coefficient or light intensity is zero is
    compiled out; docs/model.md#lighting-kinds)."""
    show_a, show_d, show_s = TERM_VIEWS[term_view]
    material, lights = obj.spec.material, scene.lights
    lit = material.lighting != "unlit"
    colors = obj.vertex_colors
    ambient = lit and bool(show_a) and _any_positive([scene.ambient]) and _any_positive(
        [material.ka])
    diffuse = lit and bool(show_d) and _any_positive(light.diffuse for light in lights) and (
        colors or _any_positive([material.kd]))
    specular = (lit and bool(show_s) and material.lighting == "full"
                and _any_positive(light.specular for light in lights)
                and _any_positive([material.ks]))
    unlit = material.lighting == "unlit" and term_view == "full" and not show_normals
    return Specialisation(
        point_lights=sum(light.kind == "point" for light in lights),
        dir_lights=sum(light.kind == "directional" for light in lights),
        two_sided=scene.render.two_sided or obj.two_sided,
        specular_form=scene.render.specular,
        specular_model=scene.render.specular_model,
        ambient=ambient, diffuse=diffuse, specular=specular, show_normals=show_normals,
        unlit=unlit,
        vertex_colors=colors and (ambient or diffuse or unlit) and not show_normals,
    )


def specialise(scene, term_view: str = "full", show_normals: bool = False) -> Specialisation:
    """What a scene needs as a whole: light counts by kind, two-sidedness, specular form and
    model, and which terms can be non-zero anywhere (each object's own programs:
    specialise_object)."""
    show_a, show_d, show_s = TERM_VIEWS[term_view]
    materials = [obj.material for obj in scene.objects]
    lights = scene.lights
    return Specialisation(
        point_lights=sum(light.kind == "point" for light in lights),
        dir_lights=sum(light.kind == "directional" for light in lights),
        two_sided=scene.render.two_sided,
        specular_form=scene.render.specular,
        specular_model=scene.render.specular_model,
        ambient=bool(show_a) and _any_positive([scene.ambient])
        and _any_positive(m.ka for m in materials),
        diffuse=bool(show_d) and _any_positive(light.diffuse for light in lights)
        and _any_positive(m.kd for m in materials),
        specular=bool(show_s) and _any_positive(light.specular for light in lights)
        and _any_positive(m.ks for m in materials),
        show_normals=show_normals,
    )
