"""Generated files stay generated (floatdamp.codegen): the committed equations of motion and
the README's variable table are what their sources give, and a stale one is named."""
import subprocess
import sys

from floatdamp import codegen


def test_every_generated_file_is_current():
    """``python -m floatdamp.codegen --check`` re-derives the equations with sympy and
    renders the variable table: nothing may differ from what is committed."""
    proc = subprocess.run([sys.executable, "-m", "floatdamp.codegen", "--check"],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "stale" not in proc.stdout


def test_a_stale_readme_table_is_named_and_rewritten(tmp_path):
    readme = tmp_path / "README.md"
    text = codegen.README.read_text()
    row = "| `wave_seed` |"
    assert row in text
    readme.write_text(text.replace(row, "| `wave_seed_old` |"))
    (block,) = [t for t in codegen.targets(readme) if t.marker]
    assert block.label == "README.md (fmu-variables)"
    assert block.current() != block.wanted()
    block.write()
    assert readme.read_text() == text  # only the block changed back


def test_a_stale_equation_module_is_named(tmp_path):
    target = next(t for t in codegen.targets(None) if t.path.name == "eom_baseline.py")
    copy = codegen.Target(tmp_path / "eom_baseline.py", target.render)
    copy.path.write_text(target.current().replace("def mass_matrix", "def mass_matrix_old"))
    assert copy.current() != copy.wanted()
    copy.write()
    assert copy.current() == target.current()
