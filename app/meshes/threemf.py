"""3MF build items that name their object in another model part, made readable by trimesh.

The 3MF Production Extension lets a build `<item>` refer to an object in another model part
of the archive (`p:path="/3D/Objects/gear_1.model"`). trimesh follows `p:path` on components
but looks a build item's object up in the root part, finds nothing and returns an empty scene.
This rewrites such an item into the equivalent form trimesh reads: a new object in the root
part with one component carrying the item's `p:path`, which the item then instantiates (the
item's transform stays on the item; the component's is the identity).
"""

from __future__ import annotations

import io
import zipfile

from app.limits import MAX_COMPONENT_DEPTH, MAX_MESH_PARTS

PRODUCTION = "http://schemas.microsoft.com/3dmanufacturing/production/2015/06"
PATH = f"{{{PRODUCTION}}}path"


def with_root_build_paths_resolved(data: bytes) -> bytes:
    """The archive with every root build item's p:path moved onto a component; the input
    itself when no item has one (or the archive is not one this can read: trimesh says why)."""
    from lxml import etree
    from trimesh.exchange.common import XML_PARSER_OPTIONS
    from trimesh.exchange.threemf import root_model_path

    try:
        archive = zipfile.ZipFile(io.BytesIO(data))
        names = {name.lower(): name for name in archive.namelist()}
        root_name = names.get(root_model_path(
            {name: io.BytesIO(archive.read(original)) for name, original in names.items()
             if name == "_rels/.rels"}))
        if root_name is None:
            return data
        root = etree.fromstring(archive.read(root_name), etree.XMLParser(**XML_PARSER_OPTIONS))
    except (zipfile.BadZipFile, etree.XMLSyntaxError, KeyError, ValueError, OSError):
        return data
    items = [item for item in root.iterfind("{*}build/{*}item") if PATH in item.attrib]
    if not items:
        return data
    core = etree.QName(root).namespace
    resources = root.find("{*}resources")
    if resources is None:
        resources = etree.Element(f"{{{core}}}resources")
        root.insert(0, resources)
    used = [int(i) for i in resources.xpath("*[local-name()='object']/@id") if i.isdigit()]
    next_id = max(used, default=0) + 1
    for item in items:
        wrapper = etree.SubElement(resources, f"{{{core}}}object", id=str(next_id), type="model")
        components = etree.SubElement(wrapper, f"{{{core}}}components")
        etree.SubElement(components, f"{{{core}}}component",
                         {"objectid": item.get("objectid", ""), PATH: item.attrib.pop(PATH)})
        item.set("objectid", str(next_id))
        next_id += 1
    out = io.BytesIO()
    with zipfile.ZipFile(out, "w", zipfile.ZIP_STORED) as rewritten:
        for info in archive.infolist():
            content = etree.tostring(root, xml_declaration=True, encoding="utf-8") \
                if info.filename == root_name else archive.read(info)
            rewritten.writestr(info.filename, content)
    return out.getvalue()




class ComponentGraphError(ValueError):
    """A 3MF whose build and components do not form a drawable tree of bounded size."""


def check_component_graph(data: bytes) -> None:
    """Refuse cycles, nesting deeper than MAX_COMPONENT_DEPTH and builds of more than
    MAX_MESH_PARTS mesh instances, before trimesh walks them (it would recurse, or take time
    growing faster than the depth, or enumerate every path)."""
    from lxml import etree
    from trimesh.exchange.common import XML_PARSER_OPTIONS

    try:
        archive = zipfile.ZipFile(io.BytesIO(data))
        parts = {name.lower(): name for name in archive.namelist()
                 if name.lower().endswith(".model")}
        models = {part: archive.read(name) for part, name in parts.items()}
    except (zipfile.BadZipFile, KeyError, ValueError, OSError):
        return  # trimesh says what is wrong with the archive
    if not any(b"component" in model for model in models.values()):
        return
    children: dict[tuple[str, str], list[tuple[str, str]]] = {}
    meshes: set[tuple[str, str]] = set()
    roots: list[tuple[str, str]] = []
    for part, model in models.items():
        try:
            for _, element in etree.iterparse(io.BytesIO(model), events=("end",),
                                              tag=("{*}object", "{*}item"),
                                              **XML_PARSER_OPTIONS):
                key = (part, element.get("id", ""))
                if element.tag.endswith("item"):
                    roots.append((element.get(PATH, part).strip("/").lower(),
                                  element.get("objectid", "")))
                    continue
                if element.find("{*}mesh") is not None:
                    meshes.add(key)
                children[key] = [(c.get(PATH, part).strip("/").lower(), c.get("objectid", ""))
                                 for c in element.iterfind("{*}components/{*}component")]
                element.clear()
        except etree.XMLSyntaxError:
            return  # trimesh names the XML error
    _walk(roots, children, meshes)


def _walk(roots, children, meshes) -> None:
    """Depth-first with an explicit stack: cycles and depth found on the way down, instance
    counts summed on the way up (each object counted once, however often it is used)."""
    instances: dict[tuple[str, str], int] = {}
    for root in roots:
        stack = [(root, 0)]
        on_path: set = set()
        while stack:
            key, state = stack.pop()
            if state == 0:
                if key in instances:
                    continue
                if key in on_path:
                    raise ComponentGraphError(f"its components form a cycle through object "
                                              f"{key[1]} ({key[0]})")
                if len(on_path) > MAX_COMPONENT_DEPTH:  # objects on the path: levels + 1
                    raise ComponentGraphError(f"its components nest deeper than "
                                              f"{MAX_COMPONENT_DEPTH} levels")
                on_path.add(key)
                stack.append((key, 1))
                stack.extend((child, 0) for child in children.get(key, []))
            else:
                on_path.discard(key)
                instances[key] = (key in meshes) + sum(instances.get(child, 0)
                                                       for child in children.get(key, []))
    total = sum(instances.get(root, 0) for root in roots)
    if total > MAX_MESH_PARTS:
        raise ComponentGraphError(f"its build makes {total} mesh instances; the limit is "
                                  f"{MAX_MESH_PARTS}")
