#!/usr/bin/env python3
"""Checks the declared rust-version against what the dependencies need.

No older toolchain than the machine's can be installed here, so the declared
`rust-version` is checked the other way round: it must be at least the highest
`rust-version` declared by any dependency actually resolved for this platform
(with every feature on), so that it never promises less than the build needs.
"""
import json
import subprocess
import sys
import tomllib


def version(v):
    return tuple(int(x) for x in (v.split("-")[0] + ".0.0").split(".")[:3])


host = next(l.split(": ")[1] for l in subprocess.check_output(["rustc", "-vV"], text=True).splitlines() if l.startswith("host: "))
meta = json.loads(subprocess.check_output(["cargo", "metadata", "--format-version", "1", "--all-features", "--filter-platform", host], text=True))
resolved = {n["id"] for n in meta["resolve"]["nodes"]}
needed = max(((p.get("rust_version") or "0", p["name"], p["version"]) for p in meta["packages"] if p["id"] in resolved and p["name"] != "cqlarm"), key=lambda t: version(t[0]))
with open("Cargo.toml", "rb") as f:
    declared = tomllib.load(f)["package"]["rust-version"]
print(f"rust-version {declared} declared; the dependencies need {needed[0]} ({needed[1]} {needed[2]}); toolchain: {subprocess.check_output(['rustc', '--version'], text=True).strip()}")
if version(declared) < version(needed[0]):
    sys.exit(f"error: Cargo.toml's rust-version {declared} is below {needed[0]}, which {needed[1]} {needed[2]} requires")
