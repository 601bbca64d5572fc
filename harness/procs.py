"""Child processes that die with their parent.

A ``study`` or ``loadcase`` killed with SIGKILL cannot stop its workers, and an orphaned
worker would run on for ever (or, in a load case, keep writing case files while a rerun
writes the same ones). So every process the harness starts is tied to its parent twice:

* Linux ``prctl(PR_SET_PDEATHSIG, SIGKILL)`` (through ctypes): the kernel kills the child
  when the thread that started it ends, which for the harness is when the parent dies
  (children are started from threads that wait for them, or from the main thread);
* a watchdog thread in the child that polls its parent's pid once a second and exits the
  child when the parent has gone (where prctl is missing, and for the instant between fork
  and prctl).

The multiprocessing resource tracker exits by itself once every process holding its pipe
(the parent and the pool workers) has gone.
"""
from __future__ import annotations

import os
import signal
import sys
import threading

#: Environment variable naming the pid a child must outlive no longer than.
PARENT_ENV = "FLOATDAMP_PARENT_PID"
_PR_SET_PDEATHSIG = 1
_POLL_S = 1.0


def die_with_parent() -> None:
    """In the calling (child) process: SIGKILL when the parent ends (Linux; else nothing)."""
    if not sys.platform.startswith("linux"):
        return
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    except (OSError, AttributeError):
        pass


def watch_parent(parent_pid: int | None = None) -> None:
    """Exit this process at once when ``parent_pid`` (default: ``$FLOATDAMP_PARENT_PID``,
    else nothing is watched) is no longer its parent; checked now and once a second."""
    if parent_pid is None:
        env = os.environ.get(PARENT_ENV)
        if not env:
            return
        parent_pid = int(env)

    def gone() -> bool:
        return os.getppid() != parent_pid

    if gone():
        os._exit(1)

    def loop():
        import time

        while True:
            time.sleep(_POLL_S)
            if gone():
                os._exit(1)  # no cleanup handlers: the parent's rerun owns the files now

    threading.Thread(target=loop, name="floatdamp-parent-watchdog", daemon=True).start()


def worker_init(parent_pid: int) -> None:
    """Pool worker initialiser: die with the parent; Ctrl-C is the parent's business (it
    stops the workers)."""
    die_with_parent()
    watch_parent(parent_pid)
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def child_kwargs(env: dict | None = None) -> dict:
    """``subprocess.Popen`` keyword arguments of a child that dies with this process:
    prctl between fork and exec, and :data:`PARENT_ENV` for its watchdog."""
    env = dict(os.environ if env is None else env)
    env[PARENT_ENV] = str(os.getpid())
    kw = {"env": env}
    if sys.platform.startswith("linux"):
        kw["preexec_fn"] = die_with_parent
    return kw


__all__ = ["PARENT_ENV", "die_with_parent", "watch_parent", "worker_init", "child_kwargs"]
