"""FMU builds write whole files or none (issue 19, item 12): two builds of one FMU into one
folder at once both succeed, and a rebuilt FMU replaces the old file by a rename instead of
being written into it (a build killed mid-write then leaves the old FMU, never a truncated
one). No temporary file is left in the folder."""
import os
import shutil
import subprocess
import sys
import zipfile

import pytest

from test_python_fmu_portability import SLAVE

#: an incompressible resource that makes writing the FMU take about a second, so that two
#: builds started together are sure to write at the same time
BULK_MB = 24


@pytest.fixture(scope="module")
def bulky_raw_fmu(tmp_path_factory):
    """A pythonfmu FMU (before the guard) carrying BULK_MB of random bytes."""
    if shutil.which("gcc") is None:
        pytest.skip("gcc not available")
    tmp = tmp_path_factory.mktemp("bulky")
    (tmp / "sine_slave.py").write_text(SLAVE)
    subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", "sine_slave.py", "-d",
                    "raw"], cwd=tmp, check=True, capture_output=True)
    raw = tmp / "raw" / "Sine.fmu"
    with zipfile.ZipFile(raw, "a") as z:
        z.writestr("resources/bulk.bin", os.urandom(BULK_MB << 20))
    return raw


def test_two_builds_of_one_fmu_into_one_folder_at_once_both_succeed(bulky_raw_fmu, tmp_path):
    """Before, both wrote ``Sine.fmu.part``: the second rename failed with "No such file or
    directory"."""
    out = tmp_path / "B"
    out.mkdir()
    code = ("import sys; from pathlib import Path; from floatdamp.harness.fmus.build import guard_fmu; "
            "guard_fmu(Path(sys.argv[1]), Path(sys.argv[2]))")
    procs = [subprocess.Popen([sys.executable, "-c", code, str(bulky_raw_fmu),
                               str(out / "Sine.fmu")], stderr=subprocess.PIPE, text=True)
             for _ in range(2)]
    errors = [p.communicate(timeout=300)[1] for p in procs]
    assert [p.returncode for p in procs] == [0, 0], errors
    assert sorted(os.listdir(out)) == ["Sine.fmu"]
    with zipfile.ZipFile(out / "Sine.fmu") as z:
        assert z.testzip() is None
        assert z.getinfo("resources/bulk.bin").file_size == BULK_MB << 20
        assert "binaries/linux64/Sine_pythonfmu.so" in z.namelist()


def test_a_rebuilt_native_fmu_replaces_the_file_instead_of_writing_into_it(tmp_path):
    """A reader that opened the FMU before a rebuild still reads the old bytes, complete;
    the path then holds a new, complete FMU. Before, the native build opened the FMU itself
    for writing: the reader saw it truncated and rewritten."""
    if shutil.which("gcc") is None:
        pytest.skip("gcc not available")
    from floatdamp.harness.fmus.native import build_native_fmu

    fmu = build_native_fmu("baseline", tmp_path)
    with open(fmu, "rb") as reader:
        before = reader.read()
        inode = os.fstat(reader.fileno()).st_ino
        assert build_native_fmu("baseline", tmp_path) == fmu
        reader.seek(0)
        assert reader.read() == before
    assert os.stat(fmu).st_ino != inode
    with zipfile.ZipFile(fmu) as z:
        assert z.testzip() is None
        assert "binaries/linux64/SemisubBaseline.so" in z.namelist()
    assert sorted(os.listdir(tmp_path)) == ["SemisubBaseline.fmu"]
