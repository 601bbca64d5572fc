"""The floating controller (issue 18 item 1): ROSCO's pitch loop placed below the platform
pitch mode with the toolbox's floating feedback, through the real system (SSP with Wind,
Rotor5MW and the native oc4 platform FMU with catenary lines, run in libcosim), and the land
tuning's limit cycle kept on record."""
import io
import math
from pathlib import Path
import zipfile
from xml.etree import ElementTree as ET

import numpy as np
import pytest

from floatdamp.aero.rotor import DisconFile, RotorStepper, installed_rosco_files
from floatdamp.aero.tuning import LAND

try:
    FILES = installed_rosco_files()
except FileNotFoundError as exc:  # pragma: no cover - ROSCO's files not unpacked
    pytest.skip(str(exc), allow_module_level=True)

from floatdamp.harness.system import ssp  # noqa: E402

OC4 = dict(native=True, model="oc4", mooring="catenary")
STEP = 0.025


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    from floatdamp.harness.fmus.native import build_native_fmu
    from floatdamp.harness.fmus.turbine_build import build_rotor_fmu, build_wind_fmu

    d = tmp_path_factory.mktemp("fmus")
    return {ssp.WIND: build_wind_fmu(d), ssp.ROTOR: build_rotor_fmu(d),
            ssp.PLATFORM: build_native_fmu("baseline", d)}


def _ssv_values(archive: Path) -> dict:
    return {k: v for sets in ssp.archive_parameters(archive).values()
            for k, (_t, v, _u) in sets.items()}


def _offset_start(archive: Path, name: str, delta: float) -> None:
    """Add ``delta`` to the start value ``name`` in the archive's parameter set (a decay
    released from the operating point)."""
    src = archive.read_bytes()
    buf = io.BytesIO()
    with zipfile.ZipFile(io.BytesIO(src)) as zin, zipfile.ZipFile(buf, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item)
            if item.filename == ssp.SSV_FILES[ssp.PLATFORM]:
                ssp._register_namespaces()
                root = ET.fromstring(data)
                hits = [p for p in root.iter(f"{{{ssp.NS['ssv']}}}Parameter")
                        if p.get("name") == name]
                assert len(hits) == 1
                real = next(iter(hits[0]))
                real.set("value", repr(float(real.get("value")) + delta))
                data = ET.tostring(root, encoding="UTF-8", xml_declaration=True)
            zout.writestr(item, data)
    archive.write_bytes(buf.getvalue())


def _run(folder: Path, fmus, wind: float, controller: str, stop: float,
         pitch_offset_deg: float = 0.0):
    from floatdamp.harness.system.cosim import run

    out = folder / "FloatingTurbine_baseline.ssp"
    spec = ssp.SystemSpec("baseline", wind=wind, start="equilibrium", controller=controller,
                          **OC4)
    ssp.write_system(spec, out, fmus=fmus)
    if pitch_offset_deg:
        _offset_start(out, "theta1_0", math.radians(pitch_offset_deg))
    return run(out, stop, STEP, engine="libcosim")


# ------------------------------------------------------------------ the DISCON.IN
def test_controller_default_is_the_floating_tuning_for_either_model():
    assert ssp.SystemSpec("baseline", model="oc4").checked().controller == "floating"
    assert ssp.SystemSpec("baseline").checked().controller == "floating"
    with pytest.raises(ssp.FloatdampInputError, match="--controller"):
        ssp.SystemSpec("baseline", controller="hywind").checked()


def test_floating_pitch_loop_is_placed_below_the_platform_pitch_mode():
    spec = ssp.SystemSpec("baseline", **OC4).checked()
    w_p = ssp.platform_pitch_frequency(spec)
    assert w_p == pytest.approx(0.247, abs=0.003)   # this project's oc4 pitch mode (25.4 s)
    p = ssp.rotor_parameters(spec)
    assert p["pitch_loop_frequency"] == pytest.approx(0.2 / 0.213 * w_p, rel=1e-12)
    assert p["pitch_loop_frequency"] < w_p < LAND["omega_pc"]
    land = ssp.rotor_parameters(ssp.SystemSpec("baseline", **OC4, controller="land").checked())
    assert "pitch_loop_frequency" not in land   # the shipped schedule
    assert p["pitch_loop_damping"] == 1.0
    assert p["floating_filter_frequency"] == w_p
    assert -0.08 < p["floating_feedback_gain"] < -0.06   # the toolbox's Fl_Kp on our rotor


