"""The architecture, checked on the source: no module reads another module's private
names, no two modules import each other (directly or round a cycle), and every import
points down the layers

    kernels <- framework <- library, locomotion <- diagrams <- solvers <- sweeps <- viz <- cli

Every import counts, also those inside functions: a deferred import is still a
dependency. The sources are parsed with :mod:`ast`, never imported.
"""
from __future__ import annotations

import ast
from dataclasses import dataclass, field
from pathlib import Path

import networkx as nx
import pytest

ROOT = Path(__file__).resolve().parents[1]
#: the repo's folders and the packages they install as (pyproject.toml's package-dir)
PACKAGES = {"gaitflow": "gaitflow", "blocks": "gaitflow.blocks", "diagrams": "gaitflow.diagrams",
            "solvers": "gaitflow.solvers", "sweeps": "gaitflow.sweeps", "viz": "gaitflow.viz"}

#: (module prefix, layer): a module may import only from its own layer or one below.
#: library and locomotion share a layer, but the generic library knows nothing of legs
#: (see test_library_does_not_import_locomotion).
LAYERS = [
    ("gaitflow.blocks.kernels", 0),
    ("gaitflow.blocks.framework", 1),
    ("gaitflow.blocks.library", 2),
    ("gaitflow.blocks.locomotion", 2),
    ("gaitflow.blocks", 2),
    ("gaitflow.diagrams", 3),
    ("gaitflow.solvers", 4),
    ("gaitflow.sweeps", 5),
    ("gaitflow.viz", 6),
    ("gaitflow.cli", 7),
    ("gaitflow", 8),   # the package itself: __init__ and __main__
]


@dataclass
class Module:
    name: str
    path: Path
    is_package: bool
    tree: ast.Module
    #: (line, imported module, imported name or None)
    imports: list = field(default_factory=list)


def _module_name(path: Path) -> tuple[str, bool]:
    rel = path.relative_to(ROOT)
    parts = [PACKAGES[rel.parts[0]], *rel.parts[1:]]
    parts[-1] = parts[-1][:-3]
    is_package = parts[-1] == "__init__"
    if is_package:
        parts.pop()
    return ".".join(parts), is_package


