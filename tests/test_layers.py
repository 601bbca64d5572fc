"""The folder layout shows the architecture: imports point one way, with no cycle among the
harness modules, each part of the harness importing only the parts before it, nothing of the
harness imported by the physics core, and the harness installed inside floatdamp (no
top-level ``harness`` package)."""
import ast
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
HARNESS = "floatdamp.harness"
#: The harness's parts in the order its package docstring gives; each imports only earlier
#: ones (and the shared modules ``files`` and ``procs``).
PARTS = ("fmus", "evaluation", "design", "study", "system", "cli")
SHARED = ("files", "procs", "results")


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT / "harness").with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join([HARNESS, *parts])


def _imports(path: Path, package: str) -> set[str]:
    """Modules of ``package`` that the file imports anywhere (function-level and relative
    imports too); ``from P import name`` counts as P.name when that is a module."""
    here = _module_name(path) if path.is_relative_to(ROOT / "harness") else ""
    is_package = path.name == "__init__.py"
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = here.split(".")
                anchor = anchor if is_package else anchor[:-1]
                anchor = anchor[:len(anchor) - (node.level - 1)]
                base = ".".join(anchor + ([base] if base else []))
            if base == package or base.startswith(package + "."):
                out.add(base)
                out |= {f"{base}.{a.name}" for a in node.names if _is_module(f"{base}.{a.name}")}
        elif isinstance(node, ast.Import):
            out |= {a.name for a in node.names if a.name.startswith(package + ".")
                    or a.name == package}
    return out


def _is_module(dotted: str) -> bool:
    if not dotted.startswith(HARNESS + "."):
        return False
    rel = Path("harness", *dotted.split(".")[2:])
    return (ROOT / rel.with_suffix(".py")).is_file() or (ROOT / rel / "__init__.py").is_file()


def _harness_files():
    return sorted((ROOT / "harness").rglob("*.py"))


def _cycle(graph: dict) -> list[str] | None:
    state, stack = {}, []

    def visit(n):
        state[n] = 1
        stack.append(n)
        for m in sorted(graph.get(n, ())):
            if state.get(m) == 1:
                return stack[stack.index(m):] + [m]
            if m not in state:
                found = visit(m)
                if found:
                    return found
        stack.pop()
        state[n] = 2
        return None

    for n in sorted(graph):
        if n not in state:
            found = visit(n)
            if found:
                return found
    return None


def test_the_harness_modules_import_without_cycles():
    graph = {}
    for p in _harness_files():
        name = _module_name(p)
        # a package's own __init__ is imported with any of its modules: not an edge
        graph[name] = {m for m in _imports(p, HARNESS)
                       if m != name and not name.startswith(m + ".") and _is_module(m)}
    assert len(graph) > 30
    assert _cycle(graph) is None, " -> ".join(_cycle(graph))


def test_each_part_of_the_harness_imports_only_the_parts_before_it():
    bad = []
    for p in _harness_files():
        parts = _module_name(p).split(".")
        if len(parts) < 4 or parts[2] not in PARTS:
            continue
        mine = PARTS.index(parts[2])
        for m in _imports(p, HARNESS):
            other = m.split(".")[2] if m.count(".") >= 2 else None
            if other in PARTS and PARTS.index(other) > mine:
                bad.append(f"{p.relative_to(ROOT)} imports {m}")
    assert bad == []


def test_the_physics_core_never_imports_the_harness():
    core = ROOT / "fmu_src" / "floatdamp"
    users = [str(p.relative_to(ROOT)) for p in core.rglob("*.py")
             if _imports(p, HARNESS) or _imports(p, "harness")]
    assert users == []


def test_the_harness_is_installed_inside_floatdamp():
    """No top-level ``harness`` package: every installed package and the console script are
    floatdamp's."""
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())
    packages = project["tool"]["setuptools"]["packages"]
    assert packages and all(p == "floatdamp" or p.startswith("floatdamp.") for p in packages)
    assert set(project["tool"]["setuptools"]["package-dir"]) == {"floatdamp",
                                                                 "floatdamp.harness"}
    # every folder of harness/ with modules is a package that is installed
    folders = {_module_name(p) for p in (ROOT / "harness").rglob("__init__.py")}
    assert folders == {p for p in packages if p.startswith(HARNESS)}
    assert project["project"]["scripts"]["floatdamp"].startswith(HARNESS + ".cli:")


def test_no_product_code_imports_the_python_reference():
    """The Python reference of the engine (tests/python_reference) is the tests' independent
    check: neither the physics core, the harness, the FMU sources nor the examples import
    it, so every product path steps the one engine in C."""
    product = [*(ROOT / "fmu_src").rglob("*.py"), *(ROOT / "harness").rglob("*.py"),
               *(ROOT / "examples").rglob("*.py")]
    assert len(product) > 100
    users = [str(p.relative_to(ROOT)) for p in product if _imports(p, "python_reference")]
    assert users == []
    # and what it implements is not in the package: no time stepping module of its own
    core = ROOT / "fmu_src" / "floatdamp"
    assert not (core / "engine" / "cosim.py").exists()
    assert not (core / "dynamics" / "simulate.py").exists()
