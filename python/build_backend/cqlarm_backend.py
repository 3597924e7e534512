"""cqlarm's build backend: maturin's (PEP 517), after a check that a Rust toolchain is on the
PATH and new enough. Without one, maturin would try to download rustup (and fail off-line,
deep in its output); this says what is missing first, in one line."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys

from importlib import import_module


def _maturin():
    return import_module("maturin")  # at call time, so that the check itself runs without it

RUST_VERSION = (1, 90)  # Cargo.toml's rust-version (the MSRV); .ci/msrv.py checks it against the dependencies
BUILD_TIME = "≈ 5 min on 2 cores from a cold cargo cache"


def _require_rust() -> None:
    want = ".".join(map(str, RUST_VERSION))
    cargo = shutil.which("cargo")
    if cargo is None:
        sys.exit(
            f"cqlarm: no Rust toolchain: `cargo` is not on the PATH. Building cqlarm from source needs Rust >= {want} "
            "(https://rustup.rs); or install a built wheel (pip install cqlarm-*.whl), which needs no Rust"
        )
    out = subprocess.run([cargo, "--version"], capture_output=True, text=True).stdout
    found = re.match(r"cargo (\d+)\.(\d+)", out)
    if found is None or tuple(map(int, found.groups())) < RUST_VERSION:
        sys.exit(f"cqlarm: building from source needs Rust >= {want}; `cargo --version` says {out.strip() or 'nothing'} (rustup update)")


def _manylinux(config_settings):
    """maturin's PEP 517 path tags a wheel plain `linux` (`--compatibility off`) unless told
    otherwise; without a `--compatibility` of the caller's (config settings or
    MATURIN_PEP517_ARGS), ask for `pypi`: the lowest manylinux tag the extension allows, as
    `maturin build` picks it."""
    args = _maturin().get_maturin_pep517_args(config_settings)
    if any(a.split("=")[0] in ("--compatibility", "--manylinux") for a in args):
        return config_settings
    return {**(config_settings or {}), "maturin.build-args": [*args, "--compatibility", "pypi"]}


def get_requires_for_build_wheel(config_settings=None):
    _require_rust()
    return _maturin().get_requires_for_build_wheel(config_settings)


get_requires_for_build_editable = get_requires_for_build_wheel


def prepare_metadata_for_build_wheel(metadata_directory, config_settings=None):
    _require_rust()
    return _maturin().prepare_metadata_for_build_wheel(metadata_directory, config_settings)


def build_wheel(wheel_directory, config_settings=None, metadata_directory=None):
    _require_rust()
    print(f"cqlarm: compiling the Rust extension (cargo, release), {BUILD_TIME}; pip install -v shows cargo's progress", file=sys.stderr)
    return _maturin().build_wheel(wheel_directory, _manylinux(config_settings), metadata_directory)


def build_editable(wheel_directory, config_settings=None, metadata_directory=None):
    _require_rust()
    return _maturin().build_editable(wheel_directory, config_settings, metadata_directory)


def prepare_metadata_for_build_editable(metadata_directory, config_settings=None):
    _require_rust()
    return _maturin().prepare_metadata_for_build_editable(metadata_directory, config_settings)


def get_requires_for_build_sdist(config_settings=None):
    _require_rust()  # without cargo, maturin would ask for puccinialin and fetch rustup
    return _maturin().get_requires_for_build_sdist(config_settings)


def build_sdist(sdist_directory, config_settings=None):
    _require_rust()
    return _maturin().build_sdist(sdist_directory, config_settings)
