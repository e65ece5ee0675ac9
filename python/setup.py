"""Builds the extension endo._endo with the project's CMake (the same build as the build tree:
python/CMakeLists.txt), for `pip install .`; see pyproject.toml and docs/python.md.

Environment: ENDO_CMAKE_BUILD_DIR (default: build-pip at the repository root),
ENDO_CMAKE_BUILD_TYPE (default RelWithDebInfo, the project's), ENDO_CMAKE_ARGS (more -D...),
CMAKE_BUILD_PARALLEL_LEVEL (default: the CPU count).
"""

import os
import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

HERE = Path(__file__).resolve().parent
SOURCE = HERE.parent  # the repository root: its CMakeLists.txt builds everything


def project_version():
    text = (SOURCE / "CMakeLists.txt").read_text()
    return re.search(r"project\(\w+ VERSION ([0-9.]+)", text).group(1)


class CMakeExtension(Extension):
    def __init__(self, name):
        super().__init__(name, sources=[])


class CMakeBuild(build_ext):
    def build_extension(self, ext):
        build = Path(os.environ.get("ENDO_CMAKE_BUILD_DIR", SOURCE / "build-pip"))
        config = os.environ.get("ENDO_CMAKE_BUILD_TYPE", "RelWithDebInfo")
        args = [
            "cmake", "-S", str(SOURCE), "-B", str(build),
            f"-DCMAKE_BUILD_TYPE={config}",
            "-DENDO_PYTHON=ON",
            f"-DENDO_PYTHON_EXECUTABLE={sys.executable}",
            f"-DPython_EXECUTABLE={sys.executable}",
            "-DENDO_BUILD_BENCHMARKS=OFF",
            "-DENDO_AVR_CHECKS=OFF",
        ]
        if shutil.which("ninja"):
            args += ["-G", "Ninja"]
        if shutil.which("ccache"):
            args += ["-DCMAKE_CXX_COMPILER_LAUNCHER=ccache", "-DCMAKE_C_COMPILER_LAUNCHER=ccache"]
        args += shlex.split(os.environ.get("ENDO_CMAKE_ARGS", ""))
        if (build / "CMakeCache.txt").exists() and "-G" in args:
            args.remove("-G"), args.remove("Ninja")  # the generator of an existing build stays
        subprocess.run(args, check=True)
        jobs = os.environ.get("CMAKE_BUILD_PARALLEL_LEVEL", str(os.cpu_count() or 1))
        subprocess.run(["cmake", "--build", str(build), "--target", "_endo", "-j", jobs], check=True)
        built = list((build / "python" / "endo").glob("_endo*.so"))
        if len(built) != 1:
            raise RuntimeError(f"CMake did not produce one _endo*.so in {build}/python/endo: {built}")
        target = Path(self.get_ext_fullpath(ext.name))
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(built[0], target)


setup(
    version=project_version(),
    ext_modules=[CMakeExtension("endo._endo")],
    cmdclass={"build_ext": CMakeBuild},
    zip_safe=False,
)