def test_floating_discon_differs_from_the_shipped_file_only_where_stated():
    table = ssp.discon_table(ssp.SystemSpec("baseline", **OC4))
    assert {row[0] for row in table} == {"PC_GS_angles", "PC_GS_KP", "PC_GS_KI", "Fl_Mode",
                                        "Fl_Kp", "F_FlCornerFreq"}
    assert all(row[3] for row in table)   # every difference has its reason
    # land: ROSCO's file unchanged; no peak shaving: PS_Mode alone
    assert ssp.discon_table(ssp.SystemSpec("baseline", **OC4, controller="land")) == []
    off = ssp.discon_table(ssp.SystemSpec("baseline", **OC4, controller="land",
                                          peak_shaving=False))
    assert [(r[0], r[1], r[2]) for r in off] == [("PS_Mode", "1", "0")]


def test_rosco_accepts_the_floating_discon():
    # the schedule's 30-entry arrays are longer than the value column: ROSCO's parser needs
    # a blank before "!" (it refused the file with a fatal error before)
    spec = ssp.SystemSpec("baseline", wind=18.0, **OC4).checked()
    s = RotorStepper(FILES)
    for name, value in {**ssp.rotor_parameters(spec), "wind_speed": 18.0}.items():
        assert s.set(name, value) is None
    try:
        assert s.initialize() is None
        assert not [text for warn, text in s.messages() if warn]
        assert s.discon.float("Fl_Mode") == 1
        for _ in range(40):
            assert s.step(s.time, STEP) is None
        assert s.get("blade_pitch") > 10.0   # above rated the loop pitches the blades
    finally:
        s.close()


def test_the_ssp_carries_the_discon_the_rotor_runs(tmp_path, fmus):
    spec = ssp.SystemSpec("baseline", wind=13.0, **OC4)
    files = ssp.write_system(spec, tmp_path / "FloatingTurbine_baseline.ssp", fmus=fmus)
    assert ssp.check_ssp(files.ssp) == []
    with zipfile.ZipFile(files.ssp) as z:
        carried = z.read(ssp.DISCON_FILE).decode()
    assert (files.fmu_dir / Path(ssp.DISCON_FILE).name).read_text() == carried
    values = _ssv_values(files.ssp)
    s = RotorStepper(FILES)
    for name in ("pitch_loop_frequency", "pitch_loop_damping", "floating_feedback_gain",
                 "floating_filter_frequency", "peak_shaving", "rotor_state"):
        assert s.set(name, values[name]) is None
    try:
        assert s.initialize() is None
        assert s.discon.text() == carried
    finally:
        s.close()
    shipped = DisconFile.read(FILES.discon)
    assert DisconFile(carried).floats("PC_GS_KP")[0] != shipped.floats("PC_GS_KP")[0]


# ------------------------------------------------------------------ through the system
@pytest.mark.parametrize("wind", [13.0, 18.0])
def test_floating_tuning_damps_a_pitch_decay(tmp_path, fmus, wind):
    """5 deg pitch decay from the operating point, still water: land tuning 1.6-1.7 %
    (issue 18, never dies out); floating tuning measured 4.8 % at 13 m/s, 9.0 % at 18."""
    from floatdamp.dynamics.analysis import log_decrement_damping

    r = _run(tmp_path, fmus, wind, "floating", 300.0, pitch_offset_deg=5.0)
    t, pitch = r.time, r.series["pitch"]
    x = pitch - np.mean(pitch[t >= 200.0])
    assert x[0] > 4.0
    assert log_decrement_damping(t, x, 5) >= 0.03


def test_floating_tuning_steady_above_rated(tmp_path, fmus):
    """1,200 s of steady 18 m/s wind, still water: no limit cycle (measured pitch std
    0.016 deg over the last 400 s), rated power and speed."""
    r = _run(tmp_path, fmus, 18.0, "floating", 1200.0)
    keep = r.time >= 800.0
    s = {k: v[keep] for k, v in r.series.items()}
    assert np.std(s["pitch"]) < 0.1
    assert np.mean(s["generator_power"]) == pytest.approx(5.0e6, rel=0.02)
    assert np.mean(s["rotor_speed"]) == pytest.approx(12.1, rel=0.02)


def test_floating_tuning_rated_power_and_speed_at_13(tmp_path, fmus):
    r = _run(tmp_path, fmus, 13.0, "floating", 400.0)
    keep = r.time >= 200.0
    assert np.mean(r.series["generator_power"][keep]) == pytest.approx(5.0e6, rel=0.02)
    assert np.mean(r.series["rotor_speed"][keep]) == pytest.approx(12.1, rel=0.02)
    assert np.std(r.series["pitch"][keep]) < 0.1


def test_land_tuning_keeps_its_limit_cycle(tmp_path, fmus):
    """The land tuning (ROSCO's shipped file) is kept, and documented: above rated its pitch
    loop undamps the platform pitch mode, a 5 deg decay at 13 m/s grows into a limit cycle
    (measured std 2.3 deg over 400-600 s)."""
    r = _run(tmp_path, fmus, 13.0, "land", 600.0, pitch_offset_deg=5.0)
    assert np.std(r.series["pitch"][r.time >= 400.0]) > 1.0
