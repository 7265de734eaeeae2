"""Typed access to a glTF document's JSON: every value a reader uses is checked here.

A glTF is JSON written by many exporters (and by fuzzers): a count can be a string, an index
a float, a number 1e999. Each getter returns the value with the type the specification gives
it, or raises GltfError naming the object and the property, so no raw KeyError or TypeError
ever reaches a user.
"""

from __future__ import annotations

import math


class GltfError(ValueError):
    """What is wrong with a glTF file, in words for its user (read after "not a readable
    GLTF file: ")."""


class GltfUnsupported(GltfError):
    """A file shadelab does not show, for a reason that is a whole sentence of its own
    (glTF 1.0, a compression it cannot decode, nothing to draw, a limit)."""


def as_object(value, what: str) -> dict:
    if not isinstance(value, dict):
        raise GltfError(f"{what} is not a JSON object (found {_kind(value)})")
    return value


def objects(container: dict, key: str, owner: str = "") -> list[dict]:
    """An optional array of objects (the top-level `meshes`, a mesh's `primitives` ...).

    `owner` names the container in messages ("" for the document, "mesh 2" for a mesh)."""
    value = container.get(key, [])
    if not isinstance(value, list):
        raise GltfError(f"{owner or 'the document'}: {key} is not an array "
                        f"(found {_kind(value)})")
    prefix = f"{owner} " if owner else ""
    return [as_object(item, f"{prefix}{_singular(key)} {i}") for i, item in enumerate(value)]


def integer(container: dict, key: str, what: str, default: int | None = None,
            lo: int = 0, hi: int | None = None) -> int:
    """A whole number in lo..hi; `default` when absent (None: the property is required)."""
    if key not in container:
        if default is None:
            raise GltfError(f"{what} has no {key}")
        return default
    value = container[key]
    if isinstance(value, float) and value.is_integer():
        value = int(value)
    if isinstance(value, bool) or not isinstance(value, int):
        raise GltfError(f"{what}: {key} must be a whole number (found {shown(value)})")
    if value < lo or (hi is not None and value > hi):
        bounds = f"{lo}..{hi}" if hi is not None else f"at least {lo}"
        raise GltfError(f"{what}: {key} is {shown(value)}, outside {bounds}")
    return value


def index(container: dict, key: str, what: str, count: int, target: str,
          required: bool = True) -> int | None:
    """An index into an array of `count` items named `target`; None when absent and optional."""
    if key not in container and not required:
        return None
    if count == 0:
        raise GltfError(f"{what}: {key} refers to {target} {shown(container.get(key))}, "
                        f"but the file has no {target}s")
    return integer(container, key, what, default=None, hi=count - 1)


def indices(container: dict, key: str, what: str, count: int, target: str) -> list[int]:
    """An optional array of indices (a node's `children`, a scene's `nodes`)."""
    value = container.get(key, [])
    if not isinstance(value, list):
        raise GltfError(f"{what}: {key} is not an array (found {_kind(value)})")
    return [index({key: item}, key, what, count, target) for item in value]


def numbers(container: dict, key: str, what: str, length: int,
            default: tuple[float, ...]) -> tuple[float, ...]:
    """A fixed-length array of finite numbers (a matrix, a translation, a colour factor)."""
    if key not in container:
        return default
    value = container[key]
    if not isinstance(value, list) or len(value) != length:
        raise GltfError(f"{what}: {key} must be an array of {length} numbers "
                        f"(found {shown(value)})")
    if all(type(item) is float for item in value):  # the common case, checked at once
        if all(map(math.isfinite, value)):
            return tuple(value)
    return tuple(number({key: item}, key, what) for item in value)


def number(container: dict, key: str, what: str, default: float | None = None) -> float:
    if key not in container:
        if default is None:
            raise GltfError(f"{what} has no {key}")
        return default
    value = container[key]
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise GltfError(f"{what}: {key} must be a number (found {shown(value)})")
    try:
        result = float(value)
    except OverflowError:  # an integer literal beyond float range
        result = math.inf
    if not math.isfinite(result):
        raise GltfError(f"{what}: {key} is not a finite number")
    return result


def text(container: dict, key: str, default: str = "") -> str:
    value = container.get(key, default)
    return value if isinstance(value, str) else default


def _singular(key: str) -> str:
    return {"meshes": "mesh", "accessors": "accessor", "bufferViews": "bufferView",
            "nodes": "node", "scenes": "scene", "materials": "material",
            "primitives": "primitive", "buffers": "buffer"}.get(key, key)


def _kind(value) -> str:
    return {dict: "an object", list: "an array", str: "a string", bool: "a boolean",
            type(None): "null"}.get(type(value), "a number")


def shown(value) -> str:
    text_value = repr(value)
    return text_value if len(text_value) <= 40 else text_value[:37] + "..."
