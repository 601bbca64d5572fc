"""Every source path and module README names exists (a renamed file must take README along)."""
import importlib
import importlib.util
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()
SPANS = re.findall(r"`([^`\n]+)`", README) + re.findall(r"```[a-z]*\n(.*?)```", README, re.S)
SOURCE = re.compile(r"(?<![\w./-])((?:[\w-]+/)*[\w-]+\.(?:py|c|h|toml|ipynb))\b")
MODULE = re.compile(r"(?<![\w./-])((?:floatdamp|harness)(?:\.\w+)+)")
# folders a path may be written relative to: the root, the FMU sources, the physics core
BASES = (ROOT, ROOT / "fmu_src", ROOT / "fmu_src" / "floatdamp")


def _named_sources():
    for span in SPANS:
        for path in SOURCE.findall(span):
            if not path.startswith("../"):
                yield path


def _resolves(dotted: str) -> bool:
    parts = dotted.split(".")
    for cut in range(len(parts), 0, -1):
        name = ".".join(parts[:cut])
        try:
            found = importlib.util.find_spec(name) is not None
        except ModuleNotFoundError:
            found = False
        if found:
            obj = importlib.import_module(name)
            for attr in parts[cut:]:
                if not hasattr(obj, attr):
                    return False
                obj = getattr(obj, attr)
            return True
    return False


def test_readme_names_source_files_that_exist():
    named = sorted(set(_named_sources()))
    assert len(named) > 10, "README names its sources; the pattern found too few"
    missing = [p for p in named if not any((b / p).exists() for b in BASES)
               # a bare name (the folder tree in "What is inside") lives somewhere below
               and not ("/" not in p and any(ROOT.glob(f"[!.]*/**/{p}")))]
    assert missing == []


def test_readme_names_modules_that_exist():
    named = sorted({m for span in SPANS for m in MODULE.findall(span)})
    assert len(named) > 3
    assert [m for m in named if not _resolves(m)] == []
