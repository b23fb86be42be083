"""The package's layers, read from its import statements: each layer imports only the layers
below it, and no module imports itself back through others.

    app  ->  master, fmu, model          (the PHANToM application)
    fmu  ->  runtime (as files), model   (building the FMUs)
    master                               (a generic SSP master: no model, no FMU runtime, no app)
    runtime, model                       (bundled into the FMUs)
    naming, cache, outputs, compiler     (shared leaves)

The C sources of the package are read the same way, from their ``#include "..."`` lines and the
functions one file calls that another defines: no circle, every header found, no file reaching the
headers of two FMI versions, and no file naming an FMI type without reaching an FMI header.
Which files must stay free of FMI and of Python is in C_LAYOUT, the one place that names folders.
"""

import ast
import re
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
# The folder-dependent rules of the C sources, as globs relative to the package (each must match a file).
C_LAYOUT = {
    # Files that reach no FMI header: the block interface, the blocks' C and what the shells share.
    "fmi_free": ["fmu/c/block.h", "fmu/c/blocks/*", "fmu/c/common/*", "master/*.c"],
    # Files that reach no file of the Python bridge: the Python-free FMUs' (both shells too) and the master's.
    "python_free": ["fmu/c/block.h", "fmu/c/blocks/*", "fmu/c/common/*", "fmu/c/fmi2/*", "fmu/c/fmi3/*",
                    "master/*.c"],
    "python_bridge": ["fmu/c/python_bridge/*"],
    # Headers written at build time next to the sources (fmu/native/equations.py and variables.py).
    "generated": ["phantom_equations.h", "variables.h"],
    # Circles of calls there today, each to be broken (the test fails once one is gone, to drop it here).
    "known_call_circles": [],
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


def circles(graph: dict[str, set[str]]) -> list[str]:
    """Every circle of ``graph`` (node -> the nodes it points to) found by one depth-first walk."""
    found, state = [], {}

    def visit(node, path):
        state[node] = "open"
        for target in sorted(graph[node]):
            if state.get(target) == "open":
                found.append(" -> ".join(path[path.index(target):] + [target]))
            elif target not in state:
                visit(target, path + [target])
        state[node] = "done"

    for node in sorted(graph):
        if node not in state:
            visit(node, [node])
    return found


def test_no_module_imports_itself_back():
    graph = {m: {i for i in imports if i in MODULES and i != m} for m, imports in MODULES.items()}
    # A package's __init__ importing its own submodules is its interface, not a circle.
    graph = {m: {i for i in targets if not m.startswith(i + ".") and not i.startswith(m + ".")}
             for m, targets in graph.items()}
    assert circles(graph) == []


def fmi_headers() -> Path:
    """The FMI 2.0 and 3.0 standard headers the FMUs are built with (as fmpy ships them)."""
    import fmpy

    return Path(fmpy.__file__).parent / "c-code"


C_FILES = sorted(p for p in PACKAGE.rglob("*") if p.suffix in (".c", ".h"))
FMI_VERSIONS = {path.name: path.name[3] for path in fmi_headers().glob("fmi[23]*.h")}  # name -> "2" or "3"


def c_name(path: Path) -> str:
    return path.relative_to(PACKAGE).as_posix()


def code_of(path: Path) -> str:
    """The C text without comments and string literals."""
    return re.sub(r'/\*.*?\*/|//[^\n]*|"(?:\\.|[^"\\\n])*"', " ", path.read_text(), flags=re.S)


def resolved_include(path: Path, header: str) -> str | None:
    """The package file ``#include "header"`` of ``path`` means: its folder's, else the one of that name
    (the FMUs' sources are compiled side by side); ``fmi:NAME`` or ``generated:NAME`` for those."""
    if (path.parent / header).is_file():
        return c_name(path.parent / header)
    matches = [p for p in C_FILES if p.name == header]
    if len(matches) == 1:
        return c_name(matches[0])
    if not matches and header in FMI_VERSIONS:
        return f"fmi:{header}"
    if not matches and header in C_LAYOUT["generated"]:
        return f"generated:{header}"
    return None


INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"', re.M)
INCLUDES = {c_name(p): {h: resolved_include(p, h) for h in INCLUDE.findall(p.read_text())} for p in C_FILES}


def reached(name: str) -> set[str]:
    """Every file ``name`` includes, directly or through the files it includes."""
    seen, todo = set(), [name]
    while todo:
        for target in INCLUDES.get(todo.pop(), {}).values():
            if target is not None and target not in seen:
                seen.add(target)
                todo.append(target)
    return seen


def matching(rule: str) -> set[str]:
    return {c_name(p) for pattern in C_LAYOUT[rule] for p in PACKAGE.glob(pattern) if p in C_FILES}


def test_every_c_include_is_found_once():
    """In the package (its folder's first), among the FMI headers, or among the generated ones."""
    assert [f"{name} includes {header}" for name, headers in INCLUDES.items()
            for header, target in headers.items() if target is None] == []


def test_no_c_file_includes_itself_back():
    graph = {name: {t for t in headers.values() if t in INCLUDES} for name, headers in INCLUDES.items()}
    assert circles(graph) == []


def test_no_c_file_calls_itself_back_through_others():
    """A .c file calls the functions another defines; a function defined in several files is an
    interface each implements for another FMU (the blocks' block_do_step), and the FMI entry points
    are called by the importer: neither is an arrow."""
    definition = re.compile(r"^(?!static\b)[A-Za-z_][\w \t*]*?\b([A-Za-z_]\w*)\s*\([^;{]*\)\s*\{", re.M)
    sources = {c_name(p): code_of(p) for p in C_FILES if p.suffix == ".c"}
    definers: dict[str, set[str]] = {}
    for name, code in sources.items():
        for function in definition.findall(code):
            definers.setdefault(function, set()).add(name)
    defined_in = {f: next(iter(files)) for f, files in definers.items()
                  if len(files) == 1 and not re.match(r"fmi[23][A-Z]", f)}
    graph = {name: {defined_in[f] for f in re.findall(r"\b([A-Za-z_]\w*)\s*\(", code)
                    if f in defined_in and defined_in[f] != name} for name, code in sources.items()}
    assert sorted(circles(graph)) == sorted(C_LAYOUT["known_call_circles"])


def test_no_c_file_reaches_the_headers_of_two_fmi_versions():
    """One FMI layer per version; the blocks and what the layers share reach neither."""
    both = {name: versions for name in INCLUDES
            if len(versions := {FMI_VERSIONS[t[4:]] for t in reached(name) if t.startswith("fmi:")}) > 1}
    assert both == {}


def test_a_c_file_that_reaches_no_fmi_header_names_no_fmi_type():
    """Such a file would compile only after another file's FMI include (types read from the headers)."""
    text = "\n".join(p.read_text() for p in fmi_headers().glob("fmi[23]*.h"))
    types = set(re.findall(r"\}\s*(fmi[23]\w+)\s*;", text)) | set(re.findall(r"typedef[^;{(]*\b(fmi[23]\w+)\s*;", text))
    assert {"fmi2Status", "fmi2Component", "fmi3Float64", "fmi3Instance"} <= types
    free = [name for name in INCLUDES if not any(t.startswith("fmi:") for t in reached(name))]
    named = {name: sorted(types & set(re.findall(r"\bfmi[23]\w+", code_of(PACKAGE / name)))) for name in free}
    assert {name: found for name, found in named.items() if found} == {}


def test_c_layout_names_files_that_exist():
    assert [f"{rule}: {pattern}" for rule in ("fmi_free", "python_free", "python_bridge") for pattern in C_LAYOUT[rule]
            if not any(p in C_FILES for p in PACKAGE.glob(pattern))] == []


def test_the_blocks_and_the_shared_c_reach_no_fmi_header():
    assert {name: sorted(t for t in reached(name) if t.startswith("fmi:"))
            for name in matching("fmi_free") if any(t.startswith("fmi:") for t in reached(name))} == {}


def test_the_python_free_c_reaches_no_file_of_the_python_bridge():
    bridge = matching("python_bridge")
    assert {name: sorted(reached(name) & bridge) for name in matching("python_free") if reached(name) & bridge} == {}
