"""glTF materials mapped to the Phong model (docs/materials.md#gltf-metallic-roughness).

shadelab's equation works on displayed intensities; glTF colours are linear (specification,
"Metallic-Roughness Material"), so every glTF colour is first encoded with the sRGB transfer
function (IEC 61966-2-1), the way a glTF viewer shows it, and then mapped:

  kd = base * (1 - metallic)                   the diffuse colour of the glTF BRDF
  ks = 0.04 * (1 - metallic) + base * metallic  its Fresnel reflectance at normal incidence
  alpha = (1 - r^4) / (2 r^4), r = roughness    GGX width r^2 ~ Beckmann width m; Blinn-Phong
                                                exponent 2/m^2 - 2; Phong's (R.V) exponent
                                                is a quarter of Blinn-Phong's (N.H)
  ka = min(1, kd + ks)                          the light from everywhere, returned as
                                                diffuse and specular reflection return it

clamped to MIN_SHININESS..MAX_SHININESS. KHR_materials_unlit: the base colour, unlit.
KHR_materials_pbrSpecularGlossiness: kd = diffuse, ks = specular, r = 1 - glossiness.
Textures, emission and alpha are ignored (said once per file).
"""

from __future__ import annotations

import numpy as np

from app.meshes.gltf.fields import as_object, shown, text
from app.meshes.parts import FileMaterial

UNLIT = "KHR_materials_unlit"
SPECULAR_GLOSSINESS = "KHR_materials_pbrSpecularGlossiness"
DIELECTRIC_REFLECTANCE = 0.04  # F0 of the glTF metallic-roughness BRDF for non-metals
# Below 1 a Phong lobe is wider than a cosine and ends in a visible edge at R.V = 0; above
# 10,000 (roughness < 0.084) a point light's highlight is smaller than a pixel.
MIN_SHININESS, MAX_SHININESS = 1.0, 10_000.0


def displayed(linear) -> np.ndarray:
    """Linear [0, 1] colour to the displayed (sRGB-encoded) value shadelab shades with."""
    c = np.clip(np.asarray(linear, dtype=np.float64), 0.0, 1.0)
    encoded = np.where(c <= 0.0031308, 12.92 * c, 1.055 * np.power(c, 1 / 2.4) - 0.055)
    return np.where(c == 1.0, 1.0, encoded)  # 1.055 - 0.055 rounds below 1


def shininess_from_roughness(roughness: float) -> float:
    r4 = float(np.clip(roughness, 0.0, 1.0)) ** 4
    if r4 * 2 * MAX_SHININESS <= 1 - r4:
        return MAX_SHININESS
    return float(np.clip((1 - r4) / (2 * r4), MIN_SHININESS, MAX_SHININESS))


