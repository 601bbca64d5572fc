"""Windows binaries of the native FMUs: ``binaries/win64/<ModelIdentifier>.dll`` (FMI 3.0:
``binaries/x86_64-windows/``), cross-built from an FMU's own ``sources/`` with mingw-w64
(Debian: ``gcc-mingw-w64-x86-64``).

The DLL is built like the linux64 binary (C99, -O2, every warning an error) with libgcc
linked statically, so it imports Windows system DLLs only: ``KERNEL32.dll`` and
``msvcrt.dll`` (checked with ``x86_64-w64-mingw32-objdump -p``). Only the FMI functions
(fmi2* or fmi3*) are exported (the FMI headers mark them ``__declspec(dllexport)``, and a DLL with such
symbols exports nothing else). MoorDyn (``mooring_model = 2``) is not available in it
(``moordyn_runtime.c``: no MoorDyn DLL exists for Windows); everything else is the linux64
model, step for step (tests/test_win64.py runs both under the same C host, the DLL under
wine64).

:func:`pe_exports` reads a PE image's machine and exported names in pure Python, for the
tests.
"""
from __future__ import annotations

import functools
import shutil
import struct
import subprocess
from pathlib import Path

#: the cross compiler's name (Debian's gcc-mingw-w64-x86-64)
MINGW_GCC = "x86_64-w64-mingw32-gcc"
#: as floatdamp.harness.fmus.native.CFLAGS, less what a PE DLL has no use for (-fPIC, -fvisibility)
CFLAGS = ["-std=c99", "-O2", "-shared", "-Wall", "-Wextra", "-Werror"]
#: libgcc inside the DLL: no libgcc_s_seh-1.dll to ship
LDFLAGS = ["-static-libgcc"]
#: IMAGE_FILE_MACHINE_AMD64, the machine of a win64 image
MACHINE_AMD64 = 0x8664
_PE32_PLUS = 0x20B  # optional header magic of a 64-bit image


def mingw_compiler() -> str | None:
    """The path of ``x86_64-w64-mingw32-gcc``, or None when it is not installed."""
    return shutil.which(MINGW_GCC)


@functools.lru_cache(maxsize=1)
def _mingw_version() -> str:
    gcc = mingw_compiler()
    if gcc is None:
        return "none"
    proc = subprocess.run([gcc, "--version"], capture_output=True, text=True)
    return proc.stdout.splitlines()[0] if proc.stdout else "unknown"


def compiler_key() -> list[str]:
    """What a win64 binary depends on beyond its sources (for floatdamp.harness.fmus.fmu_cache keys): the
    cross compiler's version ("none" without one) and the flags."""
    return ["win64", _mingw_version(), " ".join(CFLAGS + LDFLAGS)]


def build_win64_binary(sources_dir: Path, name: str, out_dll: Path) -> None:
    """Compile every ``*.c`` of ``sources_dir`` (an FMU's ``sources/``: the C files, the
    generated ``model.h`` and the FMI headers) into the DLL ``out_dll`` of model ``name``.
    Imports KERNEL32.dll and msvcrt.dll only. Raises RuntimeError, with the compiler's
    messages, when the cross compiler is missing or the build fails."""
    gcc = mingw_compiler()
    if gcc is None:
        raise RuntimeError(f"{MINGW_GCC} not found: install mingw-w64 "
                           "(Debian: apt-get install gcc-mingw-w64-x86-64)")
    sources_dir = Path(sources_dir)
    c_files = sorted(sources_dir.glob("*.c"))
    if not c_files:
        raise RuntimeError(f"no C files in {sources_dir}")
    out_dll = Path(out_dll)
    out_dll.parent.mkdir(parents=True, exist_ok=True)
    cmd = [gcc, *CFLAGS, f"-I{sources_dir}", *map(str, c_files), "-o", str(out_dll), *LDFLAGS]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        out_dll.unlink(missing_ok=True)
        raise RuntimeError(f"{MINGW_GCC} failed for {name}:\n{proc.stderr[-4000:]}")


def pe_exports(dll: Path) -> tuple[int, set[str]]:
    """(machine, exported names) of the PE32+ image ``dll``: the COFF header's machine
    (0x8664 for x86-64) and the names of its export table (empty without one). Raises
    ValueError when the file is not a PE32+ image or its export table is malformed."""
    data = Path(dll).read_bytes()

    def u16(off):
        return struct.unpack_from("<H", data, off)[0]

    def u32(off):
        return struct.unpack_from("<I", data, off)[0]

    try:
        if data[:2] != b"MZ":
            raise ValueError("no MZ header")
        pe = u32(0x3C)
        if data[pe:pe + 4] != b"PE\0\0":
            raise ValueError("no PE signature")
        machine, n_sections = u16(pe + 4), u16(pe + 6)
        opt_size = u16(pe + 20)
        opt = pe + 24
        if u16(opt) != _PE32_PLUS:
            raise ValueError(f"optional header magic {u16(opt):#x}, not PE32+ (0x20b)")
        n_dirs = u32(opt + 108)
        if n_dirs == 0:
            return machine, set()
        export_rva = u32(opt + 112)  # data directory 0: the export table
        sections = [struct.unpack_from("<IIII", data, opt + opt_size + 40 * i + 8)
                    for i in range(n_sections)]  # VirtualSize, VirtualAddress, raw size, raw

        def offset(rva):
            for vsize, vaddr, raw_size, raw in sections:
                if vaddr <= rva < vaddr + max(vsize, raw_size):
                    return raw + rva - vaddr
            raise ValueError(f"RVA {rva:#x} in no section")

        def c_string(rva):
            start = offset(rva)
            end = data.index(b"\0", start)
            return data[start:end].decode("ascii")

        if export_rva == 0:
            return machine, set()
        exp = offset(export_rva)
        n_names, names_rva = u32(exp + 24), u32(exp + 32)
        names_at = offset(names_rva) if n_names else 0
        return machine, {c_string(u32(names_at + 4 * i)) for i in range(n_names)}
    except (struct.error, IndexError, UnicodeDecodeError) as err:
        raise ValueError(f"{dll}: not a readable PE image ({err})") from None
    except ValueError as err:
        raise ValueError(f"{dll}: {err}") from None
