"""Build the native Wind FMU: ``fmu_src/native/wind_model.c`` behind the shared frame, with its
variable table generated from :data:`floatdamp.aero.wind.WIND_VARIABLES` (one table for the
Python and the native Wind FMU), compiled with gcc (and mingw-w64 for ``binaries/win64``
where installed, :mod:`harness.win64`).

The native FMU draws the same record as the Python one (PyConTurb's one-point Kaimal
turbulence, numpy's legacy generator, an inverse real DFT: see ``wind_model.c``), so one
needs no Python in the host. It also saves and restores FMU states (the Python one cannot).
"""
from __future__ import annotations

import hashlib
import shutil
import tempfile
import uuid
from pathlib import Path
from xml.etree.ElementTree import Element, SubElement, indent, tostring

import floatdamp
from floatdamp.aero import wind
from harness import win64
from harness.build import fmi_headers_dir
from harness.native import (AUTHOR, BINARY_FOLDER, CFLAGS, FMI_HEADERS, FMI_LAYERS, LDLIBS,
                            LICENSE, NATIVE_DIR, _LOG_CATEGORIES, _c_double, _c_string,
                            compile_and_pack, header_prologue)

NAME = "Wind"
#: the variables' types and causalities in the frame's codes (frame.h)
_TYPE = {"Real": "TYPE_REAL", "Integer": "TYPE_INTEGER"}
_CAUSALITY = {"parameter": "CAUSALITY_FIXED", "output": "CAUSALITY_OUTPUT"}


def c_files(fmi: int = 2) -> tuple[str, ...]:
    """The files of the native Wind FMU copied into ``sources/`` (C files compiled)."""
    return ("frame.c", "frame.h", FMI_LAYERS[fmi], "kernels.c", "kernels.h", "wind_model.c")


def model_header(guid: str) -> str:
    """The generated ``wind_model.h``: the variable table and the record's constants."""
    table = wind.WIND_VARIABLES
    names = [v.name for v in table]
    lines = [*header_prologue(NAME, guid, len(table), "harness/native_wind.py"),
             *[f"#define VR_{n.upper()} {i}" for i, n in enumerate(names)],
             f"#define WIND_HUB_HEIGHT {_c_double(wind.HUB_HEIGHT)}",
             f"#define WIND_MAX_STEP {_c_double(wind.MAX_STEP)}",
             f"#define WIND_MAX_SAMPLES {_c_double(wind.MAX_SAMPLES)}"]

    def arr(ctype, name, values):
        return f"static const {ctype} {name}[N_VARS] = {{{', '.join(values)}}};"

    lines += [arr("char *const", "VAR_NAME", [_c_string(v.name) for v in table]),
              arr("char *const", "VAR_UNIT", [_c_string(v.unit) for v in table]),
              arr("int", "VAR_TYPE", [_TYPE[v.type] for v in table]),
              arr("int", "VAR_CAUSALITY", [_CAUSALITY[v.causality] for v in table]),
              arr("double", "VAR_MIN", [_c_double(v.min) for v in table]),
              arr("double", "VAR_MAX", [_c_double(v.max) for v in table]),
              arr("double", "VAR_START", [_c_double(float(v.start)) for v in table])]
    return "\n".join(lines) + "\n"


