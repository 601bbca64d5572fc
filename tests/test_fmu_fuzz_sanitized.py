"""The random-session fuzz of tests/test_fmu_fuzz.py on the native FMUs rebuilt with
AddressSanitizer and UBSan (a module of its own, so that a parallel run can place it beside
the others)."""
import os
import shutil
import subprocess
import zipfile

import pytest

from test_fmu_fuzz import SESSIONS, _assert_clean, _run_batches

def _sanitizer_runtime():
    """Path of gcc's ASan runtime if gcc builds with -fsanitize=address,undefined."""
    if shutil.which("gcc") is None:
        return None
    probe = subprocess.run(["gcc", "-fsanitize=address,undefined", "-x", "c", "-", "-o",
                            os.devnull], input="int main(void){return 0;}", text=True,
                           capture_output=True)
    if probe.returncode != 0:
        return None
    lib = subprocess.run(["gcc", "-print-file-name=libasan.so"], capture_output=True,
                         text=True).stdout.strip()
    return lib if os.path.isabs(lib) and os.path.exists(lib) else None


SANITIZE = ["-std=c99", "-O1", "-g", "-fPIC", "-shared", "-fno-omit-frame-pointer",
            "-fsanitize=address,undefined", "-fno-sanitize-recover=all"]


def test_sanitized_native_fmus_survive_random_sessions(native_dir, tmp_path):
    runtime = _sanitizer_runtime()
    if runtime is None:
        pytest.skip("gcc without AddressSanitizer/UBSan")
    from floatdamp.harness.fmus.native import LDLIBS, fmi_headers_dir

    fmus, builds = [], []
    for fmu in sorted(native_dir.glob("Semisub*.fmu")):  # the three compile side by side
        name = fmu.stem
        root = tmp_path / name
        with zipfile.ZipFile(fmu) as z:
            z.extractall(root)
        so = root / "binaries" / "linux64" / f"{name}.so"
        builds.append((name, root, subprocess.Popen(
            ["gcc", *SANITIZE, f"-I{root / 'sources'}", f"-I{fmi_headers_dir()}",
             *map(str, sorted((root / "sources").glob("*.c"))), "-o", str(so), *LDLIBS])))
    for name, root, proc in builds:
        assert proc.wait() == 0, f"sanitized build of {name} failed"
        out = tmp_path / f"{name}.fmu"
        with zipfile.ZipFile(out, "w") as z:
            for path in sorted(root.rglob("*")):
                if path.is_file():
                    z.write(path, path.relative_to(root).as_posix())
        fmus.append(out)
    env = dict(os.environ, LD_PRELOAD=runtime,
               ASAN_OPTIONS="detect_leaks=0:abort_on_error=1:halt_on_error=1",
               UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1")
    _assert_clean(_run_batches(fmus, SESSIONS, env=env), SESSIONS)
