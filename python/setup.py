"""Builds marey._marey, a CPython extension linked statically with marey-io and marey-core.

The libraries come from a CMake build folder: $MAREY_BUILD_DIR, else ../build beside this
folder (where `make` builds). The headers come from $MAREY_SOURCE_DIR/include, else
../include. The tier archives are built position-independent, so they link into a shared
object; their symbols stay hidden in it (--exclude-libs).
"""
import os
import shutil
import subprocess

import numpy
from setuptools import Extension, setup

here = os.path.dirname(os.path.abspath(__file__))
source = os.environ.get("MAREY_SOURCE_DIR") or os.path.dirname(here)
build = os.environ.get("MAREY_BUILD_DIR") or os.path.join(source, "build")
archives = [os.path.join(build, "libmarey-io.a"), os.path.join(build, "libmarey-core.a")]
missing = [a for a in archives if not os.path.exists(a)]
if missing:
    raise SystemExit(
        "marey: %s not found: build marey first (make, or cmake --build BUILD) and set "
        "MAREY_BUILD_DIR=BUILD" % ", ".join(missing))


def pkg_libs(names, fallback):
    """The libraries and folders pkg-config gives for `names`, else (fallback, [])."""
    if shutil.which("pkg-config"):
        try:
            out = subprocess.run(["pkg-config", "--libs"] + list(names), check=True,
                                 capture_output=True, text=True).stdout.split()
            return [f[2:] for f in out if f.startswith("-l")], [f[2:] for f in out if f.startswith("-L")]
        except subprocess.CalledProcessError:
            pass
    return fallback, []


libs, libdirs = [], []
# What marey-io links, when built with them (meshoptimizer, libdraco and the C++
# runtime of its Draco shim), as the build wrote them into its marey-io.pc.
io_pc = os.path.join(build, "pkgconfig", "marey-io.pc")
if os.path.exists(io_pc):
    for line in open(io_pc):
        if line.startswith("Libs.private:"):
            libs += [f[2:] for f in line.split()[1:] if f.startswith("-l") and f[2:] not in libs]
# marey.render when marey-render was built (and MAREY_PY_RENDER is not 0): its archive in
# front, EGL, GLES, libpng, libjpeg and giflib behind (marey-render.pc's dependencies).
macros = []
render = os.path.join(build, "libmarey-render.a")
if os.path.exists(render) and os.environ.get("MAREY_PY_RENDER", "1") != "0":
    rnames = ["egl", "glesv2", "libpng", "libjpeg"]
    # libwebp too when marey-render was built with it (its marey-render.pc says so).
    render_pc = os.path.join(build, "pkgconfig", "marey-render.pc")
    if os.path.exists(render_pc) and "libwebp" in open(render_pc).read().split():
        rnames.append("libwebp")
    rlibs, rdirs = pkg_libs(rnames, None)
    if rlibs is not None:
        archives.insert(0, render)
        libs, libdirs = rlibs + ["gif"] + libs, rdirs + libdirs
        macros.append(("MAREY_PY_RENDER", "1"))
cflags = ["-std=c11", "-Wall", "-Wextra", "-Wno-missing-field-initializers"]
if os.environ.get("MAREY_PY_CFLAGS"):
    cflags += os.environ["MAREY_PY_CFLAGS"].split()

setup(
    name="marey",
    version="0.1.0",
    description="Python bindings of marey: assets, sampling, skinning and robot IK with numpy",
    packages=["marey"],
    package_data={"marey": ["__init__.pyi", "py.typed"]},
    ext_modules=[Extension(
        "marey._marey",
        sources=["marey/_marey.c"],
        include_dirs=[os.path.join(source, "include"), numpy.get_include()],
        extra_objects=archives,
        define_macros=macros,
        libraries=libs + ["m", "pthread"],
        library_dirs=libdirs,
        extra_compile_args=cflags,
        extra_link_args=["-Wl,--exclude-libs,ALL"] + os.environ.get("MAREY_PY_LDFLAGS", "").split(),
    )],
    python_requires=">=3.9",
    install_requires=[],  # numpy is the system's (python3-numpy); nothing is fetched
)
