"""The build backend's check in front of maturin (python/build_backend/): a source build
without cargo, or with one older than the MSRV, stops with one line that says so."""

import importlib.util
import os
import stat
from pathlib import Path

import pytest

tomllib = pytest.importorskip("tomllib")  # Python >= 3.11

PYTHON = Path(__file__).resolve().parents[1]


def backend():
    spec = importlib.util.spec_from_file_location("cqlarm_backend", PYTHON / "build_backend" / "cqlarm_backend.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def fake_cargo(tmp_path, version):
    cargo = tmp_path / "cargo"
    cargo.write_text(f"#!/bin/sh\necho 'cargo {version} (0000000 2026-01-01)'\n")
    cargo.chmod(cargo.stat().st_mode | stat.S_IEXEC)
    return str(tmp_path)


def test_without_cargo_a_source_build_says_so_in_one_line(tmp_path, monkeypatch):
    monkeypatch.setenv("PATH", str(tmp_path))  # an empty directory: no cargo
    with pytest.raises(SystemExit) as stop:
        backend().get_requires_for_build_wheel()
    text = str(stop.value.code)
    assert text.startswith("cqlarm: no Rust toolchain") and "Rust >= 1.90" in text and "\n" not in text


def test_an_old_cargo_is_refused_and_a_new_one_passes(tmp_path, monkeypatch):
    monkeypatch.setenv("PATH", fake_cargo(tmp_path, "1.80.0") + os.pathsep + os.environ["PATH"])
    with pytest.raises(SystemExit) as stop:
        backend()._require_rust()
    assert "needs Rust >= 1.90" in str(stop.value.code) and "cargo 1.80.0" in str(stop.value.code)
    monkeypatch.setenv("PATH", fake_cargo(tmp_path, "1.95.0") + os.pathsep + os.environ["PATH"])
    backend()._require_rust()  # no SystemExit


def test_the_check_asks_for_the_crates_rust_version():
    with open(PYTHON.parent / "Cargo.toml", "rb") as f:
        declared = tomllib.load(f)["package"]["rust-version"]
    assert ".".join(map(str, backend().RUST_VERSION)) == declared
