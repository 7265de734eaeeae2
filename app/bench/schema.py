"""Validates results.json against results.schema.json (the JSON Schema subset it uses).

Supported keywords: type, enum, properties, required, additionalProperties, items, minItems,
maxItems, minProperties, maxProperties, minimum, maximum, $ref (to #/$defs/...). Numbers must
be finite. Unknown keywords are an error, so the schema cannot silently outgrow the checker.
"""

from __future__ import annotations

import json
import math
from functools import cache
from pathlib import Path

from app.shading import CLASSIC, MODE_NAMES

SCHEMA_PATH = Path(__file__).with_name("results.schema.json")
_ANNOTATIONS = {"$schema", "$id", "title", "description", "$defs"}
_KEYWORDS = {"type", "enum", "properties", "required", "additionalProperties", "items",
             "minItems", "maxItems", "minProperties", "maxProperties", "minimum", "maximum",
             "$ref"} | _ANNOTATIONS
_TYPES = {
    "object": lambda v: isinstance(v, dict),
    "array": lambda v: isinstance(v, list),
    "string": lambda v: isinstance(v, str),
    "boolean": lambda v: isinstance(v, bool),
    "null": lambda v: v is None,
    "integer": lambda v: isinstance(v, int) and not isinstance(v, bool),
    "number": lambda v: isinstance(v, int | float) and not isinstance(v, bool),
}


@cache
def results_schema() -> dict:
    """The schema, with the method enumerations filled in from app.shading's table (the file
    names no method, so a new one needs no edit here)."""
    schema = json.loads(SCHEMA_PATH.read_text(encoding="utf-8"))
    defs = schema["$defs"]
    defs["mode"]["enum"] = list(MODE_NAMES)
    defs["per_mode"].update(_object_of({mode: {"$ref": "#/$defs/choice"} for mode in CLASSIC}))
    response = {"$ref": "#/$defs/response"}
    defs["per_profile"].update(_object_of({"truth": response,
                                           **dict.fromkeys(CLASSIC, response)}))
    defs["per_method"].update(_object_of(dict.fromkeys(CLASSIC, response)))
    return schema


def _object_of(properties: dict) -> dict:
    """An object with exactly these keys."""
    return {"type": "object", "additionalProperties": False, "required": list(properties),
            "properties": properties}


def validate(value, schema: dict | None = None) -> list[str]:
    """Every violation as 'path: problem'; an empty list means valid."""
    root = schema or results_schema()
    errors: list[str] = []
    _check(value, root, root, "$", errors)
    return errors


def _check(value, schema, root, where, errors) -> None:
    unknown = set(schema) - _KEYWORDS
    if unknown:
        errors.append(f"{where}: schema uses unsupported keyword(s) {sorted(unknown)}")
        return
    if "$ref" in schema:
        name = schema["$ref"].removeprefix("#/$defs/")
        _check(value, root["$defs"][name], root, where, errors)
        return
    if isinstance(value, float) and not math.isfinite(value):
        errors.append(f"{where}: not a finite number ({value})")
        return
    types = schema.get("type")
    if types is not None:
        types = [types] if isinstance(types, str) else types
        if not any(_TYPES[t](value) for t in types):
            errors.append(f"{where}: expected {' or '.join(types)}, got {type(value).__name__}")
            return
    if "enum" in schema and value not in schema["enum"]:
        errors.append(f"{where}: {value!r} not one of {schema['enum']}")
    if _TYPES["number"](value):
        if "minimum" in schema and value < schema["minimum"]:
            errors.append(f"{where}: {value} < minimum {schema['minimum']}")
        if "maximum" in schema and value > schema["maximum"]:
            errors.append(f"{where}: {value} > maximum {schema['maximum']}")
    if isinstance(value, dict):
        _check_object(value, schema, root, where, errors)
    if isinstance(value, list):
        if len(value) < schema.get("minItems", 0):
            errors.append(f"{where}: fewer than {schema['minItems']} items")
        if len(value) > schema.get("maxItems", math.inf):
            errors.append(f"{where}: more than {schema['maxItems']} items")
        if "items" in schema:
            for i, item in enumerate(value):
                _check(item, schema["items"], root, f"{where}[{i}]", errors)


def _check_object(value, schema, root, where, errors) -> None:
    for key in schema.get("required", ()):
        if key not in value:
            errors.append(f"{where}: missing required key {key!r}")
    if len(value) < schema.get("minProperties", 0):
        errors.append(f"{where}: fewer than {schema['minProperties']} keys")
    if len(value) > schema.get("maxProperties", math.inf):
        errors.append(f"{where}: more than {schema['maxProperties']} keys")
    properties = schema.get("properties", {})
    extra = schema.get("additionalProperties", True)
    for key, item in value.items():
        if key in properties:
            _check(item, properties[key], root, f"{where}.{key}", errors)
        elif extra is False:
            errors.append(f"{where}: unexpected key {key!r}")
        elif isinstance(extra, dict):
            _check(item, extra, root, f"{where}.{key}", errors)
