"""No orphan process, no shared file: ``study`` and ``loadcase`` killed with SIGKILL (and a
``loadcase`` stopped with Ctrl-C) leave no worker, no resource tracker and no ``cosim``
child running; a second run into a folder in use is refused; a rerun after the kill
completes with the results of an uninterrupted run.

Real processes throughout: the commands are started as users start them, their process
trees are read from /proc with psutil while they run.
"""
import glob
import json
import os
import signal
import subprocess
import sys
import tempfile
import time

import pytest

psutil = pytest.importorskip("psutil")

# still water: the damper values are given (a load case tunes them only for a sea state)
LC_ARGS = ["--wind", "9", "--ti", "0.08", "--duration", "200", "--transient", "10",
           "--seeds", "1", "--mass-ratio", "0.03", "--tmd-k", "2.8e4", "--tmd-c", "2.1e4",
           "--tid-k", "2.8e4", "--tid-c", "2.1e4", "--tid-b", "2e5", "--tid-kd", "1e5",
           "--quiet"]
STUDY_ARGS = ["--backend", "exact", "--no-verify", "--mass-ratios", "0.03", "--quiet"]


def _cli(*args, timeout=600):
    return subprocess.run([sys.executable, "-m", "floatdamp.harness.cli", *map(str, args)],
                          capture_output=True, text=True, timeout=timeout)


