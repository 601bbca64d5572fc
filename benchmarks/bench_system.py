"""One hour of operation of the floating turbine: wind + JONSWAP sea, ``oc4`` platform model,
0.025 s communication steps, through libcosimpy, with the native and (``--python``) the
Python platform FMU; beside it the platform FMU alone in the same sea through fmpy. Each
with the oc4 model's MoorDyn lines and with its quasi-static catenary lines
(``--mooring catenary``).

    python benchmarks/bench_system.py [--stop-time 3600] [--python] [--mooring moordyn catenary]
                                      [--all-cores] [--repeat 5] [--max-repeat 12]

Targets: <= 60 s for the native system on one core (issue 9); all native (Wind, Rotor5MW,
platform), the system within 1.3x of the platform alone, at most 15 s with the catenary lines
and 40 s with MoorDyn (issue 17). Printed: wall times, real-time factors and their ratios, all
measured in this run. The system and the platform alone run in turn ``--repeat`` times; the
times compared are each one's fastest (on a shared machine the others are the same work
slowed by other tenants: here one run in three or more is slowed by a tenth to a half, at
times for minutes). More rounds follow, up to ``--max-repeat``, until each one's two fastest
runs agree to 3 % (its undisturbed speed seen twice); every run's time is printed, and
whether they settled.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

SEA = dict(wind=11.0, ti=0.1, hs=2.5, tp=9.0, wind_seed=3, wave_seed=3)
STEP = 0.025


def _one_core():
    """Pin the process to one of the cores it may use (libcosim steps the FMUs on a thread
    pool: without this its threads would share two cores)."""
    os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})


def _settled(times: list, within: float = 0.03) -> bool:
    """Two runs at least, the two fastest within `within` of each other."""
    fastest = sorted(times)[:2]
    return len(fastest) == 2 and fastest[1] <= (1.0 + within) * fastest[0]


def system_run(ssp: Path, stop: float, one_core: bool) -> dict:
    cmd = [sys.executable, "-m", "floatdamp.harness.cli", "cosim", "--system", str(ssp),
           "--stop-time", repr(stop), "--step", repr(STEP), "--transient", repr(stop / 2),
           "--json"]
    proc = subprocess.run(cmd, capture_output=True, text=True,
                          preexec_fn=_one_core if one_core else None)
    if proc.returncode != 0:
        raise SystemExit(f"cosim failed: {proc.stderr[-1500:]}")
    return json.loads(proc.stdout)


def platform_alone(fmu: Path, stop: float, mooring_model: int) -> float:
    """Wall time (s) of the platform FMU alone in the same sea (oc4 options), fmpy loop (on
    the system's one core unless --all-cores), from its initialisation to its last step, the
    span of the system's wall time (libcosim initialises the FMUs in its first step)."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzip = extract(str(fmu))
    s = FMU2Slave(guid=md.guid, unzipDirectory=unzip,
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName="alone")
    s.instantiate()
    s.setupExperiment(startTime=0.0)
    t0 = time.perf_counter()  # as libcosim's first step(): the initialisation counts too
    s.enterInitializationMode()
    s.setInteger([vr["radiation_model"], vr["mooring_model"], vr["wave_model"],
                  vr["wave_seed"]], [1, mooring_model, 2, SEA["wave_seed"]])
    s.setBoolean([vr["viscous_drag"]], [True])
    s.setReal([vr["wave_height"], vr["wave_period"], vr["F_hub"]], [SEA["hs"], SEA["tp"], 6e5])
    s.exitInitializationMode()
    n = int(round(stop / STEP))
    for i in range(n):
        s.doStep(i * STEP, STEP)
    wall = time.perf_counter() - t0
    s.terminate()
    s.freeInstance()
    return wall


def main(argv=None) -> int:
    from floatdamp.harness.system.ssp import SystemSpec

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--stop-time", type=float, default=3600.0)
    p.add_argument("--python", action="store_true", help="also the Python platform FMU")
    p.add_argument("--mooring", nargs="+", choices=("moordyn", "catenary"),
                   default=["moordyn", "catenary"], help="the oc4 model's mooring lines")
    p.add_argument("--all-cores", action="store_true",
                   help="let libcosim's threads use every core (default: the system on one "
                        "core, as the target is set)")
    p.add_argument("--repeat", type=int, default=5,
                   help="runs of the system and of the platform alone, in turn (default 5; "
                        "the fastest of each is compared)")
    p.add_argument("--max-repeat", type=int, default=12,
                   help="rounds at most, while the two fastest runs of the system or of the "
                        "platform alone differ by more than 3 %% (default 12)")
    args = p.parse_args(argv)
    if args.repeat < 1:
        p.error(f"--repeat = {args.repeat} is not allowed: expected an integer >= 1")
    if args.max_repeat < args.repeat:
        p.error(f"--max-repeat = {args.max_repeat} is not allowed: expected an integer >= "
                f"--repeat ({args.repeat})")
    from floatdamp.harness.system.ssp import MOORINGS, write_system

    kinds = [True] + ([False] if args.python else [])
    with tempfile.TemporaryDirectory(prefix="floatdamp_bench_") as tmp:
        tmp = Path(tmp)
        for native in kinds:
            for mooring in args.mooring:
                label = "native" if native else "python"
                spec = SystemSpec("tmd", native=native, model="oc4", mooring=mooring,
                                  mass_ratio=0.05, **SEA)
                folder = tmp / f"{label}-{mooring}"
                ssp = write_system(spec, folder / f"{spec.name}.ssp").ssp
                fmu = next((folder / spec.name).glob("Semisub*.fmu"))
                systems, alones = [], []
                while len(systems) < args.repeat or (
                        len(systems) < args.max_repeat
                        and not (_settled(systems) and _settled(alones))):
                    res = system_run(ssp, args.stop_time, not args.all_cores)
                    systems.append(res["wall_time_s"])
                    allowed = os.sched_getaffinity(0)
                    if not args.all_cores:  # on the system's core: the same machine for both
                        _one_core()
                    try:
                        alones.append(platform_alone(fmu, args.stop_time,
                                                     MOORINGS.index(mooring)))
                    finally:
                        os.sched_setaffinity(0, allowed)
                wall, alone = min(systems), min(alones)
                print(f"{label:6s} platform, {mooring} lines: {args.stop_time:g} s of wind + JONSWAP "
                      f"(Hs {SEA['hs']} m, Tp {SEA['tp']} s, U {SEA['wind']} m/s, TI {SEA['ti']}), "
                      f"oc4 model, {STEP} s steps")
                cores = "all cores" if args.all_cores else "one core"
                print(f"  system in libcosim  {wall:8.2f} s  ({args.stop_time / wall:6.1f} x real time)"
                      f"   target <= 60 s per hour: {'met' if wall * 3600 / args.stop_time <= 60 else 'missed'}"
                      f" ({cores})")
                print(f"  platform alone      {alone:8.2f} s  ({args.stop_time / alone:6.1f} x real time)"
                      f"   system / platform = {wall / alone:.2f} (target 1.3: "
                      f"{'met' if wall <= 1.3 * alone else 'missed'})")
                settled = _settled(systems) and _settled(alones)
                print(f"  every run: system {', '.join(f'{w:.2f}' for w in systems)} s; "
                      f"platform alone {', '.join(f'{w:.2f}' for w in alones)} s "
                      f"({len(systems)} rounds; the two fastest of each "
                      f"{'within' if settled else 'NOT within'} 3 %)")
                if native:
                    limit = {"catenary": 15.0, "moordyn": 40.0}[mooring]
                    hour = wall * 3600 / args.stop_time
                    print(f"  system per hour     {hour:8.2f} s  (target {limit:g} s with "
                          f"{mooring} lines: {'met' if hour <= limit else 'missed'})")
                st = res["statistics"]
                print(f"  pitch std {st['pitch']['std']:.3f} deg, heave std {st['heave']['std']:.3f} m, "
                      f"wave elevation std {st['wave_elevation']['std']:.3f} m (Hs/4 = {SEA['hs'] / 4:.3f})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