def _collect() -> dict[str, Module]:
    modules = {}
    for folder in PACKAGES:
        for path in sorted((ROOT / folder).rglob("*.py")):
            name, is_package = _module_name(path)
            modules[name] = Module(name, path, is_package, ast.parse(path.read_text(), str(path)))
    for mod in modules.values():
        package = mod.name if mod.is_package else mod.name.rpartition(".")[0]
        for node in ast.walk(mod.tree):
            if isinstance(node, ast.Import):
                mod.imports += [(node.lineno, a.name, None) for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    up = package.split(".")[: len(package.split(".")) - node.level + 1]
                    base = ".".join(up + ([base] if base else []))
                for a in node.names:
                    sub = f"{base}.{a.name}"
                    if sub in modules:     # `from package import module`
                        mod.imports.append((node.lineno, sub, None))
                    else:
                        mod.imports.append((node.lineno, base, a.name))
    return modules


MODULES = _collect()


def _where(mod: Module, line: int) -> str:
    return f"{mod.path.relative_to(ROOT)}:{line}"


def _private(name: str) -> bool:
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


def _owner(name: str) -> str:
    """The gaitflow module that ``name`` (a dotted import target) lives in."""
    while name and name not in MODULES:
        name = name.rpartition(".")[0]
    return name


def _layer(name: str) -> int:
    return next(layer for prefix, layer in LAYERS if name == prefix or name.startswith(prefix + "."))


def _gaitflow_edges():
    """(importer, imported module, line) for every import of a gaitflow module."""
    for mod in MODULES.values():
        for line, target, _name in mod.imports:
            owner = _owner(target)
            if owner and owner != mod.name:
                yield mod, owner, line


# ---------------------------------------------------------------- private names

#: the public API of namedtuples, whose names start with an underscore
_NAMEDTUPLE_API = {"_replace", "_asdict", "_fields", "_field_defaults", "_make"}


def _class_private_attributes(mod: Module) -> set[str]:
    """The private attributes a module's classes define: ``self._x = ...`` in a
    method, and ``_x`` bound in a class body (methods, class variables)."""
    out = set()
    for cls in (n for n in ast.walk(mod.tree) if isinstance(n, ast.ClassDef)):
        for node in ast.walk(cls):
            if isinstance(node, ast.Attribute) and isinstance(node.ctx, ast.Store) and _private(node.attr):
                out.add(node.attr)
        for stmt in cls.body:
            if isinstance(stmt, (ast.FunctionDef, ast.AsyncFunctionDef)) and _private(stmt.name):
                out.add(stmt.name)
            targets = stmt.targets if isinstance(stmt, ast.Assign) else [getattr(stmt, "target", None)]
            out |= {t.id for t in targets if isinstance(t, ast.Name) and _private(t.id)}
    return out


def _module_aliases(mod: Module) -> dict[str, str]:
    """{local name: gaitflow module} for ``import gaitflow.x as m`` and ``from gaitflow import x``."""
    out = {}
    for node in ast.walk(mod.tree):
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            for a in node.names:
                full = a.name if isinstance(node, ast.Import) else f"{node.module}.{a.name}"
                if full in MODULES and (a.asname or isinstance(node, ast.ImportFrom)):
                    out[a.asname or a.name] = full
    return out


def private_name_uses() -> list[str]:
    """Every read of another module's private name, as ``file:line: what``."""
    defined = {name: _class_private_attributes(mod) for name, mod in MODULES.items()}
    anyone = set().union(*defined.values())
    found = []
    for mod in MODULES.values():
        for line, target, name in mod.imports:
            owner = _owner(target)
            if owner and owner != mod.name and name is not None and _private(name):
                found.append(f"{_where(mod, line)}: imports {name} from {target}")
            elif owner and owner != mod.name and _private(target.rpartition(".")[2]):
                found.append(f"{_where(mod, line)}: imports the private module {target}")
        aliases = _module_aliases(mod)
        own = defined[mod.name]
        for node in ast.walk(mod.tree):
            if not (isinstance(node, ast.Attribute) and _private(node.attr)) or node.attr in _NAMEDTUPLE_API:
                continue
            value = node.value
            if isinstance(value, ast.Name) and value.id in aliases:
                found.append(f"{_where(mod, node.lineno)}: reads {aliases[value.id]}.{node.attr}")
            elif isinstance(value, ast.Name) and value.id in ("self", "cls"):
                continue
            elif node.attr in anyone and node.attr not in own:
                found.append(f"{_where(mod, node.lineno)}: reads .{node.attr}, private to a class of "
                             + ", ".join(n for n, attrs in defined.items() if node.attr in attrs))
    return found


def test_no_module_reads_another_modules_private_names():
    found = private_name_uses()
    assert not found, "private names used across modules (make them public or move them):\n" + "\n".join(found)


# ---------------------------------------------------------------- cycles

def import_graph() -> nx.DiGraph:
    graph = nx.DiGraph()
    graph.add_nodes_from(MODULES)
    for mod, owner, line in _gaitflow_edges():
        # a module imported through its package runs the package's __init__ first,
        # but that is the package's own edge: the import is of the module
        graph.add_edge(mod.name, owner, line=_where(mod, line))
    return graph


def test_no_import_cycles():
    graph = import_graph()
    cycles = [c for c in nx.strongly_connected_components(graph) if len(c) > 1]
    lines = []
    for c in cycles:
        cycle = nx.find_cycle(graph.subgraph(c))
        lines.append(" -> ".join(f"{a} ({graph.edges[a, b]['line']})" for a, b in cycle) + f" -> {cycle[0][0]}")
    assert not cycles, "import cycles:\n" + "\n".join(lines)


# ---------------------------------------------------------------- layers

def upward_imports() -> list[str]:
    found = []
    for mod, owner, line in _gaitflow_edges():
        if _layer(owner) > _layer(mod.name):
            found.append(f"{_where(mod, line)}: {mod.name} (layer {_layer(mod.name)}) imports "
                         f"{owner} (layer {_layer(owner)})")
    return found


def test_imports_point_down_the_layers():
    found = upward_imports()
    assert not found, "imports against the layers (module docstring):\n" + "\n".join(found)


def test_kernels_import_nothing_of_gaitflow_above_them():
    found = [f"{_where(mod, line)}: {owner}" for mod, owner, line in _gaitflow_edges()
             if mod.name.startswith("gaitflow.blocks.kernels") and not owner.startswith("gaitflow.blocks.kernels")]
    assert not found, "the kernels are framework-free, yet:\n" + "\n".join(found)


def test_library_does_not_import_locomotion():
    found = [f"{_where(mod, line)}: {owner}" for mod, owner, line in _gaitflow_edges()
             if mod.name.startswith("gaitflow.blocks.library") and owner.startswith("gaitflow.blocks.locomotion")]
    assert not found, "the generic library knows nothing of legs, yet:\n" + "\n".join(found)


# ---------------------------------------------------------------- the checks themselves

def _checked(tmp_path, files: dict[str, str]):
    """Run the collectors over a made-up tree ``files`` instead of the repo."""
    global ROOT, MODULES
    saved = ROOT, MODULES
    for rel, text in files.items():
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / rel).write_text(text)
    try:
        ROOT = tmp_path
        for folder in PACKAGES:
            (tmp_path / folder).mkdir(exist_ok=True)
        MODULES = _collect()
        return private_name_uses(), import_graph(), upward_imports()
    finally:
        ROOT, MODULES = saved


