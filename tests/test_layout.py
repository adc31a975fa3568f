"""The package's architecture, as its imports show it: layers that only look down, no cycles."""
import ast
import os

from conftest import REPO

ROOT = os.path.join(REPO, "envbake")
FOUNDATION = {"errors", "config", "threads", "_version"}
# what each group may import (besides itself and the foundation modules)
ALLOWED = {
    "sphere": set(),
    "lighting": {"sphere"},
    "io": set(),
    "environment": {"sphere", "lighting"},
    "pipeline": {"sphere", "lighting", "io", "environment"},
    "audit": {"sphere", "lighting", "io", "pipeline"},
    "render": {"sphere", "lighting", "io", "pipeline"},
    "api": {"pipeline", "audit", "render", "environment"},
}


def _modules():
    for folder, _, files in os.walk(ROOT):
        for name in files:
            if name.endswith(".py"):
                rel = os.path.relpath(os.path.join(folder, name), ROOT)[:-3].split(os.sep)
                yield ".".join(p for p in rel if p != "__init__") or "", os.path.join(folder, name)


def _imports(module, path):
    """Every envbake module `module` imports, at any depth of its code."""
    package = module.split(".") if os.path.basename(path) == "__init__.py" else module.split(".")[:-1]
    out = set()
    for node in ast.walk(ast.parse(open(path).read())):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[:len(package) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            elif node.module and node.module.startswith("envbake."):
                target = node.module[len("envbake."):]
            else:
                continue
            names = [a.name for a in node.names]
            for n in names:           # `from . import x` names modules
                full = f"{target}.{n}" if target else n
                out.add(full if os.path.exists(os.path.join(ROOT, *full.split("."))) or
                        os.path.exists(os.path.join(ROOT, *full.split(".")) + ".py") else target)
    return {t for t in out if t}


def _group(module):
    top = module.split(".")[0]
    return "foundation" if top in FOUNDATION else top


def test_layers_only_import_downwards():
    bad = []
    for module, path in _modules():
        group = _group(module)
        if module == "" or group == "foundation" and not _imports(module, path):
            continue
        for target in _imports(module, path):
            tg = _group(target)
            if tg in ("foundation", group):
                continue
            if group == "foundation" or tg not in ALLOWED.get(group, set()):
                bad.append(f"{module} imports {target}")
    assert not bad, bad


def test_no_import_cycles():
    graph = {m: {t for t in _imports(m, p)} for m, p in _modules() if m}
    state = {}

    def visit(m, stack):
        if state.get(m) == 1:
            raise AssertionError("import cycle: " + " -> ".join(stack + [m]))
        if state.get(m) == 2:
            return
        state[m] = 1
        for t in graph.get(m, ()):
            if t in graph:
                visit(t, stack + [m])
        state[m] = 2

    for m in graph:
        visit(m, [])
