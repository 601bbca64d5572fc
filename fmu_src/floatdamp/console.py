"""The one lock of every section that redirects the process's standard output or error.

MoorDyn's creation (:mod:`floatdamp.hydrodynamics.mooring`) and every ROSCO call
(:mod:`floatdamp.aero.rotor`) send file descriptors 1 (and 2) to a private file for the call.
Two such sections at once in one process lose the host's console for good: the second saves
the descriptor the first has redirected and puts it back last. So each takes this lock: a
mutex for the threads of this core copy, and an flock on the process's own executable for
every other core copy and native FMU in the process (``moordyn_runtime.c`` and
``rotor_model.c`` take the same flock).
"""
from __future__ import annotations

import contextlib
import os
import threading

_MUTEX = threading.Lock()


@contextlib.contextmanager
def console_lock():
    with _MUTEX:
        try:
            fd = os.open("/proc/self/exe", os.O_RDONLY | getattr(os, "O_CLOEXEC", 0))
        except OSError:  # no /proc (not Linux): this core's threads only
            yield
            return
        try:
            import fcntl

            fcntl.flock(fd, fcntl.LOCK_EX)
            yield
        finally:
            os.close(fd)  # releases the flock
