"""Run the FMUs in the Open Simulation Platform's co-simulation engine (libcosimpy).

libcosim is an external importer written by others: it unpacks the FMU itself, steps it
from its own worker threads and transfers connected variables at every communication point.
Python FMUs share the host interpreter, and a Python FMU that once raised can crash such a
host when it is destroyed, so callers (the tests) run this module in a subprocess::

    python -m floatdamp.harness.system.osp decay build/SemisubTMD.fmu --set z1_0=1 --steps 25000 --dt 0.01
    python -m floatdamp.harness.system.osp forced build/SemisubTMD.fmu build/HarmonicForce.fmu \
        --input F_heave --set amplitude=1e6 --steps 5000

Each prints a JSON object with the sampled output (``values``) and its RMS.
"""
from __future__ import annotations

import argparse
import json
import math
import sys


def _execution(dt: float):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level

    log_output_level(CosimLogLevel.WARNING)
    return CosimExecution.from_step_size(step_size=int(round(dt * 1e9)))


def _add(ex, fmu_path: str, name: str):
    from libcosimpy.CosimSlave import CosimLocalSlave
    from libcosimpy._internal import get_last_error_message

    slave = CosimLocalSlave(fmu_path=str(fmu_path), instance_name=name)
    if not slave.ptr():
        raise RuntimeError(f"libcosim could not load {fmu_path}: {get_last_error_message()}")
    idx = ex.add_local_slave(slave)
    refs = {v.name.decode(): v.reference for v in ex.slave_variables(idx)}
    return idx, refs, slave


def _run(ex, idx, ref, n_steps):
    from libcosimpy.CosimEnums import CosimExecutionState, CosimVariableType
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy._internal import get_last_error_message

    ts = CosimObserver.create_time_series(buffer_size=n_steps + 10)
    ex.add_observer(ts)
    ts.start_time_series(idx, ref, CosimVariableType.REAL)
    ok = ex.step(n_steps)
    if not ok or CosimExecutionState(ex.status().state) == CosimExecutionState.ERROR:
        raise RuntimeError(f"libcosim step failed: {get_last_error_message()}")
    _t, _steps, values = ts.time_series_real_samples(idx, ref, from_step=1,
                                                     sample_count=n_steps)
    return [float(v) for v in values]


def decay(fmu_path, values: dict, n_steps: int, dt: float, output: str = "heave"):
    """Free run of one FMU; returns the output sampled after each step."""
    ex = _execution(dt)
    idx, refs, _slave = _add(ex, fmu_path, "platform")
    for k, v in values.items():
        ex.real_initial_value(idx, refs[k], float(v))
    return _run(ex, idx, refs[output], n_steps)


def forced(platform_fmu, source_fmu, values: dict, n_steps: int, dt: float,
           input_name: str = "F_heave", output: str = "heave"):
    """Platform driven by the load source's ``force`` on ``input_name``."""
    ex = _execution(dt)
    ip, rp, _s1 = _add(ex, platform_fmu, "platform")
    isrc, rs, _s2 = _add(ex, source_fmu, "load")
    if ex.connect_real_variables(isrc, rs["force"], ip, rp[input_name]) != 0:
        raise RuntimeError("could not connect force -> " + input_name)
    for k, v in values.items():
        target = (isrc, rs) if k in rs else (ip, rp)
        ex.real_initial_value(target[0], target[1][k], float(v))
    return _run(ex, ip, rp[output], n_steps)


def _pairs(items):
    out = {}
    for item in items or []:
        key, _, value = item.partition("=")
        out[key] = float(value)
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m floatdamp.harness.system.osp", description=__doc__.split("\n")[0])
    sub = p.add_subparsers(dest="mode", required=True)
    d = sub.add_parser("decay")
    d.add_argument("fmu")
    f = sub.add_parser("forced")
    f.add_argument("fmu")
    f.add_argument("source")
    f.add_argument("--input", default="F_heave")
    for q in (d, f):
        q.add_argument("--set", action="append", help="NAME=VALUE start values")
        q.add_argument("--steps", type=int, default=25000)
        q.add_argument("--dt", type=float, default=0.01)
        q.add_argument("--output", default="heave")
    args = p.parse_args(argv)
    values = _pairs(args.set)
    if args.mode == "decay":
        ys = decay(args.fmu, values, args.steps, args.dt, args.output)
    else:
        ys = forced(args.fmu, args.source, values, args.steps, args.dt, args.input,
                    args.output)
    rms = math.sqrt(sum(y * y for y in ys) / len(ys))
    print(json.dumps({"rms": rms, "n": len(ys), "values": ys}))
    sys.stdout.flush()
    return 0


if __name__ == "__main__":
    sys.exit(main())
