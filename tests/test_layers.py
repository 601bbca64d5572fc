"""The folder layout shows the architecture: imports point one way, with no cycle among the
harness modules and nothing of the harness imported by the physics core."""
import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _imports(path: Path, package: str) -> set[str]:
    """Modules of ``package`` that the file imports anywhere (function-level imports too)."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module:
            if node.module == package:
                out |= {f"{package}.{a.name}" for a in node.names}
            elif node.module.startswith(package + "."):
                out.add(node.module)
        elif isinstance(node, ast.Import):
            out |= {a.name for a in node.names if a.name.startswith(package + ".")}
    return out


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
    graph = {f"harness.{p.stem}": {m for m in _imports(p, "harness") if m != f"harness.{p.stem}"}
             for p in (ROOT / "harness").glob("*.py") if p.stem != "__init__"}
    assert len(graph) > 20
    assert _cycle(graph) is None, " -> ".join(_cycle(graph))


def test_the_physics_core_never_imports_the_harness():
    core = ROOT / "fmu_src" / "floatdamp"
    users = [str(p.relative_to(ROOT)) for p in core.rglob("*.py") if _imports(p, "harness")]
    assert users == []
