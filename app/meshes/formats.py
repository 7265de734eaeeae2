"""Which file formats shadelab reads, which Python packages trimesh needs for some of them,
and the messages that refuse the rest (docs/scene-formats.md)."""

from __future__ import annotations

import importlib.util

from app.errors import ShadelabError

ARCHIVES = {"zip", "bz2", "gz", "tgz", "tar", "xz", "7z"}
DRACO = "KHR_draco_mesh_compression"
# Formats trimesh reads only when optional packages are installed: (pip name, module) pairs,
# and the shadelab extra that installs them (pyproject.toml).
OPTIONAL_PACKAGES = {
    "3mf": [("networkx", "networkx"), ("lxml", "lxml")],
    "3dxml": [("networkx", "networkx"), ("lxml", "lxml")],
    "xaml": [("lxml", "lxml")],
    "dae": [("pycollada", "collada")],
    "zae": [("pycollada", "collada")],
    "ctm": [("openctm", "openctm")],
    "step": [("cascadio", "cascadio")],
    "stp": [("cascadio", "cascadio")],
}
EXTRAS = {"step": "step", "stp": "step"}  # every other optional format: "formats"


def missing_packages(kind: str) -> list[str]:
    """The pip names of the packages `kind` still needs (empty when it can be read)."""
    return [package for package, module in OPTIONAL_PACKAGES.get(kind, [])
            if importlib.util.find_spec(module) is None]


def refuse_unreadable(kind: str, spec: str, own_readers) -> None:
    """Refuse what no reader handles; let through the other formats trimesh has loaders for."""
    import trimesh
    from trimesh.exchange.load import mesh_loaders, path_formats

    faceless = {"xyz"} | set(path_formats())  # point clouds and 2D drawings
    if kind in ARCHIVES:
        raise ShadelabError(f"'.{kind}' is an archive: unpack it and open the mesh inside", spec)
    if kind in faceless:
        raise ShadelabError(f"'.{kind}' files hold points or 2D lines, not faces to shade", spec)
    missing = missing_packages(kind)
    if missing:
        names = " and ".join(missing)
        extra = EXTRAS.get(kind, "formats")
        raise ShadelabError(f"reading '.{kind}' files needs the Python package"
                            f"{'s' if len(missing) > 1 else ''} {names}, which trimesh reads "
                            f"them with: pip install 'shadelab[{extra}]' "
                            f"(or pip install {' '.join(missing)})", spec)
    readable = sorted((set(mesh_loaders) & set(trimesh.available_formats()) | set(own_readers))
                      - faceless - {"stl_ascii"})
    if kind not in readable:
        name = f"'.{kind}'" if kind else "a file without an extension"
        raise ShadelabError(f"{name} is not a mesh format shadelab reads "
                            f"(it reads: {', '.join(readable)})", spec)


def refuse_draco(spec: str) -> None:
    raise ShadelabError(f"uses {DRACO} (Draco-compressed geometry), which trimesh decodes only "
                        "with the `DracoPy` package: install it (pip install DracoPy)", spec)
