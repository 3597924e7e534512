#!/usr/bin/env python3
"""Checks a built cqlarm wheel as a user would receive it: an abi3 manylinux tag, under 10 MB,
py.typed and the extension's stub inside, and an extension that links nothing beyond glibc
(and libgcc_s, which manylinux allows): no fontconfig, no FreeType. Prints what it found."""
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

wheel = Path(sys.argv[1])
size = wheel.stat().st_size
print(f"wheel: {wheel.name}, {size / 1e6:.2f} MB")
errors = []
tag = wheel.name.removesuffix(".whl").split("-", 2)[2]
if "-abi3-" not in f"-{tag}-" or "manylinux" not in tag:
    errors.append(f"tag {tag}: not abi3 manylinux")
if size >= 10e6:
    errors.append(f"{size / 1e6:.1f} MB: 10 MB or more")
with zipfile.ZipFile(wheel) as z:
    names = z.namelist()
    for need in ("cqlarm/py.typed", "cqlarm/_cqlarm.pyi"):
        if need not in names:
            errors.append(f"{need} missing")
    so = next((n for n in names if n.startswith("cqlarm/_cqlarm") and n.endswith(".so")), None)
    if so is None:
        sys.exit(f"wheel check failed: no cqlarm/_cqlarm*.so in {wheel.name}")
    with tempfile.TemporaryDirectory() as d:
        path = z.extract(so, d)
        ldd = subprocess.run(["ldd", path], capture_output=True, text=True, check=True).stdout
        sections = subprocess.run(["readelf", "-S", "-W", path], capture_output=True, text=True, check=True).stdout
print("ldd:", " ".join(line.split()[0] for line in ldd.splitlines()))
allowed = ("linux-vdso", "libc.so", "libm.so", "libgcc_s.so", "ld-linux", "libpthread.so", "libdl.so", "librt.so")
for line in ldd.splitlines():
    if not Path(line.split()[0]).name.startswith(allowed):
        errors.append(f"links {line.strip()}")
if ".debug_info" in sections:
    errors.append("not stripped: .debug_info present")
if errors:
    sys.exit("wheel check failed: " + "; ".join(errors))
print("wheel check: abi3 manylinux, stripped, under 10 MB, glibc only")
