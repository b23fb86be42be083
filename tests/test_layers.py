"""The package's layers, read from its import statements: each layer imports only the layers
below it, and no module imports itself back through others.

    app  ->  master, fmu, model          (the PHANToM application)
    fmu  ->  runtime (as files), model   (building the FMUs)
    master                               (a generic SSP master: no model, no FMU runtime, no app)
    runtime, model                       (bundled into the FMUs)
    naming, cache, outputs, compiler     (shared leaves)
"""

import ast
from pathlib import Path

import phantom_cosim

PACKAGE = Path(phantom_cosim.__file__).parent
ALLOWED = {  # layer -> the layers (and shared leaves) it may import
    "model": set(),
    "runtime": {"naming"},
    "fmu": {"model", "runtime", "cache", "compiler", "outputs", "naming", "__init__"},
    "master": {"naming", "cache", "outputs", "compiler"},
    "app": {"master", "fmu", "model", "naming", "cache", "outputs", "compiler", "__init__"},
    "naming": set(), "cache": {"outputs"}, "outputs": set(), "compiler": set(), "__init__": set(),
    "__main__": {"app"},
}


def module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" and len(parts) > 1 else parts)


def project_imports(path: Path) -> set[str]:
    """Every module of the project that ``path`` imports (relative imports resolved)."""
    name = module_name(path)
    package = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.level:
            base = package[:len(package) - node.level + 1]
            target = ".".join(base + ([node.module] if node.module else []))
            for alias in node.names:
                candidate = f"{target}.{alias.name}" if target else alias.name
                found.add(candidate if (PACKAGE / candidate.replace(".", "/")).with_suffix(".py").exists()
                          or (PACKAGE / candidate.replace(".", "/")).is_dir() else target)
        elif isinstance(node, (ast.Import, ast.ImportFrom)):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else [node.module]
            found |= {n.removeprefix("phantom_cosim.") for n in names if n and n.startswith("phantom_cosim.")}
    return {f for f in found if f}


MODULES = {module_name(p): project_imports(p) for p in PACKAGE.rglob("*.py")}


def test_each_layer_imports_only_the_layers_below_it():
    wrong = []
    for module, imports in MODULES.items():
        layer = module.split(".")[0]
        for imported in imports:
            target = imported.split(".")[0]
            if target != layer and target not in ALLOWED[layer]:
                wrong.append(f"{module} imports {imported}")
    assert wrong == []


def test_no_module_imports_itself_back():
    graph = {m: {i for i in imports if i in MODULES and i != m} for m, imports in MODULES.items()}
    # A package's __init__ importing its own submodules is its interface, not a circle.
    graph = {m: {i for i in targets if not m.startswith(i + ".") and not i.startswith(m + ".")}
             for m, targets in graph.items()}
    circles, state = [], {}

    def visit(module, path):
        state[module] = "open"
        for target in sorted(graph[module]):
            if state.get(target) == "open":
                circles.append(" -> ".join(path[path.index(target):] + [target]))
            elif target not in state:
                visit(target, path + [target])
        state[module] = "done"

    for module in sorted(graph):
        if module not in state:
            visit(module, [module])
    assert circles == []


def test_no_module_is_longer_than_400_lines():
    lengths = {module_name(p): len(p.read_text().splitlines()) for p in PACKAGE.rglob("*.py")}
    assert {m: n for m, n in lengths.items() if n > 400} == {}
