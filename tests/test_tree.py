"""The shape of the code: files of at most ~400 lines, function bodies of at most ~80 (Python
and OpenCL), and no import cycle between clshade's modules. An exception needs a reason,
written in REASONS."""

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MAX_FILE_LINES = 400
MAX_BODY_LINES = 80
REASONS: dict = {}          # "path" or "path:function" -> why it may be longer

SOURCES = sorted([*ROOT.glob("clshade/**/*.py"), *ROOT.glob("tests/**/*.py"), *ROOT.glob("benchmarks/*.py"),
                  *ROOT.glob("scenes_usd/*.py"), *ROOT.glob("clshade/opencl/cl/*.cl"), *ROOT.glob("clshade/opencl/cl/*.h")])


def rel(p: Path) -> str:
    return p.relative_to(ROOT).as_posix()


def python_bodies(text: str):
    """(name, lines of the body: docstring to end) of every function."""
    for f in ast.walk(ast.parse(text)):
        if isinstance(f, (ast.FunctionDef, ast.AsyncFunctionDef)):
            yield f.name, f.end_lineno - f.body[0].lineno + 1


def opencl_bodies(text: str):
    """(name, lines from the opening brace to the closing one) of every kernel and INLINE
    function, by matching braces."""
    for m in re.finditer(r"^(?:kernel |INLINE )[^;{]*?\b(\w+)\s*\([^;{]*\)\s*\{", text, re.M):
        depth, i = 0, m.end() - 1
        start_line = text.count("\n", 0, i)
        while True:
            depth += {"{": 1, "}": -1}.get(text[i], 0)
            i += 1
            if depth == 0:
                break
        yield m.group(1), text.count("\n", 0, i) - start_line + 1


def test_opencl_function_parser_counts_lines():
    text = "INLINE int f(int a)\n{\n    return a;\n}\nkernel void k(global int *x)\n{\n    if (1) { x[0] = 1; }\n}\n"
    assert list(opencl_bodies(text)) == [("f", 3), ("k", 3)]


def test_no_file_is_too_long():
    long = {rel(p): n for p in SOURCES if (n := len(p.read_text().splitlines())) > MAX_FILE_LINES}
    assert {k: v for k, v in long.items() if k not in REASONS} == {}


def test_no_function_is_too_long():
    long = {}
    for p in SOURCES:
        text = p.read_text()
        bodies = python_bodies(text) if p.suffix == ".py" else opencl_bodies(text)
        for name, n in bodies:
            key = f"{rel(p)}:{name}"
            if n > MAX_BODY_LINES and key not in REASONS:
                long[key] = n
    assert long == {}


def module_imports() -> dict:
    """clshade module -> the clshade modules it imports (anywhere in the file, lazily too)."""
    graph = {}
    for p in ROOT.glob("clshade/**/*.py"):
        parts = list(p.relative_to(ROOT).with_suffix("").parts)
        package = parts[:-1]
        if parts[-1] == "__init__":
            parts = parts[:-1]
        deps = set()
        for node in ast.walk(ast.parse(p.read_text())):
            if isinstance(node, ast.ImportFrom) and node.level:
                base = package[:len(package) - (node.level - 1)]
                if node.module:
                    deps.add(".".join(base + node.module.split(".")))
                else:
                    deps.update(".".join(base + [a.name]) for a in node.names)
            elif isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("clshade"):
                deps.add(node.module)
        graph[".".join(parts)] = deps
    return graph


def test_no_import_cycle():
    graph = module_imports()
    assert "clshade.opencl.renderer" in graph and "clshade.usd.loader" in graph
    state: dict = {}

    def visit(node, path):
        state[node] = "open"
        for dep in sorted(graph.get(node, ())):
            if dep not in graph:
                continue
            assert state.get(dep) != "open", " -> ".join(path + [dep])
            if dep not in state:
                visit(dep, path + [dep])
        state[node] = "done"

    for node in sorted(graph):
        if node not in state:
            visit(node, [node])
