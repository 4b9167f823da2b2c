"""The wings' boundaries (docs/architecture.md): data flows one way, scene -> usd | reference |
opencl -> commands, and each outside library stays in its wing.

- A module of a wing imports its own wing, the ground modules (errors, output, cachedir) and wings below
  it; never a wing beside it (usd, reference and opencl do not know each other) or above it.
- ``pxr`` is imported in usd/ only, ``pyopencl`` in opencl/ only; scene/ and reference/ use
  numpy and the standard library only.

``crossings`` returns every import that breaks a rule; the tree has none, and a crossing
injected into a copy of the import graph is found (so the test can fail).
"""

import ast
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RANK = {"scene": 0, "usd": 1, "reference": 1, "opencl": 1, "commands": 2}
GROUND = {"clshade.errors", "clshade.output", "clshade.cachedir"}   # below every wing: errors, files, caches
ONLY_IN = {"pxr": "usd", "pyopencl": "opencl"}          # an outside library and the one wing that uses it
NUMPY_ONLY = {"scene", "reference"}


def wing_of(module: str):
    """'clshade.opencl.stages' -> 'opencl'; None for the package's own top-level modules."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 and parts[1] in RANK else None


def imports(path: Path, module: str) -> set:
    """Every module that ``path`` imports, anywhere in it (lazily too), as absolute names."""
    package = module.split(".") if path.name == "__init__.py" else module.split(".")[:-1]
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[:len(package) - (node.level - 1)]
                full = ".".join(base + (node.module.split(".") if node.module else []))
                if node.module:
                    out.add(full)
                else:
                    out.update(f"{full}.{a.name}" for a in node.names)
            else:
                out.add(node.module)
    return out


def graph() -> dict:
    g = {}
    for p in (ROOT / "clshade").rglob("*.py"):
        parts = list(p.relative_to(ROOT).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        module = ".".join(parts)
        g[module] = imports(p, module)
    return g


def crossings(g: dict) -> list:
    """(module, imported, why) for every import that crosses a boundary."""
    stdlib = set(sys.stdlib_module_names) | {"__future__"}
    bad = []
    for module, deps in sorted(g.items()):
        wing = wing_of(module)
        for dep in sorted(deps):
            top = dep.split(".")[0]
            if top in ONLY_IN and wing != ONLY_IN[top]:
                bad.append((module, dep, f"{top} belongs to {ONLY_IN[top]}/ only"))
            elif wing in NUMPY_ONLY and top not in ("clshade", "numpy") and top not in stdlib:
                bad.append((module, dep, f"{wing}/ uses numpy and the standard library only"))
            if top != "clshade" or wing is None or dep in GROUND or dep == "clshade":
                continue
            other = wing_of(dep)
            if other is None:
                bad.append((module, dep, "a wing imports no top-level module but errors, output and cachedir"))
            elif other != wing and RANK[other] >= RANK[wing]:
                bad.append((module, dep, f"{wing}/ may not import {other}/ (beside or above it)"))
    return bad


def test_the_tree_crosses_no_boundary():
    g = graph()
    assert {"clshade.scene.buffers", "clshade.usd.loader", "clshade.reference.shading",
            "clshade.opencl.renderer", "clshade.commands.cli"} <= set(g)
    assert crossings(g) == []


def test_an_injected_crossing_is_found():
    for module, dep in (("clshade.reference.shading", "clshade.opencl.pack"),     # beside
                        ("clshade.scene.buffers", "clshade.usd.loader"),          # above
                        ("clshade.usd.lights", "clshade.commands.cli"),           # above
                        ("clshade.scene.lights", "pyopencl"),                     # a library
                        ("clshade.commands.cli", "pxr.Usd"),
                        ("clshade.reference.raster", "PIL.Image")):
        g = graph()
        g[module] = g[module] | {dep}
        found = [(m, d) for m, d, _ in crossings(g)]
        assert (module, dep) in found, (module, dep)


def test_each_wing_and_module_is_named_once():
    """At most a dozen modules directly in clshade/."""
    top = [p.name for p in (ROOT / "clshade").glob("*.py")]
    assert len(top) <= 12, top