def _start(*args):
    return subprocess.Popen([sys.executable, "-m", "floatdamp.harness.cli", *map(str, args)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)


def _alive(procs):
    out = []
    for p in procs:
        try:
            if p.is_running() and p.status() != psutil.STATUS_ZOMBIE:
                out.append(p)
        except psutil.NoSuchProcess:
            pass
    return out


def _descendants(pid, until, seen=None):
    """Every descendant of ``pid`` seen while polling until ``until()`` is true."""
    seen = {} if seen is None else seen
    parent = psutil.Process(pid)
    while not until():
        try:
            for c in parent.children(recursive=True):
                seen.setdefault(c.pid, c)
        except psutil.NoSuchProcess:
            break
        time.sleep(0.2)
    return seen


def _cosim_children(procs):
    out = []
    for p in _alive(procs):
        try:
            if "--as-child" in p.cmdline():
                out.append(p)
        except psutil.NoSuchProcess:
            pass
    return out


def _wait_gone(procs, timeout=10.0):
    t0 = time.monotonic()
    while _alive(procs) and time.monotonic() - t0 < timeout:
        time.sleep(0.2)
    return _alive(procs)


def _case_stats(folder):
    return {p.name: json.loads(p.read_text())["statistics"]
            for p in sorted((folder / "cases").glob("*.json"))}


@pytest.fixture(scope="module")
def reference_loadcase(tmp_path_factory):
    from floatdamp.aero.rotor import installed_rosco_files

    try:
        installed_rosco_files()
    except FileNotFoundError as exc:
        pytest.skip(str(exc))
    out = tmp_path_factory.mktemp("ref") / "lc"
    proc = _cli("loadcase", *LC_ARGS, "--workers", "2", "--out", out)
    assert proc.returncode == 0, proc.stderr[-2000:]
    return out


def _start_loadcase_in_flight(out):
    """A loadcase with 2 workers, returned once two cosim cases are running."""
    proc = _start("loadcase", *[a for a in LC_ARGS if a != "--quiet"], "--workers", "2",
                  "--out", out)
    for line in proc.stderr:
        if line.startswith("running "):
            break
    seen = {}
    t0 = time.monotonic()
    _descendants(proc.pid, lambda: len(_cosim_children(seen.values())) >= 2
                 or time.monotonic() - t0 > 60, seen)
    assert len(_cosim_children(seen.values())) >= 2, "no case in flight"
    time.sleep(1.0)
    _descendants(proc.pid, lambda: True, seen)
    for c in psutil.Process(proc.pid).children(recursive=True):
        seen.setdefault(c.pid, c)
    return proc, seen


def test_loadcase_killed_leaves_no_process_and_a_rerun_gives_the_same_cases(
        reference_loadcase, tmp_path):
    out = tmp_path / "lc"
    proc, seen = _start_loadcase_in_flight(out)
    kinds = " ".join(" ".join(p.cmdline()) for p in _alive(seen.values()))
    assert "resource_tracker" in kinds and "spawn_main" in kinds  # what used to stay
    # the folder is locked while it runs: a second run is refused and changes nothing
    second = _cli("loadcase", *LC_ARGS, "--workers", "2", "--out", out, timeout=120)
    assert second.returncode == 2
    assert "--out = " in second.stderr and "no other load case" in second.stderr
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert _wait_gone(seen.values()) == []
    before = {p.name: p.stat().st_mtime_ns for p in (out / "cases").glob("*")}
    time.sleep(3.0)  # nothing writes into the folder once its run is gone
    assert {p.name: p.stat().st_mtime_ns for p in (out / "cases").glob("*")} == before
    rerun = _cli("loadcase", *[a for a in LC_ARGS if a != "--quiet"], "--workers", "2",
                 "--out", out)
    assert rerun.returncode == 0, rerun.stderr[-2000:]
    assert _case_stats(out) == _case_stats(reference_loadcase)  # bit-identical statistics
    assert not list((out / "cases").glob(".*"))  # no temporary left
    tmp = tempfile.gettempdir()  # nor a temporary folder of the killed cosim processes
    assert not [d for pid in seen for d in glob.glob(f"{tmp}/floatdamp_cosim_{pid}_*")]
    # the text table says what each column is and the unit of each row
    head = [ln for ln in rerun.stdout.splitlines() if "baseline std" in ln]
    assert head and "unit" in head[0]
    rows = {ln.split()[0]: ln.split()[1] for ln in rerun.stdout.splitlines()[2:]
            if ln.startswith("  ")}
    assert rows["pitch"] == "deg" and rows["heave"] == "m" and rows["thrust"] == "N"


def test_ctrl_c_of_loadcase_stops_its_cosim_children(reference_loadcase, tmp_path):
    out = tmp_path / "lc"
    proc, seen = _start_loadcase_in_flight(out)
    os.killpg(proc.pid, signal.SIGINT)  # Ctrl-C: the whole foreground process group
    rc = proc.wait(timeout=60)
    assert rc == 130
    assert _wait_gone(seen.values(), timeout=2.0) == []
    before = {p.name: p.stat().st_mtime_ns for p in (out / "cases").glob("*")}
    time.sleep(3.0)
    assert {p.name: p.stat().st_mtime_ns for p in (out / "cases").glob("*")} == before


def test_study_killed_leaves_no_worker_and_a_rerun_gives_the_same_rows(tmp_path):
    ref = _cli("study", *STUDY_ARGS, "--workers", "2", "--out", tmp_path / "ref")
    assert ref.returncode == 0, ref.stderr[-2000:]
    out = tmp_path / "killed"
    proc = _start("study", *STUDY_ARGS, "--workers", "2", "--out", out)
    seen = {}
    t0 = time.monotonic()
    workers = lambda: [p for p in _alive(seen.values())  # noqa: E731
                       if "spawn_main" in " ".join(p.cmdline())]
    _descendants(proc.pid, lambda: len(workers()) >= 2 or time.monotonic() - t0 > 60, seen)
    assert len(workers()) >= 2
    time.sleep(1.5)
    _descendants(proc.pid, lambda: True, seen)
    for c in psutil.Process(proc.pid).children(recursive=True):
        seen.setdefault(c.pid, c)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert _wait_gone(seen.values()) == []
    rerun = _cli("study", *STUDY_ARGS, "--workers", "2", "--out", out)
    assert rerun.returncode == 0, rerun.stderr[-2000:]
    assert (out / "study.csv").read_text() == (tmp_path / "ref" / "study.csv").read_text()
