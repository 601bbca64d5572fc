"""Every committed file that is generated, regenerated or checked in one place.

    python -m floatdamp.codegen           # rewrite what is stale
    python -m floatdamp.codegen --check   # exit 1 naming each stale file (run in the suite)

Targets: the equations of motion ``mechanics/_generated/eom_<config>.py`` (sympy derivation of
each damper network, :mod:`floatdamp.mechanics.codegen`), the ballast compensation's closed
form ``mechanics/_generated/ballast.py`` (:mod:`floatdamp.mechanics.ballast`), the platform's
hub and tower-base outputs and their linearisation ``mechanics/_generated/outputs.py``
(:mod:`floatdamp.mechanics.outputs`), the elastic catenary's reach and Jacobian
``mechanics/_generated/catenary.py`` and ``fmu_src/native/catenary_forms.h``
(:mod:`floatdamp.mechanics.catenary`), the rigid-body transformation between reference points
``mechanics/_generated/reference_point.py`` (:mod:`floatdamp.mechanics.reference_point`) and, in a source checkout, the README's FMU variable
table (:func:`floatdamp.engine.variables.markdown_table`, between the
``<!-- generated: ... -->`` markers). What the FMU builds generate (the native ``model.h``,
``modelDescription.xml``) is made at build time from the same tables and is not committed.
"""
from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

README = Path(__file__).resolve().parents[2] / "README.md"
NATIVE_DIR = Path(__file__).resolve().parents[1] / "native"


@dataclass(frozen=True)
class Target:
    """One generated text: the whole of ``path``, or the block between ``marker`` lines."""

    path: Path
    render: Callable[[], str]
    marker: str | None = None

    @property
    def label(self) -> str:
        return f"{self.path.name} ({self.marker})" if self.marker else str(self.path)

    def _bounds(self, text: str) -> tuple[int, int]:
        start, end = f"<!-- generated: {self.marker} -->\n", f"<!-- end generated: {self.marker} -->"
        i, j = text.find(start), text.find(end)
        if i < 0 or j < i:
            raise ValueError(f"{self.path} has no block {start.strip()} ... {end}")
        return i + len(start), j

    def current(self) -> str:
        text = self.path.read_text() if self.path.exists() else ""
        if self.marker is None:
            return text
        i, j = self._bounds(text)
        return text[i:j]

    def wanted(self) -> str:
        out = self.render()
        return out if out.endswith("\n") else out + "\n"

    def write(self) -> None:
        if self.marker is None:
            self.path.write_text(self.wanted())
            return
        text = self.path.read_text()
        i, j = self._bounds(text)
        self.path.write_text(text[:i] + self.wanted() + text[j:])


def _eom(config: str) -> str:
    from .mechanics import codegen
    from .mechanics.derive import derive

    return f"# source-hash: {codegen.source_hash()}\n" + codegen.render(derive(config))


def targets(readme: Path | None = README) -> list[Target]:
    from .engine.variables import markdown_table
    from .mechanics import codegen

    from .mechanics import ballast, catenary, outputs, reference_point

    out = [Target(codegen.GENERATED_DIR / f"eom_{c}.py", lambda c=c: _eom(c))
           for c in codegen.CONFIGS]
    out.append(Target(codegen.GENERATED_DIR / "ballast.py", ballast.render_python))
    out.append(Target(codegen.GENERATED_DIR / "outputs.py", outputs.render_python))
    out.append(Target(codegen.GENERATED_DIR / "catenary.py", catenary.render_python))
    out.append(Target(codegen.GENERATED_DIR / "reference_point.py",
                      reference_point.render_python))
    if NATIVE_DIR.is_dir():  # a source checkout
        out.append(Target(NATIVE_DIR / catenary.C_HEADER, catenary.render_c))
    if readme is not None and readme.exists():
        out.append(Target(readme, markdown_table, "fmu-variables"))
    return out


def stale(readme: Path | None = README) -> list[Target]:
    """The targets whose committed text is not what their source generates."""
    return [t for t in targets(readme) if t.current() != t.wanted()]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m floatdamp.codegen",
                                 description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true",
                    help="write nothing; exit 1 naming each stale generated file")
    args = ap.parse_args(argv)
    old = stale()
    for t in old:
        if args.check:
            print(f"stale: {t.label} (run python -m floatdamp.codegen)")
        else:
            t.write()
            print(f"wrote {t.label}")
    return 1 if args.check and old else 0


if __name__ == "__main__":
    raise SystemExit(main())
