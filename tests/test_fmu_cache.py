"""The FMU cache (floatdamp.harness.fmus.fmu_cache): an unchanged build is a copy of the first, a changed
input is a new build, a failed build leaves no entry, and the cache can be switched off."""
import os
import zipfile

import pytest

from floatdamp.harness.fmus import fmu_cache


def test_a_second_build_of_unchanged_sources_is_a_copy_of_the_first(tmp_path, monkeypatch):
    """Two Wind FMU builds into two folders: the same bytes, from one cache entry; the
    FMU is complete (a real pythonfmu build behind it)."""
    from floatdamp.harness.fmus.turbine_build import build_wind_fmu

    monkeypatch.setenv(fmu_cache.ENV, str(tmp_path / "cache"))
    a = build_wind_fmu(tmp_path / "a")
    b = build_wind_fmu(tmp_path / "b")
    assert a.read_bytes() == b.read_bytes()
    assert [p.name.split("-")[0] for p in (tmp_path / "cache").iterdir()] == ["Wind"]
    with zipfile.ZipFile(b) as z:
        assert z.testzip() is None and "modelDescription.xml" in z.namelist()


def test_the_key_decides_what_is_rebuilt(tmp_path, monkeypatch):
    monkeypatch.setenv(fmu_cache.ENV, str(tmp_path / "cache"))
    calls = []

    def build(folder, text):
        calls.append(text)
        (folder / "M.fmu").write_text(text)
        return folder / "M.fmu"

    out = tmp_path / "out"
    assert fmu_cache.cached_build("M", ["v1"], out, lambda d: build(d, "one")).read_text() == "one"
    assert fmu_cache.cached_build("M", ["v1"], out, lambda d: build(d, "two")).read_text() == "one"
    assert fmu_cache.cached_build("M", ["v2"], out, lambda d: build(d, "two")).read_text() == "two"
    assert calls == ["one", "two"]
    # off: every call builds, nothing is kept
    monkeypatch.setenv(fmu_cache.ENV, "off")
    assert fmu_cache.cached_build("M", ["v1"], out, lambda d: build(d, "three")).read_text() \
        == "three"
    assert calls == ["one", "two", "three"]


def test_a_failed_build_leaves_no_entry_and_the_old_output(tmp_path, monkeypatch):
    monkeypatch.setenv(fmu_cache.ENV, str(tmp_path / "cache"))
    out = tmp_path / "out"
    out.mkdir()
    (out / "M.fmu").write_text("old")

    def broken(folder):
        (folder / "M.fmu").write_text("half")
        raise RuntimeError("gcc failed")

    with pytest.raises(RuntimeError, match="gcc failed"):
        fmu_cache.cached_build("M", ["v1"], out, broken)
    assert (out / "M.fmu").read_text() == "old"
    assert not (tmp_path / "cache").exists() or not os.listdir(tmp_path / "cache")
    assert os.listdir(out) == ["M.fmu"]