def model_description(guid: str, fmi: int = 2) -> bytes:
    """The native Wind FMU's ``modelDescription.xml`` (FMI 2.0 or 3.0)."""
    table = wind.WIND_VARIABLES
    desc = ("hub-height wind: steady or IEC 61400-1 Kaimal turbulence (PyConTurb's record, "
            f"native C); floatdamp {floatdamp.__version__}")
    common = dict(modelName=NAME, description=desc, author=AUTHOR, license=LICENSE,
                  version=floatdamp.__version__, variableNamingConvention="structured",
                  generationTool=f"floatdamp {floatdamp.__version__} (harness.native_wind, gcc)")
    if fmi == 2:
        root = Element("fmiModelDescription", fmiVersion="2.0", guid=guid,
                       numberOfEventIndicators="0", **common)
        cs = SubElement(root, "CoSimulation", modelIdentifier=NAME, needsExecutionTool="false",
                        canHandleVariableCommunicationStepSize="true",
                        canInterpolateInputs="false",
                        canBeInstantiatedOnlyOncePerProcess="false",
                        canNotUseMemoryManagementFunctions="true", canGetAndSetFMUstate="true",
                        canSerializeFMUstate="true", providesDirectionalDerivative="false")
        sources = SubElement(cs, "SourceFiles")
        for f in c_files(fmi):
            if f.endswith(".c"):
                SubElement(sources, "File", name=f)
    else:
        root = Element("fmiModelDescription", fmiVersion="3.0", instantiationToken=guid,
                       **common)
        SubElement(root, "CoSimulation", modelIdentifier=NAME, needsExecutionTool="false",
                   canBeInstantiatedOnlyOncePerProcess="false", canGetAndSetFMUState="true",
                   canSerializeFMUState="true", canHandleVariableCommunicationStepSize="true",
                   hasEventMode="false", providesIntermediateUpdate="false")
    units = SubElement(root, "UnitDefinitions")
    for u in sorted({v.unit for v in table if v.unit} | ({"s"} if fmi == 3 else set())):
        SubElement(units, "Unit", name=u)
    cats = SubElement(root, "LogCategories")
    for cat, text in _LOG_CATEGORIES:
        SubElement(cats, "Category", name=cat, description=text)
    SubElement(root, "DefaultExperiment", startTime="0.0", stopTime="3600.0", stepSize="0.025")
    mv = SubElement(root, "ModelVariables")
    for vr, v in enumerate(table):
        attrs = dict(name=v.name, valueReference=str(vr), description=v.description,
                     causality=v.causality, variability=v.variability)
        bounds = {}
        if v.causality == "output":
            attrs["initial"] = "calculated"
        else:
            fmt = (lambda x: str(int(x))) if v.type == "Integer" else repr
            bounds = {"min": fmt(float(v.min)), "max": fmt(float(v.max)),
                      "start": fmt(float(v.start))}
        if v.type == "Real" and v.unit:
            bounds["unit"] = v.unit
        if fmi == 2:
            SubElement(SubElement(mv, "ScalarVariable", **attrs), v.type, **bounds)
        else:
            SubElement(mv, {"Real": "Float64", "Integer": "Int32"}[v.type], **attrs, **bounds)
    if fmi == 3:
        SubElement(mv, "Float64", name="time", valueReference=str(len(table)),
                   causality="independent", variability="continuous", unit="s",
                   description="simulation time")
    ms = SubElement(root, "ModelStructure")
    outputs = [vr for vr, v in enumerate(table) if v.causality == "output"]
    if fmi == 2:  # the output follows the parameters and the time only: no inputs
        outs, init = SubElement(ms, "Outputs"), SubElement(ms, "InitialUnknowns")
        for vr in outputs:
            SubElement(outs, "Unknown", index=str(vr + 1), dependencies="")
            SubElement(init, "Unknown", index=str(vr + 1))
    else:
        for vr in outputs:
            SubElement(ms, "Output", valueReference=str(vr), dependencies="")
        for vr in outputs:
            SubElement(ms, "InitialUnknown", valueReference=str(vr))
    indent(root)
    return b'<?xml version="1.0" encoding="UTF-8"?>\n' + tostring(root, encoding="utf-8") + b"\n"


def build_native_wind_fmu(out_dir, fmi: int = 2) -> Path:
    """``out_dir/Wind.fmu``, native (a copy from :mod:`harness.fmu_cache` when nothing it is
    built from changed)."""
    from harness.fmu_cache import cached_build, compiler_key

    text = "".join((NATIVE_DIR / f).read_text() for f in c_files(fmi))
    key = ["native-wind", str(fmi), hashlib.sha256((text + Path(__file__).read_text()
                                               + Path(wind.__file__).read_text()).encode())
           .hexdigest()[:16], *compiler_key(CFLAGS + LDLIBS), *win64.compiler_key()]
    return cached_build(NAME, key, out_dir, lambda folder: _build(folder, fmi, text))


def _build(out_dir, fmi: int, text: str) -> Path:
    guid = "{" + str(uuid.UUID(hashlib.md5((model_header("") + text).encode()).hexdigest())) \
        + "}"
    out_dir = Path(out_dir).resolve()
    out_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="floatdamp_wind_") as tmp:
        root = Path(tmp)
        sources, binaries = root / "sources", root / "binaries" / BINARY_FOLDER[fmi]
        sources.mkdir()
        binaries.mkdir(parents=True)
        for f in c_files(fmi):
            shutil.copy(NATIVE_DIR / f, sources / f)
        (sources / "wind_model.h").write_text(model_header(guid))
        for h in FMI_HEADERS[fmi]:
            shutil.copy(fmi_headers_dir() / h, sources / h)
        (root / "modelDescription.xml").write_bytes(model_description(guid, fmi))
        return compile_and_pack(root, NAME, c_files(fmi), fmi, out_dir)
