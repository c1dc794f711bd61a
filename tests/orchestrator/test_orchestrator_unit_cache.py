"""Persistent, content-keyed FMU extraction (orchestrator.unit.extracted_fmu)."""

from __future__ import annotations

import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from orchestrator import unit


@pytest.fixture()
def cache(tmp_path, monkeypatch):
    root = tmp_path / "cache"
    monkeypatch.setenv(unit.FMU_CACHE_ENV, str(root))
    monkeypatch.setattr(unit, "_EXTRACTED", {})
    return root


def test_orchestrator_unit_cache_same_content_same_folder(fmus, cache, tmp_path, monkeypatch):
    fmu = Path(fmus["body"])
    first = unit.extracted_fmu(fmu)
    assert first.parent == cache and (first / "modelDescription.xml").is_file()
    stamp = (first / "modelDescription.xml").stat().st_mtime_ns
    copy = tmp_path / "elsewhere" / fmu.name
    copy.parent.mkdir()
    copy.write_bytes(fmu.read_bytes())
    monkeypatch.setattr(unit, "_EXTRACTED", {})  # as in a new process
    again = unit.extracted_fmu(copy)
    assert again == first
    # not re-extracted: the files keep their modification times (numba's cache keys on them)
    assert (again / "modelDescription.xml").stat().st_mtime_ns == stamp


def test_orchestrator_unit_cache_other_content_other_folder(fmus, cache, tmp_path):
    fmu = Path(fmus["body"])
    changed = tmp_path / fmu.name
    with zipfile.ZipFile(fmu) as src, zipfile.ZipFile(changed, "w") as dst:
        for item in src.infolist():
            dst.writestr(item, src.read(item.filename))
        dst.writestr("documentation/note.txt", "another build")
    assert unit.extracted_fmu(fmu) != unit.extracted_fmu(changed)
    assert len([p for p in cache.iterdir() if not p.name.startswith(".")]) == 2


def test_orchestrator_unit_cache_incomplete_folder_is_redone(fmus, cache):
    fmu = Path(fmus["body"])
    folder = unit.extracted_fmu(fmu)
    (folder / unit._COMPLETE).unlink()  # as if a process died while extracting
    (folder / "modelDescription.xml").unlink()
    unit._EXTRACTED.clear()
    again = unit.extracted_fmu(fmu)
    assert again == folder and (again / "modelDescription.xml").is_file()


def test_orchestrator_unit_cache_off_uses_a_temporary_folder(fmus, monkeypatch, tmp_path):
    monkeypatch.setenv(unit.FMU_CACHE_ENV, "off")
    monkeypatch.setattr(unit, "_EXTRACTED", {})
    assert unit.fmu_cache_root() is None
    folder = unit.extracted_fmu(Path(fmus["body"]))
    assert "acsr_fmus_" in str(folder)


def test_orchestrator_unit_cache_unwritable_root_falls_back(fmus, monkeypatch, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    monkeypatch.setenv(unit.FMU_CACHE_ENV, str(blocker / "cache"))
    monkeypatch.setattr(unit, "_EXTRACTED", {})
    folder = unit.extracted_fmu(Path(fmus["body"]))
    assert (folder / "modelDescription.xml").is_file() and "acsr_fmus_" in str(folder)


def test_orchestrator_unit_cache_concurrent_processes_agree(fmus, cache):
    code = ("import sys; from pathlib import Path; from orchestrator import unit; "
            "print(unit.extracted_fmu(Path(sys.argv[1])))")
    procs = [subprocess.Popen([sys.executable, "-c", code, str(fmus["body"])],
                              stdout=subprocess.PIPE, text=True) for _ in range(4)]
    folders = {p.communicate(timeout=120)[0].strip() for p in procs}
    assert all(p.returncode == 0 for p in procs)
    assert len(folders) == 1
    assert [p.name for p in cache.iterdir() if p.name.startswith(".")] == []


def test_orchestrator_unit_cache_prunes_long_unused_entries(fmus, cache, tmp_path):
    import os

    old = unit.extracted_fmu(Path(fmus["body"]))
    ancient = 1_000_000_000.0  # 2001
    os.utime(old / unit._COMPLETE, (ancient, ancient))
    unit._EXTRACTED.clear()
    unit.extracted_fmu(Path(fmus["osc"]))  # a new entry prunes
    assert not old.exists()
