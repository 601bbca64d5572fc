"""Files written whole or not at all, by any number of processes at once.

Every output goes first to a temporary file with a unique name in the target's own folder
(so the final rename stays on one file system), then replaces the target with
:func:`os.replace`, which is atomic on POSIX and Windows: a reader sees the old file or the
new one, never a part, and a process killed mid-write leaves the old file (or none) plus at
most its own temporary, never a truncated target. Two writers of one target both succeed;
the last rename wins.
"""
from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path

#: how temporary files are named: ``.<target name>.<random>.part`` (hidden, unique)
PART_SUFFIX = ".part"


@contextlib.contextmanager
def atomic_path(target):
    """Yield a unique temporary path next to ``target`` to write; on a normal exit it
    replaces ``target`` atomically, on an exception it is removed and ``target`` is left
    as it was."""
    target = Path(target)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=PART_SUFFIX,
                               dir=target.parent)
    os.close(fd)
    tmp = Path(tmp)
    try:
        yield tmp
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; outputs get the usual mode
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise


def write_bytes(target, data: bytes) -> Path:
    """Write ``data`` to ``target`` atomically (see the module docstring)."""
    with atomic_path(target) as tmp:
        tmp.write_bytes(data)
    return Path(target)


def write_text(target, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``target`` atomically."""
    return write_bytes(target, text.encode("utf-8"))


def write_csv_columns(field: str, target, columns: dict) -> Path:
    """Columns of equal length (``{header: values}``) as CSV (``%.10g``), atomically; a path
    that cannot be written is refused as ``field`` (FloatdampInputError)."""
    import numpy as np

    from floatdamp.errors import FloatdampInputError

    target = Path(target)
    data = np.column_stack(list(columns.values()))
    try:
        with atomic_path(target) as tmp:
            np.savetxt(tmp, data, delimiter=",", header=",".join(columns), comments="",
                       fmt="%.10g")
    except OSError as exc:
        raise FloatdampInputError(field, str(target), "a writable file path "
                                  f"({exc.strerror or exc})") from None
    return target


def write_text_in(field: str, folder, target, text: str) -> Path:
    """``text`` and a newline into ``target`` atomically, ``folder`` created first if missing
    (and removed again if the write fails); a folder that cannot be written is refused as
    ``field`` (FloatdampInputError)."""
    import shutil

    from floatdamp.errors import FloatdampInputError

    folder = Path(folder)
    created = not folder.exists()
    try:
        folder.mkdir(parents=True, exist_ok=True)
        return write_text(target, text + "\n")
    except OSError as exc:
        if created:
            shutil.rmtree(folder, ignore_errors=True)
        raise FloatdampInputError(field, str(folder), "a writable folder "
                                  f"({exc.strerror or exc})") from None


def copy_file(source, target) -> Path:
    """Copy the file ``source`` to ``target`` atomically (contents only, like
    :func:`shutil.copyfile`)."""
    import shutil

    with atomic_path(target) as tmp:
        shutil.copyfile(source, tmp)
    return Path(target)


@contextlib.contextmanager
def folder_lock(folder):
    """Hold an exclusive lock on ``folder`` (``flock`` on the directory itself, so no lock
    file is left behind) for a read-modify-write of a file in it by several processes.
    Without ``fcntl`` (Windows) it does nothing."""
    try:
        import fcntl
    except ImportError:  # pragma: no cover - Windows
        yield
        return
    fd = os.open(folder, os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)  # releases the lock


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask
