"""The structure the code promises, checked from its source: `__init__.py` files only
re-export, no front end imports another (they share neutral modules), and the viewer's panel
edits the state only through ViewerState's methods."""

from __future__ import annotations

import ast

import pytest

from tests.paths import REPO

APP = REPO / "app"
# Each front end is a command or the Python API; they share helpers through neutral modules
# (app/loading.py, app/rendering.py, app/outputs.py, app/png_metadata.py, app/display.py ...).
FRONT_ENDS = {"api": ("app.api",), "capture": ("app.capture",), "cli": ("app.cli", "app.__main__"),
              "compare": ("app.compare",), "info": ("app.info",), "viewer": ("app.viewer",),
              "bench": ("app.bench",)}


def module_name(path) -> str:
    parts = path.relative_to(REPO).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imported_modules(path) -> set[str]:
    """Every module `path` imports, at module level or inside a function."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module:
            names.add(node.module)
            names.update(f"{node.module}.{alias.name}" for alias in node.names)
    return names


def front_end_of(module: str) -> str | None:
    for name, packages in FRONT_ENDS.items():
        if any(module == package or module.startswith(package + ".") for package in packages):
            return name
    return None


SOURCES = sorted(APP.rglob("*.py"))


@pytest.mark.parametrize("path", [p for p in SOURCES if p.name == "__init__.py"],
                         ids=lambda p: str(p.relative_to(REPO)))
def test_init_files_only_re_export(path):
    """A docstring, imports and __all__; app/__init__.py re-exports lazily (`_API` and a
    module `__getattr__`), so that `import app` stays cheap."""
    for node in ast.parse(path.read_text(encoding="utf-8")).body:
        if isinstance(node, ast.Expr) and isinstance(node.value, ast.Constant):
            continue  # the docstring
        if isinstance(node, ast.Import | ast.ImportFrom):
            continue
        targets = [t.id for t in getattr(node, "targets", []) if isinstance(t, ast.Name)]
        if targets in (["__all__"], ["_API"]):
            continue
        if isinstance(node, ast.FunctionDef) and node.name == "__getattr__":
            continue
        pytest.fail(f"{path.relative_to(REPO)}:{node.lineno} holds logic "
                    f"({type(node).__name__}); move it into a named module")


def test_no_front_end_imports_another():
    crossings = []
    for path in SOURCES:
        mine = front_end_of(module_name(path))
        for name in imported_modules(path):
            theirs = front_end_of(name)
            if theirs is not None and mine is not None and theirs != mine:
                crossings.append(f"{module_name(path)} ({mine}) imports {name} ({theirs})")
            elif theirs is not None and mine is None:
                crossings.append(f"neutral {module_name(path)} imports front end {name}")
    assert not crossings, "\n".join(crossings)


def test_the_panel_edits_the_state_only_through_its_methods():
    tree = ast.parse((APP / "viewer" / "panel.py").read_text(encoding="utf-8"))
    writes = []
    for node in ast.walk(tree):
        targets = getattr(node, "targets", None) or [getattr(node, "target", None)]
        for target in targets:
            for part in ast.walk(target) if target is not None else ():
                if isinstance(part, ast.Attribute) and isinstance(part.ctx, ast.Store):
                    owner = ast.unparse(part.value)
                    if owner == "state" or owner.endswith(".state"):
                        writes.append(f"panel.py:{node.lineno} {ast.unparse(part)}")
    assert not writes, "\n".join(writes)
    assert "set_toggle" in ast.unparse(tree)  # the check sees the panel's real edits


def _string_sets(tree):
    """(line, the strings) of every literal tuple, list, set or dict keys of strings."""
    for node in ast.walk(tree):
        items = node.keys if isinstance(node, ast.Dict) else getattr(node, "elts", None)
        if isinstance(node, ast.Tuple | ast.List | ast.Set | ast.Dict) and items:
            strings = {item.value for item in items
                       if isinstance(item, ast.Constant) and isinstance(item.value, str)}
            yield node.lineno, strings


def test_the_list_of_methods_is_written_only_in_the_mode_table():
    """A literal list of the classic methods anywhere but app/shading.py would not follow a
    change of the table: a new method would go untested or unaccepted."""
    from app.shading import CLASSIC

    found = []
    for path in [*SOURCES, *sorted((REPO / "tests").rglob("*.py")),
                 *sorted((REPO / "benchmarks").glob("*.py"))]:
        if path == APP / "shading.py":
            continue
        for line, strings in _string_sets(ast.parse(path.read_text(encoding="utf-8"))):
            if set(CLASSIC) <= strings:
                found.append(f"{path.relative_to(REPO)}:{line}")
    assert not found, "\n".join(found)


def test_the_bench_schema_file_names_no_method():
    import json

    from app.shading import MODE_NAMES

    def arrays(value):
        if isinstance(value, dict):
            for item in value.values():
                yield from arrays(item)
        elif isinstance(value, list):
            yield value
            for item in value:
                yield from arrays(item)

    schema = json.loads((APP / "bench" / "results.schema.json").read_text(encoding="utf-8"))
    assert not [a for a in arrays(schema) if set(MODE_NAMES) & set(map(str, a))]
