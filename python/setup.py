"""Builds and installs the qlasim Python package with CMake (docs/python.md).

    /usr/bin/python3 -m pip install ./python --no-build-isolation

--no-build-isolation makes pip use the installed setuptools instead of downloading one; the build
needs Debian's cmake, g++, pybind11-dev, python3-dev and the libraries of tools/install-deps. The
whole repository (the parent of this folder) is configured with tests, benchmarks and the CLI's
extras off, and only the extension target is built.
"""
import os
import pathlib
import shutil
import subprocess
import sys

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parent


def version():
    for line in (ROOT / "CMakeLists.txt").read_text().splitlines():
        if line.startswith("project(qlasim VERSION "):
            return line.split()[2]
    raise RuntimeError("no project version in CMakeLists.txt")


class CMakeBuild(build_ext):
    def build_extension(self, ext):
        build = pathlib.Path(self.build_temp).resolve() / "cmake"
        subprocess.check_call([
            "cmake", "-S", str(ROOT), "-B", str(build), "-DCMAKE_BUILD_TYPE=Release",
            "-DQLASIM_BUILD_TESTS=OFF", "-DQLASIM_BUILD_BENCH=OFF", "-DQLASIM_BUILD_PYTHON=ON",
            f"-DPython3_EXECUTABLE={sys.executable}",
        ])
        subprocess.check_call(["cmake", "--build", str(build), "--target", "qlasim_python", "-j",
                               str(os.cpu_count() or 1)])
        built = next((build / "python" / "qlasim").glob("_core*.so"))
        target = pathlib.Path(self.get_ext_fullpath(ext.name))
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(built, target)


setup(
    name="qlasim",
    version=version(),
    description="Gate-level quantum circuit simulator with a QLA compiler backend",
    packages=["qlasim"],
    package_dir={"qlasim": "qlasim"},
    package_data={"qlasim": ["*.pyi", "py.typed"]},
    ext_modules=[Extension("qlasim._core", sources=[])],
    cmdclass={"build_ext": CMakeBuild},
    python_requires=">=3.8",
    install_requires=["numpy"],
    zip_safe=False,
)
