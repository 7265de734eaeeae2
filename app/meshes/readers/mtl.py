"""MTL material libraries mapped to the Phong model (docs/materials.md#mtl).

An MTL material is the classic Phong model itself: Ka, Kd, Ks and Ns are k_a, k_d, k_s and
alpha, and `illum` says which terms apply (0: the colour Kd, unlit; 1: ambient and diffuse;
2 and the ray-traced models above it: every term). Everything else (Ke, d, Tr, Ni, map_*...)
is outside the model: ignored, named in one warning per file. A value that cannot be used
(not a number, NaN, negative, too large, missing) gives a warning naming the file and line and
takes the documented default (shadelab's default material).
"""

from __future__ import annotations

import math

from app.limits import MAX_INTENSITY, MAX_SHININESS
from app.meshes.parts import FileMaterial
from app.meshes.readers.text import decode_name
from app.scene import Material

DEFAULTS = Material()
# The ray-traced illumination models 3..10 add reflection, refraction and Fresnel terms that a
# rasteriser does not draw; their Phong part is every term.
LIGHTING_OF_ILLUM = {0: "unlit", 1: "ambient+diffuse", **{n: "full" for n in range(2, 11)}}
_COLOURS = {"ka": "ka", "kd": "kd", "ks": "ks"}


def read_mtl(data: bytes, label: str) -> tuple[dict[str, FileMaterial | None], list[str]]:
    """{material name: FileMaterial, or None for one that reflects no light} and the
    warnings, for the MTL file `label` names."""
    materials: dict[str, FileMaterial | None] = {}
    warnings: list[str] = []
    ignored: dict[str, None] = {}
    current: dict | None = None
    for number, raw in enumerate(data.splitlines(), start=1):
        words = raw.split(b"#", 1)[0].split()
        if not words:
            continue
        key = words[0].decode("latin-1")
        lower = key.lower()
        arguments = words[1:]
        if lower == "newmtl":
            if current is not None:
                _store(materials, current, warnings, label)
            name = decode_name(b" ".join(arguments))
            current = {"name": name, "line": number}
        elif lower in _COLOURS or lower in ("ns", "illum"):
            if current is None:
                warnings.append(f"{label} line {number}: {key} before any newmtl: ignored")
                continue
            value = _value(lower, arguments)
            if isinstance(value, str):
                warnings.append(f"{label} line {number}: {key} {value}; "
                                f"material {current['name']!r} uses the default")
            else:
                current[lower] = value
        else:
            ignored.setdefault(key)
    if current is not None:
        _store(materials, current, warnings, label)
    if ignored:
        warnings.append(f"{label}: ignored (outside the Phong model): {', '.join(ignored)}")
    return materials, warnings


def _value(key: str, arguments: list[bytes]):
    """The parsed value, or a string saying what is wrong with it."""
    if not arguments:
        return "has no value"
    if key in _COLOURS and arguments[0].lower() in (b"spectral", b"xyz"):
        return f"{arguments[0].decode('latin-1')} colours are not supported"
    try:
        if any(b"_" in word for word in arguments):  # float() reads "1_0"; a file does not
            raise ValueError
        numbers = [float(word) for word in arguments]
    except ValueError:
        return f"{b' '.join(arguments).decode('latin-1')!r} is not a number"
    if not all(math.isfinite(x) for x in numbers):
        return "is not finite"
    if key == "illum":
        if len(numbers) != 1 or numbers[0] not in LIGHTING_OF_ILLUM:
            return f"{b' '.join(arguments).decode('latin-1')} is not an illumination model 0..10"
        return int(numbers[0])
    if key == "ns":
        if len(numbers) != 1:
            return "takes one number"
        if not 0.0 <= numbers[0] <= MAX_SHININESS:
            return f"{numbers[0]:g} is outside 0..{MAX_SHININESS:g}"
        return numbers[0]
    if len(numbers) not in (1, 3):
        return f"takes 1 or 3 numbers, not {len(numbers)}"
    if len(numbers) == 1:  # "Kd r": g and b equal r
        numbers *= 3
    if not all(0.0 <= x <= MAX_INTENSITY for x in numbers):
        return f"{' '.join(f'{x:g}' for x in numbers)} is outside 0..{MAX_INTENSITY:g}"
    return tuple(numbers)


def _store(materials: dict, values: dict, warnings: list[str], label: str) -> None:
    name = values["name"]
    if name in materials:
        warnings.append(f"{label} line {values['line']}: material {name!r} is defined again; "
                        "the later definition is used")
    material = FileMaterial(
        name=name,
        ka=values.get("ka", DEFAULTS.ka),
        kd=values.get("kd", DEFAULTS.kd),
        ks=values.get("ks", DEFAULTS.ks),
        shininess=values.get("ns", DEFAULTS.shininess),
        lighting=LIGHTING_OF_ILLUM[values.get("illum", 2)],
        origin="mtl",
    )
    if reflects_no_light(material):
        warnings.append(f"{label} line {values['line']}: material {name!r} reflects no light "
                        f"({', '.join(TERMS_OF_LIGHTING[material.lighting])} all 0): its parts "
                        "use the default material")
        material = None
    materials[name] = material


# The coefficients each lighting kind draws with: "unlit" shows kd itself.
TERMS_OF_LIGHTING = {"unlit": ("Kd",), "ambient+diffuse": ("Ka", "Kd"),
                     "full": ("Ka", "Kd", "Ks")}


def reflects_no_light(material: FileMaterial) -> bool:
    """Every coefficient its lighting kind draws with is 0: drawn as written, the part would be
    black under any light, invisible on the black background (docs/materials.md#mtl)."""
    return not any(any(getattr(material, term.lower()))
                   for term in TERMS_OF_LIGHTING[material.lighting])