@pytest.mark.parametrize("source", [
    "from gaitflow.blocks.kernels.a import _helper\n",
    "def f():\n    from gaitflow.blocks.kernels.a import _helper\n",
    "from ..kernels.a import _helper\n",
    "import gaitflow.blocks.kernels.a as a\nx = a._helper\n",
    "from gaitflow.blocks.kernels import a\nx = a._helper\n",
    "def f(s):\n    return s._secret\n",
])
def test_a_private_read_is_found(tmp_path, source):
    private, _, _ = _checked(tmp_path, {
        "blocks/kernels/a.py": "def _helper(): pass\nclass State:\n    def __init__(self):\n        self._secret = 1\n",
        "blocks/framework/b.py": source})
    assert len(private) == 1 and private[0].startswith("blocks/framework/b.py:"), private


def test_own_private_names_and_namedtuple_api_are_not_found(tmp_path):
    private, _, _ = _checked(tmp_path, {
        "blocks/kernels/a.py": ("class State:\n    def __init__(self):\n        self._secret = 1\n"
                                "    def same(self, other):\n        return other._secret\n"
                                "def f(u):\n    return u._replace(x=1)\n")})
    assert private == []


def test_a_cycle_through_a_deferred_import_is_found(tmp_path):
    _, graph, _ = _checked(tmp_path, {
        "solvers/a.py": "from gaitflow.solvers import b\n",
        "solvers/b.py": "def f():\n    import gaitflow.solvers.a\n"})
    assert {"gaitflow.solvers.a", "gaitflow.solvers.b"} in [c for c in nx.strongly_connected_components(graph)]


def test_an_upward_import_is_found(tmp_path):
    _, _, up = _checked(tmp_path, {
        "blocks/kernels/a.py": "def f():\n    from gaitflow.blocks.framework.errors import GaitflowError\n",
        "blocks/framework/errors.py": "class GaitflowError(Exception): pass\n",
        "solvers/s.py": "from gaitflow.viz import plots\n",
        "viz/plots.py": ""})
    assert [u.split(":")[0] for u in up] == ["blocks/kernels/a.py", "solvers/s.py"], up


# ---------------------------------------------------------------- the tests' own layout

def test_test_folders_mirror_the_source():
    """tests/<folder> is the source folder of that name (tests/cli: gaitflow/cli); whole
    diagrams live in tests/evals, the fuzz campaign in tests/fuzz. A test file is a test of
    the code beside its mirror."""
    tests = Path(__file__).resolve().parent
    stray = []
    for path in sorted(tests.rglob("test_*.py")):
        rel = path.parent.relative_to(tests)
        if rel.parts[:1] in (("evals",), ("fuzz",)) or rel == Path("."):
            continue
        source = ROOT / ("gaitflow" if rel.parts[0] == "cli" else "") / rel
        if not source.is_dir():
            stray.append(str(path.relative_to(tests)))
    assert not stray, f"test files with no source folder to mirror: {stray}"