class Materials:
    """The document's materials, each mapped once; notes what was ignored for one warning."""

    def __init__(self, materials: list[dict]):
        self.materials = materials
        self._mapped: dict[int, tuple[FileMaterial, np.ndarray, float]] = {}
        self.problems: list[str] = []
        self.textured: set[int] = set()
        self.ignored: set[str] = set()

    def material(self, number: int) -> FileMaterial:
        return self._entry(number)[0]

    def vertex_colors(self, number: int | None, color_0: np.ndarray) -> np.ndarray:
        """COLOR_0 (linear RGB) as per-vertex kd: times the base colour factor, displayed,
        times (1 - metallic), as kd is."""
        if number is None:
            return displayed(color_0)
        _, base_linear, diffuse_share = self._entry(number)
        return displayed(color_0 * base_linear) * diffuse_share

    def warnings(self) -> list[str]:
        notes = list(self.problems)
        if self.textured:
            notes.append(f"textures are ignored ({len(self.textured)} materials use them): "
                         "each part takes its material's colour factors")
        if self.ignored:
            notes.append("material properties ignored: " + ", ".join(sorted(self.ignored)))
        return notes

    def _entry(self, number: int) -> tuple[FileMaterial, np.ndarray, float]:
        if number not in self._mapped:
            self._mapped[number] = self._map(number)
        return self._mapped[number]

    def _map(self, number: int):
        source = self.materials[number]
        name = text(source, "name") or f"material#{number}"
        what = f"material {number} ({name!r})"
        extensions = _object(source.get("extensions"), f"{what} extensions", self.problems)
        self._note_ignored(number, source, extensions)
        if SPECULAR_GLOSSINESS in extensions and UNLIT not in extensions:
            return self._specular_glossiness(name, _object(
                extensions[SPECULAR_GLOSSINESS], f"{what} {SPECULAR_GLOSSINESS}",
                self.problems), what)
        pbr = _object(source.get("pbrMetallicRoughness"), f"{what} pbrMetallicRoughness",
                      self.problems)
        base = np.array(self._factor(pbr, "baseColorFactor", 4, (1, 1, 1, 1), what)[:3])
        metallic = self._factor(pbr, "metallicFactor", 1, (1,), what)[0]
        roughness = self._factor(pbr, "roughnessFactor", 1, (1,), what)[0]
        base_shown = displayed(base)
        if UNLIT in extensions:
            colour = _rgb(base_shown)
            return (FileMaterial(name, colour, colour, (0.0, 0.0, 0.0), 0.0, "unlit",
                                 "gltf-unlit", ka_mapped=True), base, 1.0)
        kd = base_shown * (1 - metallic)
        ks = DIELECTRIC_REFLECTANCE * (1 - metallic) + base_shown * metallic
        return (FileMaterial(name, _rgb(np.minimum(1, kd + ks)), _rgb(kd),
                             _rgb(ks), shininess_from_roughness(roughness), "full",
                             "gltf-metallic-roughness", ka_mapped=True), base, 1 - metallic)

    def _specular_glossiness(self, name: str, extension: dict, what: str):
        diffuse = np.array(self._factor(extension, "diffuseFactor", 4, (1, 1, 1, 1), what)[:3])
        specular = np.array(self._factor(extension, "specularFactor", 3, (1, 1, 1), what))
        glossiness = self._factor(extension, "glossinessFactor", 1, (1,), what)[0]
        kd, ks = displayed(diffuse), displayed(specular)
        return (FileMaterial(name, _rgb(np.minimum(1, kd + ks)), _rgb(kd),
                             _rgb(ks), shininess_from_roughness(1 - glossiness), "full",
                             "gltf-specular-glossiness", ka_mapped=True), diffuse, 1.0)

    def _factor(self, container: dict, key: str, length: int, default: tuple,
                what: str) -> tuple[float, ...]:
        """Numbers in 0..1; a malformed factor is a warning and its default, never fatal."""
        if key not in container:
            return tuple(float(v) for v in default)
        value = container[key]
        values = value if isinstance(value, list) else [value]
        floats = [_finite(v) for v in values]
        if len(floats) != length or None in floats:
            self.problems.append(f"{what}: {key} {shown(value)} is not {length} finite "
                                 f"numbers: the default {list(default)} is used")
            return tuple(float(v) for v in default)
        clipped = np.clip(floats, 0.0, 1.0)
        if (clipped != floats).any():
            self.problems.append(f"{what}: {key} {shown(value)} is outside 0..1: clamped")
        return tuple(float(v) for v in clipped)

    def _note_ignored(self, number: int, source: dict, extensions: dict) -> None:
        nested = [source.get("pbrMetallicRoughness"), extensions.get(SPECULAR_GLOSSINESS)]
        keys = [*source, *(key for part in nested if isinstance(part, dict) for key in part)]
        if any(isinstance(key, str) and key.endswith("Texture") for key in keys):
            self.textured.add(number)
        if source.get("emissiveFactor", [0, 0, 0]) != [0, 0, 0]:
            self.ignored.add("emissiveFactor")
        if source.get("alphaMode", "OPAQUE") != "OPAQUE":
            self.ignored.add("alphaMode")
        self.ignored.update(name for name in extensions
                            if name not in (UNLIT, SPECULAR_GLOSSINESS))


def _object(value, what: str, problems: list[str]) -> dict:
    if value is None:
        return {}
    try:
        return as_object(value, what)
    except ValueError as exc:
        problems.append(f"{exc}: ignored")
        return {}


def _rgb(values) -> tuple[float, float, float]:
    r, g, b = (float(v) for v in np.asarray(values, dtype=np.float64)[:3])
    return (r, g, b)


def _finite(value) -> float | None:
    if isinstance(value, bool) or not isinstance(value, int | float):
        return None
    try:
        result = float(value)
    except OverflowError:
        return None
    return result if np.isfinite(result) else None
